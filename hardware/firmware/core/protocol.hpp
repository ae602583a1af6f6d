// Control Lab serial protocol v4: message types, codes and sizes (hardware/PROTOCOL.md).
// Portable C++17, no Arduino headers: the same file builds for the Due and the host.
#pragma once

#include <cstddef>
#include <cstdint>

#include "controller_cards.hpp"

namespace cl {

// v4 (firmware 0.4): the apparatus's ceilings (never settable over the wire; HELLO_REPLY
// carries them), SET_LIMITS can only narrow them and carries max_samples (the run ends by
// itself), watchdog 100..1000 ms checked by supervise() (trip bound independent of Δt),
// the e-stop loop input (NAK ESTOP_ACTIVE), SET_REFERENCE with an offset c and the SWEEP
// kind, Δt up to 1 s; no framing in the ISR (read_tx builds the frames).
// v3 (firmware 0.3): several measured signals y[0 .. n_y-1] (SET_CONTROLLER n_y, a state
// window per signal in SET_LIMITS, n_y values per TELEMETRY sample), the state-feedback
// controller, HELLO negotiates the version (a host of another version is refused), the
// apparatus is named in HELLO_REPLY, payloads up to 2048 bytes (the state-feedback laws).
// v2 (firmware 0.2): SET_CONTROLLER carries the output delay N, TELEMETRY the output v.
constexpr uint8_t kProtocolVersion = 4;
constexpr const char* kFirmwareVersion = "control-lab-fw 0.4.2";

// Decoded frame: [type u8][tag u8][payload 0..kMaxPayload][crc16 u16 LE].
constexpr size_t kMaxPayload = 2048;
constexpr size_t kFrameOverhead = 4;  // type + tag + crc
constexpr size_t kMaxDecoded = kMaxPayload + kFrameOverhead;
// COBS adds one code byte per started block of 254 data bytes (+1 for the first).
constexpr size_t kMaxEncoded = kMaxDecoded + kMaxDecoded / 254 + 1;

// Host -> device
enum MsgType : uint8_t {
  kHello = 0x01,
  kSetController = 0x02,
  kSetLimits = 0x03,
  kSetReference = 0x04,
  kArm = 0x05,
  kStart = 0x06,
  kStop = 0x07,
  kEstop = 0x08,
  kHeartbeat = 0x09,
  kGetStatus = 0x0A,
  // Device -> host
  kHelloReply = 0x81,
  kAck = 0x82,
  kNak = 0x83,
  kTelemetry = 0x84,
  kFault = 0x85,
  kStatus = 0x86,
};

enum class State : uint8_t {
  kDisarmed = 0,
  kArmed = 1,
  kRunning = 2,
  kFault = 3,
  kEstopped = 4,
};

enum class FaultCode : uint8_t {
  kNone = 0,
  kWatchdog = 1,      // no valid host frame for the watchdog timeout
  kEstop = 2,         // ESTOP frame or the e-stop input
  kOutputLimit = 3,   // controller output not finite or beyond the hard limit u_fault
  kStateLimit = 4,    // measured y outside [y_min, y_max] (track ends, water level)
  kInvalidParams = 5, // parameters became invalid (never accepted: reported by NAK)
  kOverrun = 6,       // a tick came later than 1.5 Δt after the previous one
  kSensor = 7,        // a sensor reading is not finite
};

enum class NakReason : uint8_t {
  kOk = 0,
  kBadState = 1,          // command not allowed in the current state
  kUnknownController = 2,
  kBadParamCount = 3,
  kBadParamValue = 4,     // detail = index of the offending parameter
  kBadLength = 5,         // payload length does not match the message type
  kUnknownType = 6,
  kNoController = 7,      // ARM before a successful SET_CONTROLLER
  kBadDt = 8,             // dt_us out of range or not equal to the Δt in the params
  kEstopLatched = 9,      // START after ESTOP without re-ARM
  kFaultLatched = 10,     // START in FAULT without re-ARM
  kNotArmed = 11,         // START in DISARMED
  kBadLimits = 12,        // detail = index of the offending field
  kBadReference = 13,
  kBadDelay = 14,         // output_delay_samples > kMaxOutputDelay
  kBadVersion = 15,       // the host's HELLO asked for another protocol version
  kBadSignals = 16,       // n_y beyond the apparatus's sensors, or not the controller's
  kEstopActive = 17,      // ARM/START while the e-stop loop is open (button or broken wire)
};

// Controller ids (kCtrl*, kNumControllers) and layouts: controller_cards.hpp, generated
// from the sims controller cards.

// SET_CONTROLLER flags
constexpr uint8_t kFlagCascadeVelocityLoop = 0x01;  // output -> fig. 4.11 loop; +[F_v, K_a]
// 0.4.1: a plant in deviation variables (ch. 14's leaky tank around u = 0.8 V, y = 0.07 m);
// +[u_op, y_op]: the controller sees y[0] − y_op, the actuator gets u_op + u
constexpr uint8_t kFlagOperatingPoint = 0x02;
// 0.4.2: the open-loop card records any n_y up to the sensors (it reads none): fig. 12.5's
// calibration records the tank's raw reading x = A0/500 beside the level

// r(t) = c + shape(t); kRefSweep: a·sin((b/d)(e^{d t} − 1)), ω(t) = b e^{d t} (d = 0: a·sin bt)
enum RefKind : uint8_t {
  kRefConstant = 0,
  kRefStep = 1,
  kRefSquare = 2,
  kRefSine = 3,
  kRefSweep = 4,
};

// Apparatus polarity (HELLO_REPLY): how the actuator takes u.
enum Polarity : uint8_t {
  kPolarityBipolar = 0,   // |u| on the DAC, the sign on the direction pin
  kPolarityUnipolar = 1,  // a pump: u >= 0 only, the core clamps u < 0 to 0 (CLAMPED)
};

// Telemetry sample flags
constexpr uint8_t kSampleClamped = 0x01;     // output clamped to ±u_max
constexpr uint8_t kSampleGap = 0x02;         // telemetry frames were dropped before this one
constexpr uint8_t kSampleHostQuiet = 0x04;   // host silent for > half the watchdog timeout
constexpr uint8_t kSampleRefChanged = 0x08;  // a SET_REFERENCE took effect at this sample

// kDtMinUs from the measured worst tick (PROTOCOL.md §7, bench/results/m3-tick-*.json):
// 12 840 instructions (state_feedback, fig. 11.21's 153 parameters) = 153–306 µs at 84 MHz
// for CPI 1.0–2.0; 500 µs leaves >= 35 % of every period to loop() and the 1 kHz service ISR.
constexpr uint32_t kDtMinUs = 500;
constexpr uint32_t kDtMaxUs = 1000000;  // ch. 14's Δt = 1 s
// Watchdog: the floor is 2 × the host's 50 ms heartbeat. Checked by Device::supervise()
// (1 kHz on the Due), so the output is 0 at most watchdog_ms + 2 ms after the last valid
// host frame, whatever Δt.
constexpr uint32_t kWatchdogDefaultMs = 200;
constexpr uint32_t kWatchdogMaxMs = 1000;
constexpr uint32_t kWatchdogMinMs = 100;
// Measured signals per sample (the pendulums: cart or wheel position r and angle θ).
constexpr size_t kMaxSignals = 4;
// A sample: u32 t_us, f32 y[n_y], f32 v (controller output), f32 u (actuator), f32 r,
// u8 flags: 17 + 4 n_y bytes.
constexpr size_t telemetry_sample_bytes(size_t n_y) { return 17 + 4 * n_y; }
constexpr size_t kMaxTelemetrySampleBytes = 17 + 4 * kMaxSignals;
constexpr size_t kTelemetryHeaderBytes = 10;  // u32 seq, u32 first_sample, u8 n, u8 n_y
constexpr size_t kMaxBatch = 16;

// Dead time made by the program (lecture ch. 2, 6, 13, 14: "入力 v(t) を Arduino プログラム
// で遅延させることで作った"): the controller output is delayed by N = L/Δt samples before it
// reaches the actuator. Stored as IEEE double (bit-exact with sims' delay line):
// 4096 × 8 B = 32 KB of the Due's 96 KB SRAM; L up to 4.096 s at Δt = 1 ms, 40.96 s at 10 ms.
constexpr uint16_t kMaxOutputDelay = 4096;
// id, flags, dt_us, output_delay, n_y, n: a v2 frame (9 + 8n') never has this length
constexpr size_t kSetControllerHeaderBytes = 10;
// v4: u_max, u_fault, watchdog_ms, max_samples, n, then n × (y_min, y_max): 23 + 16 n bytes;
// a v3 frame (19 + 16 n') never has this length, nor a v2 one (34 B)
constexpr size_t kSetLimitsHeaderBytes = 23;
// v4: kind, a, b, c, d (v3: kind, a, b = 17 B)
constexpr size_t kSetReferenceBytes = 33;

}  // namespace cl
