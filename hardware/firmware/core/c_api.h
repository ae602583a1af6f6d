/* C ABI of the control core for ctypes (the virtual device) and other hosts.
 * Build: make -C hardware lib -> hardware/build/libcontrol_core.so */
#ifndef CONTROL_LAB_C_API_H
#define CONTROL_LAB_C_API_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cl_device cl_device;

int cl_protocol_version(void);
const char* cl_firmware_version(void);

cl_device* cl_device_new(void);
void cl_device_free(cl_device* dev);
/* What the device is wired to (HELLO_REPLY apparatus, at most 31 bytes) and how many
 * sensors it reads: a controller reading more signals is refused (NAK BAD_SIGNALS). */
void cl_device_set_apparatus(cl_device* dev, const char* name, uint8_t n_sensors);
/* Feed received bytes; returns the actuator output now (0 at once after ESTOP). */
double cl_device_feed(cl_device* dev, const uint8_t* data, size_t n);
/* One sample at Δt: n sensor readings in SI units (y[0 .. n-1]); returns the actuator
 * output. */
double cl_device_tick(cl_device* dev, uint32_t now_us, const double* sensors, size_t n);
double cl_device_output(const cl_device* dev);
/* Drain up to cap outgoing bytes into out; returns how many. */
size_t cl_device_read(cl_device* dev, uint8_t* out, size_t cap);
size_t cl_device_tx_pending(const cl_device* dev);
int cl_device_state(const cl_device* dev);      /* cl::State */
int cl_device_last_fault(const cl_device* dev); /* cl::FaultCode */
uint32_t cl_device_dt_us(const cl_device* dev);
/* Output delay N (samples) of the configured controller; the controller output v of the
 * last sample (the actuator output is v delayed by N, then clamped). */
uint32_t cl_device_output_delay(const cl_device* dev);
double cl_device_controller_output(const cl_device* dev);
int cl_max_output_delay(void);
void cl_device_estop_input(cl_device* dev);
void cl_device_report_overrun(cl_device* dev);

/* One firmware controller step outside a Device, for checking it against its sims card
 * (tests/test_controller_steps.py): exactly what a RUNNING device computes for the
 * controller output v of one sample, i.e. the card's njit
 * step(state, params, y, [r], t, [u], log). `params` are the n_params packed parameters
 * (not validated beyond their layout: see cl_controller_validate); `state` holds
 * cl_controller_state_size(...) entries and is updated in place; y[0 .. n_y-1]
 * (n_y = cl_controller_signal_count(...)) the measured signals, r[0] the reference;
 * u[0] gets the output and log[0 .. n_log-1] the card's
 * logged signals (n_log = cl_controller_log_size(...)). Returns 0, or a NAK reason
 * (2 UNKNOWN_CONTROLLER, 3 BAD_PARAM_COUNT, 4 BAD_PARAM_VALUE for a mode_imc order that
 * does not fit the layout) without touching state, u or log. */
int cl_controller_step(int id, const double* params, size_t n_params, double* state,
                       const double* y, const double* r, double* u, double* log);
/* State entries the step of `id` uses with these params (0 for an unknown id). */
size_t cl_controller_state_size(int id, const double* params, size_t n_params);
/* Logged signals the step of `id` writes with these params, and the measured signals it
 * reads (y[0 .. count-1]); 0 for an unknown id or a layout check_layout refuses. */
size_t cl_controller_log_size(int id, const double* params, size_t n_params);
size_t cl_controller_signal_count(int id, const double* params, size_t n_params);
/* SET_CONTROLLER's validation of params at Δt = dt_us: 0 (accepted) or the NAK reason;
 * *detail (if not NULL) gets the offending parameter index, 0xFF for none. */
int cl_controller_validate(int id, uint32_t dt_us, const double* params, size_t n_params,
                           int* detail);

/* Framing helpers so a host can check its own codec against the firmware's. */
uint16_t cl_crc16(const uint8_t* data, size_t n);
size_t cl_encode_frame(uint8_t type, uint8_t tag, const uint8_t* payload, size_t len,
                       uint8_t* out, size_t cap);

#ifdef __cplusplus
}
#endif

#endif
