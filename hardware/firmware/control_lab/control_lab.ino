// Control Lab — Arduino Due sketch: glues the Due's hardware to the portable control core.
//
// NOT COMPILED IN THIS REPOSITORY'S CI (no arm-none-eabi toolchain / Arduino SAM core here);
// the core it calls is built and tested on the host (`make -C hardware test`). Before
// building in the Arduino IDE (board "Arduino Due (Native USB Port)"), run
// `make -C hardware sketch-sources`: the IDE only compiles the sketch folder and src/.
//
// Wiring (the lecture's cart, ch. 4): quadrature encoder A/B on pins 2/13 (TC0 QDEC,
// TIOA0/TIOB0), motor driver speed on DAC0 (0..3.3 V) and direction on pin 7, e-stop button
// on pin 8 to GND (active low), analog sensor (RC circuit / water level) on A0; the
// pendulum's angle encoder (ch. 7, 8) A/B on pins 5/3 (TC2 QDEC, TIOA6/TIOB6).
//
// Timing: TC1 channel 0 (TC3_IRQn) fires every Δt; the ISR reads the sensors, calls
// Device::tick() and writes the actuator. loop() moves bytes between SerialUSB and the
// device inside short critical sections. Arithmetic is IEEE double (soft-float on the
// Cortex-M3, no FPU): the worst step (mode_imc, n = 4) is a few hundred double operations,
// well under 1 ms at 84 MHz; an ISR overrun is reported as FAULT overrun.
//
// Dead time: the plant's L = N Δt is made here, as in the lecture ("入力 v(t) を Arduino
// プログラムで遅延させることで作った"): Device::tick() returns the controller output delayed
// by N samples (SET_CONTROLLER output_delay_samples, N <= 4096, a 32 KB double ring buffer
// inside `device`); e-stop, STOP and faults zero the output at once and clear the buffer.

#include <Arduino.h>

#include "src/core/device.hpp"
#include "src/core/sensors.hpp"

namespace {

constexpr int kPinDir = 7;
constexpr int kPinEstop = 8;
constexpr int kPinAnalog = A0;
constexpr double kDacFullScaleV = 3.3;          // DAC0 0..4095 ~ 0..3.3 V at the driver input
constexpr int kAdcBits = 12;  // analogReadResolution(kAdcBits) in setup(), 3.3 V reference

// sensors of the apparatus this board is wired to, a build-time choice named in
// HELLO_REPLY (v3): the cart's encoder (ch. 4-6), A0 in volts (RC circuit, ch. 1-3), A0
// through the level calibration (12.2) (water tanks, ch. 12-14), or the cart's encoder and
// the pendulum's angle encoder, y = [r, θ] (ch. 7, 8). The device refuses a controller
// that reads more signals than the apparatus has (NAK BAD_SIGNALS).
enum class Sensor { kCartEncoder, kAdcVolts, kTankLevel, kPendulum };
constexpr Sensor kSensor = Sensor::kCartEncoder;
constexpr cl::Apparatus apparatus() {
  return kSensor == Sensor::kPendulum      ? cl::Apparatus{"pendulum", 2}
         : kSensor == Sensor::kCartEncoder ? cl::Apparatus{"cart", 1}
         : kSensor == Sensor::kAdcVolts    ? cl::Apparatus{"rc", 1}
                                           : cl::Apparatus{"tank", 1};
}

cl::Device device(apparatus());
volatile bool in_tick = false;
volatile uint32_t timer_dt_us = 0;  // the period the timer is programmed for

// ------------------------------------------------------------ encoder: TC0 in QDEC mode
void encoder_begin() {
  pmc_enable_periph_clk(ID_TC0);
  // pins 2 (PB25, TIOA0) and 13 (PB27, TIOB0) to peripheral B
  PIO_Configure(PIOB, PIO_PERIPH_B, PIO_PB25B_TIOA0 | PIO_PB27B_TIOB0, PIO_DEFAULT);
  TC0->TC_CHANNEL[0].TC_CMR = TC_CMR_TCCLKS_XC0;  // count the QDEC edges
  TC0->TC_BMR = TC_BMR_QDEN | TC_BMR_POSEN | TC_BMR_EDGPHA | TC_BMR_MAXFILT(1);
  TC0->TC_CHANNEL[0].TC_CCR = TC_CCR_CLKEN | TC_CCR_SWTRG;
}

int32_t encoder_counts() { return int32_t(TC0->TC_CHANNEL[0].TC_CV); }  // 32-bit, signed

// the pendulum's angle encoder: TC2 channel 0 in QDEC mode, pins 5 (PC25, TIOA6) and 3
// (PC28, TIOB6)
void angle_encoder_begin() {
  pmc_enable_periph_clk(ID_TC6);
  PIO_Configure(PIOC, PIO_PERIPH_B, PIO_PC25B_TIOA6 | PIO_PC28B_TIOB6, PIO_DEFAULT);
  TC2->TC_CHANNEL[0].TC_CMR = TC_CMR_TCCLKS_XC0;
  TC2->TC_BMR = TC_BMR_QDEN | TC_BMR_POSEN | TC_BMR_EDGPHA | TC_BMR_MAXFILT(1);
  TC2->TC_CHANNEL[0].TC_CCR = TC_CCR_CLKEN | TC_CCR_SWTRG;
}

int32_t angle_counts() { return int32_t(TC2->TC_CHANNEL[0].TC_CV); }

// ------------------------------------------------------------ Δt timer: TC1 channel 0
void timer_begin(uint32_t dt_us) {
  pmc_set_writeprotect(false);
  pmc_enable_periph_clk(ID_TC3);  // TC1 channel 0 is peripheral ID_TC3
  // MCK/2 = 42 MHz, up-count with reset on RC compare (WAVSEL = UP_RC)
  TC_Configure(TC1, 0, TC_CMR_WAVE | TC_CMR_WAVSEL_UP_RC | TC_CMR_TCCLKS_TIMER_CLOCK1);
  const uint32_t rc = (VARIANT_MCK / 2 / 1000000UL) * dt_us;  // 42 counts per µs
  TC_SetRC(TC1, 0, rc);
  TC1->TC_CHANNEL[0].TC_IER = TC_IER_CPCS;   // interrupt on RC compare
  TC1->TC_CHANNEL[0].TC_IDR = ~TC_IER_CPCS;
  NVIC_ClearPendingIRQ(TC3_IRQn);
  NVIC_SetPriority(TC3_IRQn, 1);             // above USB, so the loop keeps its period
  NVIC_EnableIRQ(TC3_IRQn);
  TC_Start(TC1, 0);
  timer_dt_us = dt_us;
}

// ------------------------------------------------------------ actuator
void write_output(double u) {
  // driver input: magnitude on DAC0, sign on the direction pin (u in volts, clamped by
  // the core to ±u_max; the DAC cannot exceed its full scale anyway)
  double mag = u < 0 ? -u : u;
  if (mag > kDacFullScaleV) mag = kDacFullScaleV;
  digitalWrite(kPinDir, u < 0 ? LOW : HIGH);
  analogWrite(DAC0, int(mag / kDacFullScaleV * 4095.0 + 0.5));
}

}  // namespace

// ------------------------------------------------------------ the sample ISR
void TC3_Handler() {
  TC_GetStatus(TC1, 0);  // acknowledge the RC compare
  if (in_tick) {         // the previous tick is still running (cannot happen at one
    device.report_overrun();  // priority level, kept for a future nested setup)
    return;
  }
  in_tick = true;
  double sensors[2] = {0.0, 0.0};
  size_t n_sensors = 1;
  switch (kSensor) {
    case Sensor::kCartEncoder:  // y [m], ex. 4.3
      sensors[0] = cl::sensors::cart_position_m(encoder_counts());
      break;
    case Sensor::kAdcVolts:  // y [V]
      sensors[0] = cl::sensors::adc_volts(analogRead(kPinAnalog), kAdcBits);
      break;
    case Sensor::kTankLevel:  // y [m], (12.2)
      sensors[0] = cl::sensors::tank_level_m(
          cl::sensors::a0_10bit_from_12bit(analogRead(kPinAnalog)));
      break;
    case Sensor::kPendulum:  // y = [r [m], θ [rad]] (7.10)
      sensors[0] = cl::sensors::cart_position_m(encoder_counts());
      sensors[1] = cl::sensors::pendulum_angle_rad(angle_counts());
      n_sensors = 2;
      break;
  }
  double u = device.tick(micros(), sensors, n_sensors);
  write_output(u);
  in_tick = false;
}

void setup() {
  pinMode(kPinDir, OUTPUT);
  pinMode(kPinEstop, INPUT_PULLUP);
  analogWriteResolution(12);
  analogReadResolution(kAdcBits);
  write_output(0.0);
  encoder_begin();
  if (kSensor == Sensor::kPendulum) angle_encoder_begin();
  SerialUSB.begin(0);  // native USB CDC: the baud rate is ignored
  timer_begin(device.dt_us());
}

void loop() {
  // host -> device: feed in small chunks so the ISR is never blocked for long
  uint8_t rx[64];
  int n = 0;
  while (n < int(sizeof rx) && SerialUSB.available() > 0) rx[n++] = uint8_t(SerialUSB.read());
  if (n > 0) {
    noInterrupts();
    device.feed(rx, size_t(n));
    double u = device.output();   // ESTOP/STOP: output 0 now, not at the next tick
    if (u == 0.0) write_output(0.0);
    interrupts();
  }
  // e-stop button (active low)
  if (digitalRead(kPinEstop) == LOW && device.state() != cl::State::kEstopped) {
    noInterrupts();
    device.estop_input();
    write_output(0.0);
    interrupts();
  }
  // a new Δt from SET_CONTROLLER takes effect while not running
  if (device.state() != cl::State::kRunning && device.dt_us() != timer_dt_us) {
    noInterrupts();
    timer_begin(device.dt_us());
    interrupts();
  }
  // device -> host
  uint8_t tx[64];  // one USB packet; write() may block, the ISR keeps running meanwhile
  noInterrupts();
  size_t m = device.read_tx(tx, sizeof tx);
  interrupts();
  if (m > 0) SerialUSB.write(tx, m);
}
