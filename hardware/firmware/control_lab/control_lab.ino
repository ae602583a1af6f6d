// Control Lab — Arduino Due sketch (firmware 0.4, protocol v4): glues the Due's hardware to
// the portable control core (firmware/core/, built and tested on the host).
//
// Build: `make -C hardware sketch-sources` (copies the core into src/core/), then
// `arduino-cli compile --fqbn arduino:sam:arduino_due_x` with a C++17 toolchain (the
// --build-property lines in hardware/README.md: arduino:sam's gcc 4.8.3 / gnu++11 cannot
// build the core); board "Arduino Due (Native USB Port)". Host check of THIS file against
// a shim of the SAM API: hardware/shim/ (README there); cross build without arduino-cli:
// hardware/shim/due_link_check.sh.
// Wiring, safe-state voltages, e-stop path, offset/gain stage: hardware/WIRING.md.
//
// References (ArduinoCore-sam, github.com/arduino/ArduinoCore-sam @ 790ff2c; SAM3X8E
// datasheet, Atmel-11057):
//   [CDC]  cores/arduino/USB/CDC.cpp: write() (262-288) sends only if lineState > 0 and then
//          calls USBD_Send; availableForWrite() (217-222) is the constant EPX_SIZE - 1 = 511,
//          it does NOT say whether a bank is free; operator bool (301-316) is
//          "lineState > 0" (DTR or RTS), false for 500 ms after boot, and calls delay(10)
//          every time, so loop() uses dtr() || rts() (355-361: lineState bits 0, 1), the
//          same "lineState > 0" test write() makes, without the delay.
//   [CORE] cores/arduino/USB/USBCore.cpp: USBD_Send (183-209) is blocking: one UDD_Send per
//          512-byte chunk; system/libsam/source/uotghs_device.c UDD_Send (212-250)
//          busy-waits `while (!(DEVEPTISR[ep] & TXINI)) {}` (220) with no timeout, then
//          fills and releases one bank. The CDC IN endpoint has 2 banks of 512 bytes
//          (system/libsam/include/uotghs_device.h EP_TYPE_BULK_IN 50-55).
//   [PRIO] uotghs_device.c UDD_Init (48-66): NVIC_SetPriority(UOTGHS_IRQn, 0) — the MOST
//          urgent level — run by the USBDevice constructor (USBCore.cpp 854-864). Every
//          other IRQ comes out of reset at priority 0 too (ARMv7-M NVIC_IPRn reset 0);
//          SAM3X has 4 priority bits (sam3x8e.h __NVIC_PRIO_BITS 4); SysTick is 15 (CMSIS
//          SysTick_Config from init(), variants/arduino_due_x/variant.cpp 377).
//   [WDT]  cores/arduino/watchdog.cpp: the default watchdogSetup() (weak alias, 48-53)
//          DISABLES the WDT; watchdogEnable(ms) (24-35) programs WDV = WDD = ms·256/1000
//          (slow clock / 128 = 256 Hz) with WDRSTEN; WDT_MR is write-once after a reset
//          (datasheet §15.4 "the WDT_MR can be written only once"), so the only place to
//          enable it is watchdogSetup(), which main() calls first (cores/arduino/main.cpp 45).
//   [PIO]  datasheet §31.5.1: after reset every PIO line is an input with its pull-up
//          enabled (PIO_PUSR = 0); variant.cpp init() (386-388) then disables every pull-up
//          (digitalWrite(i, LOW) on an input = PIO_PullUp off, wiring_digital.c 105-108).
//          pinMode(OUTPUT) drives the level last digitalWrite'n (wiring_digital.c 70-73).
//   [DAC]  datasheet §45 (electrical characteristics, DAC table 45-44): output 1/6 to 5/6 of
//          VADVREF (3.3 V on the Due): code 0 ≈ 0.55 V, code 4095 ≈ 2.75 V. analogWrite(DAC0)
//          busy-waits for EOC (cores/arduino/wiring_analog.c 247): a few µs.
//   [TC]   datasheet §36: 32-bit counter per channel; TIMER_CLOCK1 = MCK/2 = 42 MHz; TC1
//          channels 0/1 are peripheral ids 30/31 = ID_TC3/ID_TC4, TC3_IRQn/TC4_IRQn.
//
// Timing: TC1 channel 0 (TC3_IRQn) fires every Δt: read the sensors, Device::tick(), write
// the actuator. TC1 channel 1 (TC4_IRQn) fires every 1 ms: sample the e-stop loop,
// Device::supervise() (watchdog, e-stop latch), drive the enable line off at once outside
// RUNNING. Both at NVIC priority kTimerPriority (1, same level: they never nest), USB moved
// to kUsbPriority (2) in setup(). loop() moves bytes between SerialUSB and the device:
// receive() and read_tx() outside critical sections (the core makes them safe against the
// ISRs), only handle_ready() inside noInterrupts(); it never calls a SerialUSB.write that
// could block, and kicks the hardware watchdog only while the service ISR makes progress.
//
// Dead time: the plant's L = N Δt is made here, as in the lecture ("入力 v(t) を Arduino
// プログラムで遅延させることで作った"): Device::tick() returns the controller output delayed
// by N samples (SET_CONTROLLER output_delay_samples).

#include <Arduino.h>

#include "src/core/device.hpp"
#include "src/core/sensors.hpp"

namespace {

// ------------------------------------------------------------ pins (hardware/WIRING.md)
constexpr int kPinDir = 7;     // PC23: direction (BIPOLAR apparatus; LOW = u >= 0)
constexpr int kPinEstop = 8;   // PC22: e-stop sense loop to GND, pull-up: HIGH = loop open
constexpr int kPinEnable = 9;  // PC21: driver enable, active HIGH, 4.7 kΩ pull-down at the
                               // driver, in series with the e-stop loop's channel A
constexpr int kPinAnalog = A0;
constexpr int kAdcBits = 12;   // analogReadResolution(kAdcBits), 3.3 V reference
constexpr int kDacBits = 12;
constexpr uint32_t kDacMaxCode = (1u << kDacBits) - 1;

// ------------------------------------------------------------ DAC0 → offset/gain stage
// The Due's DAC spans 1/6 .. 5/6 of VADVREF [DAC]; the stage of WIRING.md (MCP6002:
// buffered 10k/2k divider = VADVREF/6, difference amplifier R2/R1 = 15k/10k) gives
//   V_drv = kStageGain · (V_dac − kStageOffsetV),
// so code 0 → 0 V and code 4095 → 3.3 V at the driver input.
constexpr double kVadvref = 3.3;
constexpr double kDacLowV = kVadvref / 6.0;         // code 0
constexpr double kDacHighV = kVadvref * 5.0 / 6.0;  // code 4095
constexpr double kStageGain = 1.5;                  // 15 kΩ / 10 kΩ
constexpr double kStageOffsetV = kVadvref / 6.0;    // 3.3 V · 2k / (10k + 2k)
constexpr double kDriverFullScaleV = kStageGain * (kDacHighV - kStageOffsetV);  // 3.3 V

// the DAC code that gives v volts (0 .. kDriverFullScaleV) at the driver input
uint32_t dac_code_for_driver_volts(double v) {
  if (!(v > 0.0)) return 0;  // also NaN
  if (v > kDriverFullScaleV) v = kDriverFullScaleV;
  const double v_dac = kStageOffsetV + v / kStageGain;
  const double code = (v_dac - kDacLowV) / (kDacHighV - kDacLowV) * double(kDacMaxCode);
  const uint32_t c = uint32_t(code + 0.5);
  return c > kDacMaxCode ? kDacMaxCode : c;
}

// ------------------------------------------------------------ the apparatus (build choice)
// What this board is wired to: its name, sensors, polarity and ceilings (HELLO_REPLY v4;
// never settable over the wire: SET_LIMITS can only narrow them). Pick one with
// -DCONTROL_LAB_RIG=kTank (arduino-cli --build-property
// "compiler.cpp.extra_flags=-std=gnu++17 -DCONTROL_LAB_RIG=kTank"; not build.extra_flags,
// which the Due's boards.txt:43 uses for -D__SAM3X8E__ and the USB flags) or here.
// u is in the apparatus's actuator volts; u_full (= the ceiling u_max) is the u that gives
// full scale (3.3 V) at the driver input, so the core's clamp is the hardware's full scale.
enum class Rig { kCart, kPendulum, kTank, kRc };
#ifdef CONTROL_LAB_RIG
constexpr Rig kRig = Rig::CONTROL_LAB_RIG;
#else
constexpr Rig kRig = Rig::kCart;
#endif

constexpr double kPi = cl::sensors::kPi;

cl::Apparatus make_apparatus() {
  cl::Apparatus a{};  // windows beyond n_windows stay ±inf
  switch (kRig) {
    case Rig::kCart:  // ch. 4-6: encoder on TC0, motor driver ±10 V (gain 10/3.3), bipolar
      a.name = "cart"; a.n_sensors = 1; a.polarity = cl::kPolarityBipolar;
      a.u_max = 10.0; a.u_fault = 10.0; a.max_run_s = 600.0;
      a.n_windows = 1; a.y_min[0] = -0.3; a.y_max[0] = 0.3;  // track ends [m]
      break;
    case Rig::kPendulum:  // ch. 7, 8: the cart + the angle encoder on TC2, y = [r, θ]
      a.name = "pendulum"; a.n_sensors = 2; a.polarity = cl::kPolarityBipolar;
      a.u_max = 10.0; a.u_fault = 10.0; a.max_run_s = 600.0;
      a.n_windows = 2;
      a.y_min[0] = -0.5; a.y_max[0] = 0.5;      // rail [m]
      a.y_min[1] = -kPi / 2; a.y_max[1] = kPi / 2;  // fallen [rad]
      break;
    case Rig::kTank:  // ch. 12-14: level sensor (12.2) on A0, gear pump driver ±10 V: the
      // lecture's pump fills and drains the tank (12.2: 給排水), so bipolar with DIR; runs
      // up to 3 h (ch. 14's longest scenario: 10 000 s). Sensors: the level and the raw
      // reading x = A0/500 it is computed from (fig. 12.4's data, which (12.2) is fitted to)
      a.name = "tank"; a.n_sensors = 2; a.polarity = cl::kPolarityBipolar;
      a.u_max = 10.0; a.u_fault = 10.0; a.max_run_s = 10800.0;
      a.n_windows = 1; a.y_min[0] = -0.05; a.y_max[0] = 0.2;  // level [m]
      break;
    case Rig::kRc:  // ch. 1-3: the stage drives the RC circuit directly (0..3.3 V), unipolar
      a.name = "rc"; a.n_sensors = 1; a.polarity = cl::kPolarityUnipolar;
      a.u_max = kDriverFullScaleV; a.u_fault = kDriverFullScaleV; a.max_run_s = 600.0;
      a.n_windows = 1; a.y_min[0] = -1.0; a.y_max[0] = 6.0;  // capacitor [V]
      break;
  }
  return a;
}

const cl::Apparatus kApparatus = make_apparatus();
const double kUFullScale = kApparatus.u_max;  // u giving kDriverFullScaleV at the driver

cl::Device device(kApparatus);

// ------------------------------------------------------------ ISR bookkeeping
// NVIC priorities (lower number = more urgent). [PRIO]: the SAM core sets UOTGHS_IRQn to 0
// (uotghs_device.c:65), so "1, above USB" would be BELOW it: setup() moves USB to 2.
constexpr uint32_t kTimerPriority = 1;  // TC3_IRQn (sample) and TC4_IRQn (service)
constexpr uint32_t kUsbPriority = 2;    // UOTGHS_IRQn
constexpr uint32_t kServiceHz = 1000;
// Hardware watchdog [WDT]: a hang with interrupts off (or both ISRs stopped) resets the
// board within ~100 ms; after the reset the enable line is an input pulled down = off.
constexpr uint32_t kHardwareWatchdogMs = 100;
constexpr uint32_t kTcCountsPerUs = VARIANT_MCK / 2 / 1000000UL;  // TIMER_CLOCK1 = 42 MHz
static_assert(uint64_t(kTcCountsPerUs) * cl::kDtMaxUs < (uint64_t(1) << 32),
              "RC for the longest Δt must fit the 32-bit TC counter");

volatile uint32_t timer_dt_us = 0;     // the period the sample timer is programmed for
volatile uint32_t service_count = 0;   // service ISR progress (watchdog kick condition)
volatile uint32_t last_tick_us = 0;    // micros() of the last sample ISR
uint32_t service_seen = 0;             // loop's copy at its last watchdog kick
volatile bool output_safe = false;     // enable LOW and DAC code 0 are written

// ------------------------------------------------------------ encoders: TC0/TC2 in QDEC mode
void encoder_begin() {
  pmc_enable_periph_clk(ID_TC0);
  // pins 2 (PB25, TIOA0) and 13 (PB27, TIOB0) to peripheral B
  PIO_Configure(PIOB, PIO_PERIPH_B, PIO_PB25B_TIOA0 | PIO_PB27B_TIOB0, PIO_DEFAULT);
  TC0->TC_CHANNEL[0].TC_CMR = TC_CMR_TCCLKS_XC0;  // count the QDEC edges
  TC0->TC_BMR = TC_BMR_QDEN | TC_BMR_POSEN | TC_BMR_EDGPHA | TC_BMR_MAXFILT(1);
  TC0->TC_CHANNEL[0].TC_CCR = TC_CCR_CLKEN | TC_CCR_SWTRG;
}

int32_t encoder_counts() { return int32_t(TC0->TC_CHANNEL[0].TC_CV); }  // 32-bit, signed

// the pendulum's angle encoder: TC2 channel 0 (TC6), pins 5 (PC25, TIOA6) and 4 (PC26,
// TIOB6; variant.cpp's pin table). v3 said pin 3 / PC28: that is TIOA7, not a QDEC input.
void angle_encoder_begin() {
  pmc_enable_periph_clk(ID_TC6);
  PIO_Configure(PIOC, PIO_PERIPH_B, PIO_PC25B_TIOA6 | PIO_PC26B_TIOB6, PIO_DEFAULT);
  TC2->TC_CHANNEL[0].TC_CMR = TC_CMR_TCCLKS_XC0;
  TC2->TC_BMR = TC_BMR_QDEN | TC_BMR_POSEN | TC_BMR_EDGPHA | TC_BMR_MAXFILT(1);
  TC2->TC_CHANNEL[0].TC_CCR = TC_CCR_CLKEN | TC_CCR_SWTRG;
}

int32_t angle_counts() { return int32_t(TC2->TC_CHANNEL[0].TC_CV); }

// ------------------------------------------------------------ timers: TC1 channels 0 and 1
// up-count at MCK/2 = 42 MHz, reset and interrupt on RC compare (WAVSEL = UP_RC)
void tc1_periodic(uint32_t channel, IRQn_Type irq, uint32_t period_us) {
  TC_Configure(TC1, channel, TC_CMR_WAVE | TC_CMR_WAVSEL_UP_RC | TC_CMR_TCCLKS_TIMER_CLOCK1);
  TC_SetRC(TC1, channel, kTcCountsPerUs * period_us);  // ≤ 42e6 at Δt = 1 s (< 2^32)
  TC1->TC_CHANNEL[channel].TC_IER = TC_IER_CPCS;
  TC1->TC_CHANNEL[channel].TC_IDR = ~TC_IER_CPCS;
  NVIC_ClearPendingIRQ(irq);
  NVIC_SetPriority(irq, kTimerPriority);
  NVIC_EnableIRQ(irq);
  TC_Start(TC1, channel);
}

void sample_timer_begin(uint32_t dt_us) {  // TC1 channel 0 = ID_TC3, TC3_IRQn
  pmc_set_writeprotect(false);
  pmc_enable_periph_clk(ID_TC3);
  tc1_periodic(0, TC3_IRQn, dt_us);
  timer_dt_us = dt_us;
}

void service_timer_begin() {  // TC1 channel 1 = ID_TC4, TC4_IRQn, 1 kHz
  pmc_set_writeprotect(false);
  pmc_enable_periph_clk(ID_TC4);
  tc1_periodic(1, TC4_IRQn, 1000000UL / kServiceHz);
}

// ------------------------------------------------------------ actuator
// Safe state: enable LOW first (the driver is off whatever the analog value), then DAC
// code 0 (0 V at the driver through the stage) and direction LOW. Called from the ISRs and
// from loop() inside noInterrupts() only.
void write_safe() {
  digitalWrite(kPinEnable, LOW);
  analogWrite(DAC0, 0);
  digitalWrite(kPinDir, LOW);
  output_safe = true;
}

void write_output(double u) {
  if (!device.drive_enabled()) {  // true only in RUNNING
    if (!output_safe) write_safe();
    return;
  }
  const bool negative = u < 0.0;
  double mag = negative ? -u : u;
  if (kApparatus.polarity == cl::kPolarityUnipolar && negative) mag = 0.0;  // a pump
  if (mag != mag) mag = 0.0;                   // NaN (the core never passes one)
  if (mag > kUFullScale) mag = kUFullScale;     // the core clamps at u_max <= the ceiling
  const double v_drv = mag / kUFullScale * kDriverFullScaleV;
  digitalWrite(kPinDir, (kApparatus.polarity == cl::kPolarityBipolar && negative) ? HIGH : LOW);
  analogWrite(DAC0, dac_code_for_driver_volts(v_drv));
  digitalWrite(kPinEnable, HIGH);  // last: the value is on the DAC before the driver is on
  output_safe = false;
}

size_t read_sensors(double* s) {
  switch (kRig) {
    case Rig::kCart:  // y [m], ex. 4.3
      s[0] = cl::sensors::cart_position_m(encoder_counts());
      return 1;
    case Rig::kPendulum:  // y = [r [m], θ [rad]] (7.10)
      s[0] = cl::sensors::cart_position_m(encoder_counts());
      s[1] = cl::sensors::pendulum_angle_rad(angle_counts());
      return 2;
    case Rig::kTank: {  // y [m] (12.2) and its x = A0/500 (fig. 12.4)
      const double a0 = cl::sensors::a0_10bit_from_12bit(analogRead(kPinAnalog));
      s[0] = cl::sensors::tank_level_m(a0);
      s[1] = a0 / 500.0;
      return 2;
    }
    case Rig::kRc:  // y [V]
      s[0] = cl::sensors::adc_volts(analogRead(kPinAnalog), kAdcBits);
      return 1;
  }
  return 0;
}

// ------------------------------------------------------------ USB CDC, never blocking
// A write must not reach UDD_Send's busy-wait [CORE]: write only while the host has the
// port open (DTR or RTS) and the IN endpoint has a free bank (TXINI), at most one bank's worth
// (≤ availableForWrite() = 511) per call, so USBD_Send makes exactly one UDD_Send whose
// wait loop exits at once. loop() is the only writer of CDC_TX (the USB ISR sends on EP0).
bool usb_tx_bank_free() {
  return (UOTGHS->UOTGHS_DEVEPTISR[CDC_TX & 0xF] & UOTGHS_DEVEPTISR_TXINI) != 0;
}

}  // namespace

// ------------------------------------------------------------ hardware watchdog [WDT]
// Replaces the core's weak default (which disables the WDT); runs before init().
void watchdogSetup() { watchdogEnable(kHardwareWatchdogMs); }

// ------------------------------------------------------------ the sample ISR (every Δt)
void TC3_Handler() {
  TC_GetStatus(TC1, 0);  // acknowledge the RC compare
  double sensors[cl::kMaxSignals] = {};
  const size_t n = read_sensors(sensors);
  const uint32_t now = micros();
  last_tick_us = now;
  const double u = device.tick(now, sensors, n);
  write_output(u);
  // the next compare came while this tick ran: the tick took longer than Δt
  if (NVIC_GetPendingIRQ(TC3_IRQn)) device.report_overrun();
}

// ------------------------------------------------------------ the service ISR (1 kHz)
// The e-stop loop is sampled and latched here, not in loop(): a loop() stuck anywhere
// still stops the drive within 1 ms (and the loop's channel A cuts the enable line in
// hardware regardless). supervise() also trips the host watchdog independently of Δt.
// Progress for the hardware watchdog: this ISR ran AND, while the drive is on, the sample
// ISR is on time (a stalled sample timer would hold the last u on the DAC: no tick, no
// write). Late = no tick for 1.5 Δt + 1 ms; then loop() stops kicking and the WDT resets.
void TC4_Handler() {
  TC_GetStatus(TC1, 1);
  const uint32_t now = micros();
  const bool loop_open = digitalRead(kPinEstop) == HIGH;  // pressed or broken wire
  device.supervise(now, loop_open);
  if (!device.drive_enabled() && !output_safe) write_safe();
  const uint32_t dt = timer_dt_us;
  const bool sample_late = now - last_tick_us > dt + dt / 2 + 1000u;
  if (!(device.drive_enabled() && sample_late)) service_count = service_count + 1;
}

void setup() {
  // the driver off before anything else: LOW latched, then the pin driven (wiring_digital.c)
  digitalWrite(kPinEnable, LOW);
  pinMode(kPinEnable, OUTPUT);
  digitalWrite(kPinDir, LOW);
  pinMode(kPinDir, OUTPUT);
  pinMode(kPinEstop, INPUT_PULLUP);
  analogWriteResolution(kDacBits);
  analogReadResolution(kAdcBits);
  write_safe();
  encoder_begin();
  if (kRig == Rig::kPendulum) angle_encoder_begin();
  SerialUSB.begin(0);  // native USB CDC: the baud rate is ignored
  NVIC_SetPriority(UOTGHS_IRQn, kUsbPriority);  // [PRIO]: the core left it at 0
  service_timer_begin();
  sample_timer_begin(device.dt_us());
  watchdogReset();
}

void loop() {
  // host -> device: parse outside critical sections, apply each frame inside one
  uint8_t rx[64];
  size_t n = 0;
  while (n < sizeof rx && SerialUSB.available() > 0) {
    const int c = SerialUSB.read();
    if (c < 0) break;
    rx[n++] = uint8_t(c);
  }
  size_t off = 0;
  while (off < n || device.frame_ready()) {
    if (!device.frame_ready()) {
      const size_t used = device.receive(rx + off, n - off);
      off += used;
      if (!device.frame_ready()) {
        if (used == 0) break;  // nothing consumed and no frame: never spin
        continue;
      }
    }
    noInterrupts();
    device.handle_ready();
    if (!device.drive_enabled() && !output_safe) write_safe();  // ESTOP/STOP: off now
    // a new Δt from SET_CONTROLLER takes effect while not running (START is handled only
    // here, so the state cannot become RUNNING between the check and the reprogramming)
    if (device.state() != cl::State::kRunning && device.dt_us() != timer_dt_us) {
      sample_timer_begin(device.dt_us());
    }
    interrupts();
  }

  // device -> host, never blocking [CDC][CORE]
  if (!(SerialUSB.dtr() || SerialUSB.rts())) {
    // port closed (lineState 0): CDC write() would drop the bytes anyway
    uint8_t sink[64];
    for (int i = 0; i < 32 && device.read_tx(sink, sizeof sink) > 0; ++i) {
    }
  } else if (USBDevice.configured() && usb_tx_bank_free()) {
    uint8_t tx[256];
    const int room = SerialUSB.availableForWrite();
    const size_t cap = room <= 0 ? 0 : (size_t(room) < sizeof tx ? size_t(room) : sizeof tx);
    const size_t m = cap > 0 ? device.read_tx(tx, cap) : 0;
    if (m > 0) SerialUSB.write(tx, m);
  }

  // hardware watchdog: kicked only while loop() runs AND the service ISR makes progress
  const uint32_t s = service_count;
  if (s != service_seen) {
    service_seen = s;
    watchdogReset();
  }
}
