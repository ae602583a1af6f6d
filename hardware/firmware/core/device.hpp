// The device: protocol state machine + controller + safety, independent of the hardware.
//
// The Arduino sketch (and the virtual device) only glue it to the world:
//   receive(bytes, n) / frame_ready() / handle_ready()
//                                loop context: receive() parses (COBS, CRC) up to one
//                                complete frame and returns the bytes it consumed;
//                                handle_ready() applies it (the sketch calls it inside
//                                noInterrupts(), it only queues small event records);
//                                feed(bytes) = receive + handle_ready in a loop (host)
//   supervise(now_us, estop_loop_open)
//                                ISR, 1 kHz on the Due (and first thing in tick()):
//                                stamps the watchdog, trips it, latches the e-stop while
//                                the normally-closed loop is open
//   tick(now_us, sensors, n)     ISR, at every Δt with the n sensor readings in SI units
//                                (y[0 .. n_y-1]: cart/wheel position, angle, ...);
//                                returns the actuator value to write (0 unless RUNNING)
//                                = the controller output v delayed by N samples (the
//                                plant's dead time made by the program), then clamped
//   output(), drive_enabled()    the actuator value now (0 at once after ESTOP/fault) and
//                                the driver-enable line (true only in RUNNING)
//   read_tx(buf)                 loop context: builds the queued frames (CRC, COBS) and
//                                returns bytes to send to the host
// Safety (ceilings, output clamp, state window, watchdog, e-stop latch, overrun, the run's
// length) lives here so it is tested on the host; it acts on what reaches the actuator:
// e-stop, STOP and every fault zero the actuator at once (not N samples later) and clear
// the delay line. tick(), supervise() and handle_ready() never frame: they append samples
// to a sample ring and small event records to an event queue (single producer: the ISR or
// code under noInterrupts(); single consumer: read_tx()).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "controllers.hpp"
#include "delay_line.hpp"
#include "framing.hpp"
#include "protocol.hpp"

namespace cl {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// What the sketch is built for, the board's own ceilings (never settable over the wire):
// its name (HELLO_REPLY), how many sensors it reads, how its actuator takes u, the hard
// limits a run can only narrow, the longest run, the ceiling window of each signal
// (signals i >= n_windows: ±inf). "generic" (host tests): u_max 10, u_fault 10, 3600 s,
// no windows, bipolar.
struct Apparatus {
  const char* name = "generic";
  uint8_t n_sensors = kMaxSignals;
  uint8_t polarity = kPolarityBipolar;
  double u_max = 10.0;      // ceiling of the clamp |u| <= u_max
  double u_fault = 10.0;    // ceiling of the hard limit (FAULT output_limit)
  double max_run_s = 3600.0;
  uint8_t n_windows = 0;
  double y_min[kMaxSignals] = {-kInfinity, -kInfinity, -kInfinity, -kInfinity};
  double y_max[kMaxSignals] = {kInfinity, kInfinity, kInfinity, kInfinity};
  double window_min(size_t i) const { return i < n_windows ? y_min[i] : -kInfinity; }
  double window_max(size_t i) const { return i < n_windows ? y_max[i] : kInfinity; }
};

// The limits of the next run: the apparatus's ceilings until a SET_LIMITS narrows them.
struct Limits {
  double u_max = 10.0;      // |u| clamp (actuator units: V for the DAC, m/s for v_0)
  double u_fault = 10.0;    // |controller output| above this -> FAULT output_limit (never off)
  uint32_t watchdog_ms = kWatchdogDefaultMs;
  uint32_t max_samples = 0;  // the run ends by itself after this many; 0: max_run_s / Δt
  uint8_t n_windows = 0;     // windows the host sent
  // the state window of every signal (track ends ±x_max, water level window, the
  // pendulum's ±π/2): the host's for i < n_windows, the apparatus's ceiling beyond
  double y_min[kMaxSignals] = {-kInfinity, -kInfinity, -kInfinity, -kInfinity};
  double y_max[kMaxSignals] = {kInfinity, kInfinity, kInfinity, kInfinity};
};

// The limits at the apparatus's ceilings (what a device starts with).
Limits ceiling_limits(const Apparatus& a);

struct Reference {
  uint8_t kind = kRefConstant;
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0;
  double at(double t) const;  // r(t) = c + shape(t), t = k Δt since START
};

// One queued frame to build in read_tx(): the payload of ACK, NAK, STATUS, FAULT as it was
// when the event happened; TELEMETRY: its 10-byte header, the samples in the sample ring;
// HELLO_REPLY: payload[0] = the state (the rest is built from constants).
struct TxEvent {
  static constexpr size_t kPayload = 24;
  uint8_t type = 0, tag = 0, len = 0;
  uint8_t payload[kPayload] = {};
  uint16_t sample_bytes = 0;
};

class Device {
 public:
  Device();
  explicit Device(Apparatus apparatus);
  // What the board is wired to (the sketch's build choice; the virtual device's plant).
  // Resets the limits to the apparatus's ceilings.
  void set_apparatus(Apparatus apparatus);
  // The ceilings alone (the C ABI): false (nothing changed) unless u_max, u_fault and
  // max_run_s are finite > 0, polarity 0/1, n <= 4 and each window y_min < y_max (no NaN).
  // Resets the limits to the new ceilings.
  bool set_ceilings(double u_max, double u_fault, double max_run_s, uint8_t polarity,
                    size_t n, const double* y_min, const double* y_max);

  // receive side (loop context)
  size_t receive(const uint8_t* data, size_t n);
  bool frame_ready() const { return frame_ready_; }
  void handle_ready();
  void feed(const uint8_t* data, size_t n);

  // ISR context
  void supervise(uint32_t now_us, bool estop_loop_open);
  double tick(uint32_t now_us, const double* sensors, size_t n_sensors);
  double output() const { return output_; }
  bool drive_enabled() const { return state_ == State::kRunning; }

  // transmit side (loop context)
  size_t read_tx(uint8_t* out, size_t cap);
  // Bytes waiting: 0 exactly when read_tx() has nothing to give; otherwise the rest of the
  // frame being read plus an upper bound of the frames not yet built (read_tx() never
  // returns more; the encoded size is only known once read_tx() has built a frame).
  size_t tx_pending() const;
  size_t tx_built() const { return out_len_ - out_pos_; }  // built, not yet read
  size_t tx_queued() const { return size_t(ev_wr_ - ev_rd_); }  // frames not yet built

  // Hardware inputs (the sketch calls these).
  void estop_input();            // e-stop button: same latch as the ESTOP frame
  void report_overrun();         // the sketch saw the timer fire during a tick

  State state() const { return state_; }
  FaultCode last_fault() const { return fault_; }
  uint32_t dt_us() const { return dt_us_; }
  uint32_t sample_index() const { return k_; }
  const Limits& limits() const { return limits_; }
  // samples the next START allows (the run's own while RUNNING); 0: START is refused
  uint32_t max_samples() const;
  bool estop_loop_open() const { return estop_open_; }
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
  void end_run();  // max_samples reached: a normal end
  void set_state(State s);
  void send_status(uint8_t tag);
  void push_sample(uint32_t t_us, const double* y, double v, double u, double r,
                   uint8_t flags);
  void zero_output();  // actuator 0 and the delay line cleared, at once
  void flush_telemetry();
  uint32_t default_max_samples() const;
  // event queue (producer side)
  bool queue(uint8_t type, uint8_t tag, const uint8_t* payload, size_t len);
  size_t events_free() const { return kEvCap - size_t(ev_wr_ - ev_rd_); }
  // consumer side
  bool build_next_frame();
  size_t build_hello(uint8_t state, uint8_t* buf, size_t cap) const;

  FrameParser parser_;
  bool frame_ready_ = false;
  Apparatus apparatus_;
  bool host_ok_ = true;  // false after a HELLO of another version, until a v4 HELLO
  Controller ctrl_;
  DelayLine delay_;  // controller output -> actuator, N = output_delay_samples
  double v_ = 0.0;
  // SET_CONTROLLER's operating point (0.4.1): the controller sees y[0] − y_op_, the
  // actuator gets u_op_ + u; 0, 0 without it
  double u_op_ = 0.0, y_op_ = 0.0;
  // SET_CONTROLLER's n_y: the signals measured, windowed and recorded each sample (the
  // controller's count, or for the open-loop card any up to the sensors: 0.4.2)
  uint8_t n_y_ = 1;
  Limits limits_;
  Reference ref_, pending_ref_;
  bool ref_pending_ = false;
  volatile State state_ = State::kDisarmed;
  FaultCode fault_ = FaultCode::kNone;
  uint32_t dt_us_ = 1000;
  double output_ = 0.0;

  // time, watchdog, e-stop loop
  uint32_t now_us_ = 0, last_tick_us_ = 0, last_rx_us_ = 0;
  volatile bool rx_pending_ = false;  // a valid frame since the last supervise()
  bool estop_open_ = false;
  bool run_ticked_ = false, overrun_pending_ = false;
  uint32_t k_ = 0;            // sample index since START
  uint32_t run_samples_ = 0;  // the running run's max_samples

  // telemetry batch: samples go straight into the sample ring
  size_t batch_n_ = 0, batch_size_ = 10;
  uint32_t telemetry_seq_ = 0, batch_first_ = 0, batch_start_ = 0;
  bool batch_drop_ = false;  // no room when the batch began: dropped whole at its flush
  bool gap_ = false;

  // sample ring (packed sample bytes, free-running indices; producer: s_wr_)
  static constexpr size_t kSampleCap = 8192;  // a power of two
  uint8_t samples_[kSampleCap] = {};
  uint32_t s_wr_ = 0;
  volatile uint32_t s_rd_ = 0;

  // event queue (free-running indices; producer ev_wr_, consumer ev_rd_)
  static constexpr size_t kEvCap = 64;  // a power of two
  static constexpr size_t kEvReserved = 8;  // never used by telemetry: FAULT/STATUS/ACK
  TxEvent ev_[kEvCap];
  volatile uint32_t ev_wr_ = 0, ev_rd_ = 0;
  uint32_t tx_dropped_ = 0;

  // the frame being read out (read_tx)
  uint8_t out_[kMaxEncoded + 1] = {};
  size_t out_len_ = 0, out_pos_ = 0;
};

}  // namespace cl
