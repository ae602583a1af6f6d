// The device: protocol state machine + controller + safety, independent of the hardware.
//
// The Arduino sketch (and the virtual device) only glue it to the world:
//   feed(bytes)                  every byte received from the host
//   tick(now_us, sensors, n)     at every Δt with the n sensor readings in SI units
//                                (y[0 .. n_y-1]: cart/wheel position, angle, ...);
//                                returns the actuator value to write (0 unless RUNNING)
//                                = the controller output v delayed by N samples (the
//                                plant's dead time made by the program), then clamped
//   output()                     the actuator value now (0 at once after ESTOP/fault)
//   read_tx(buf)                 bytes to send to the host
// Safety (output clamp, state window, watchdog, e-stop latch, overrun) lives here so it is
// tested on the host; it acts on what reaches the actuator: e-stop, STOP and every fault
// zero the actuator at once (not N samples later) and clear the delay line.
#pragma once

#include <cstddef>
#include <cstdint>

#include "controllers.hpp"
#include "delay_line.hpp"
#include "framing.hpp"
#include "protocol.hpp"

namespace cl {

struct Limits {
  double u_max = 10.0;      // |u| clamp (actuator units: V for the DAC, m/s for v_0)
  double u_fault = 0.0;     // |controller output| above this -> FAULT output_limit; 0 = off
  // state window of measured signal i < n_windows (track ends ±x_max, water level window,
  // the pendulum's ±π/2); signals without a window are only checked for finiteness
  uint8_t n_windows = 0;
  double y_min[kMaxSignals] = {};
  double y_max[kMaxSignals] = {};
  uint32_t watchdog_ms = kWatchdogDefaultMs;
};

// What the sketch is built for: its name (HELLO_REPLY) and how many sensors it reads.
struct Apparatus {
  const char* name = "generic";
  uint8_t n_sensors = kMaxSignals;
};

struct Reference {
  uint8_t kind = kRefConstant;
  double a = 0.0, b = 0.0;
  double at(double t) const;  // r(t), t = k Δt since START
};

class Device {
 public:
  Device();
  explicit Device(Apparatus apparatus);
  // What the board is wired to (the sketch's build choice; the virtual device's plant).
  void set_apparatus(Apparatus apparatus) { apparatus_ = apparatus; }
  void feed(const uint8_t* data, size_t n);
  double tick(uint32_t now_us, const double* sensors, size_t n_sensors);
  double output() const { return output_; }
  size_t read_tx(uint8_t* out, size_t cap);
  size_t tx_pending() const { return tx_count_; }

  // Hardware inputs (the sketch calls these).
  void estop_input();            // e-stop button: same latch as the ESTOP frame
  void report_overrun();         // the sketch saw the timer fire during a tick

  State state() const { return state_; }
  FaultCode last_fault() const { return fault_; }
  uint32_t dt_us() const { return dt_us_; }
  uint32_t sample_index() const { return k_; }
  const Limits& limits() const { return limits_; }
  const ParserStats& rx_stats() const { return parser_.stats(); }
  uint32_t tx_dropped() const { return tx_dropped_; }
  const Controller& controller() const { return ctrl_; }
  const Apparatus& apparatus() const { return apparatus_; }
  bool host_version_ok() const { return host_ok_; }
  const DelayLine& delay_line() const { return delay_; }
  size_t output_delay() const { return delay_.length(); }
  double controller_output() const { return v_; }  // v of the last sample (0 if none)

 private:
  void handle(const Frame& f);
  void on_hello(const Frame& f);
  void on_set_controller(const Frame& f);
  void on_set_limits(const Frame& f);
  void on_set_reference(const Frame& f);
  void on_arm(const Frame& f);
  void on_start(const Frame& f);
  void on_stop(const Frame& f);
  void on_estop(const Frame& f);
  void ack(const Frame& f);
  void nak(const Frame& f, NakReason reason, uint8_t detail = 0xFF);
  void fault(FaultCode code, double value);
  void set_state(State s);
  void send(uint8_t type, uint8_t tag, const uint8_t* payload, size_t len);
  void send_status(uint8_t tag);
  void push_sample(uint32_t t_us, const double* y, double v, double u, double r,
                   uint8_t flags);
  void zero_output();  // actuator 0 and the delay line cleared, at once
  void flush_telemetry();

  FrameParser parser_;
  Apparatus apparatus_;
  bool host_ok_ = true;  // false after a HELLO of another version, until a v3 HELLO
  Controller ctrl_;
  DelayLine delay_;  // controller output -> actuator, N = output_delay_samples
  double v_ = 0.0;
  Limits limits_;
  Reference ref_, pending_ref_;
  bool ref_pending_ = false;
  State state_ = State::kDisarmed;
  FaultCode fault_ = FaultCode::kNone;
  uint32_t dt_us_ = 1000;
  double output_ = 0.0;

  // time
  uint32_t now_us_ = 0, last_tick_us_ = 0, last_rx_us_ = 0;
  bool run_ticked_ = false, rx_since_tick_ = false, overrun_pending_ = false;
  uint32_t k_ = 0;  // sample index since START

  // telemetry batch
  uint8_t batch_[kTelemetryHeaderBytes + kMaxBatch * kMaxTelemetrySampleBytes] = {};
  size_t batch_n_ = 0, batch_size_ = 10;
  uint32_t telemetry_seq_ = 0, batch_first_ = 0;
  bool gap_ = false;

  // transmit ring buffer
  static constexpr size_t kTxCap = 8192;
  uint8_t tx_[kTxCap] = {};
  size_t tx_head_ = 0, tx_count_ = 0;
  uint32_t tx_dropped_ = 0;
};

}  // namespace cl
