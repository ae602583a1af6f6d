#include "device.hpp"

#include <cmath>
#include <cstring>

namespace cl {

namespace {

double sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }  // (5.7)

bool finite(double x) { return std::isfinite(x); }

// Orders the event record before its publication (single core: a compiler barrier is
// enough between the ISR and loop()).
inline void publish_fence() {
#if defined(__GNUC__)
  __atomic_signal_fence(__ATOMIC_SEQ_CST);
#endif
}

}  // namespace

double Reference::at(double t) const {
  double s;
  switch (kind) {
    case kRefStep: s = t >= b - 1e-12 ? a : 0.0; break;      // sims.references.step
    case kRefSquare: s = a * sgn(std::sin(b * t)); break;    // a_0 sgn(sin ωt) (5.6)/(5.19)
    case kRefSine: s = a * std::sin(b * t); break;           // a_0 sin ωt (4.5)
    case kRefSweep:  // exponential sine sweep: ω(t) = b e^{d t} (fig. 4.16 experiment)
      s = d == 0.0 ? a * std::sin(b * t) : a * std::sin((b / d) * (std::exp(d * t) - 1.0));
      break;
    default: s = a;                                          // constant
  }
  return c == 0.0 ? s : c + s;  // c = 0: exactly v3's samples (no -0.0 + 0.0)
}

Limits ceiling_limits(const Apparatus& a) {
  Limits l;
  l.u_max = a.u_max;
  l.u_fault = a.u_fault;
  l.watchdog_ms = kWatchdogDefaultMs;
  l.max_samples = 0;  // max_run_s / Δt
  l.n_windows = 0;
  for (size_t i = 0; i < kMaxSignals; ++i) {
    l.y_min[i] = a.window_min(i);
    l.y_max[i] = a.window_max(i);
  }
  return l;
}

Device::Device() : limits_(ceiling_limits(apparatus_)) {}
Device::Device(Apparatus apparatus)
    : apparatus_(apparatus), limits_(ceiling_limits(apparatus)) {}

void Device::set_apparatus(Apparatus apparatus) {
  apparatus_ = apparatus;
  limits_ = ceiling_limits(apparatus_);
}

bool Device::set_ceilings(double u_max, double u_fault, double max_run_s, uint8_t polarity,
                          size_t n, const double* y_min, const double* y_max) {
  if (!(finite(u_max) && u_max > 0.0) || !(finite(u_fault) && u_fault > 0.0) ||
      !(finite(max_run_s) && max_run_s > 0.0) || polarity > kPolarityUnipolar ||
      n > kMaxSignals || (n > 0 && (!y_min || !y_max)))
    return false;
  for (size_t i = 0; i < n; ++i)
    if (std::isnan(y_min[i]) || std::isnan(y_max[i]) || !(y_min[i] < y_max[i])) return false;
  Apparatus a = apparatus_;
  a.u_max = u_max;
  a.u_fault = u_fault;
  a.max_run_s = max_run_s;
  a.polarity = polarity;
  a.n_windows = uint8_t(n);
  for (size_t i = 0; i < kMaxSignals; ++i) {
    a.y_min[i] = i < n ? y_min[i] : -kInfinity;
    a.y_max[i] = i < n ? y_max[i] : kInfinity;
  }
  set_apparatus(a);
  return true;
}

uint32_t Device::default_max_samples() const {
  const double n = std::floor(apparatus_.max_run_s * 1e6 / double(dt_us_));
  if (!(n >= 0.0)) return 0;
  return n >= 4294967295.0 ? 0xFFFFFFFFu : uint32_t(n);
}

uint32_t Device::max_samples() const {
  if (state_ == State::kRunning) return run_samples_;
  return limits_.max_samples ? limits_.max_samples : default_max_samples();
}

// ---------------------------------------------------------------- receive

size_t Device::receive(const uint8_t* data, size_t n) {
  if (frame_ready_) return 0;  // handle_ready() first
  for (size_t i = 0; i < n; ++i) {
    if (parser_.push(data[i])) {
      frame_ready_ = true;
      return i + 1;
    }
  }
  return n;
}

void Device::handle_ready() {
  if (!frame_ready_) return;
  frame_ready_ = false;
  handle(parser_.frame());
}

void Device::feed(const uint8_t* data, size_t n) {
  handle_ready();
  size_t i = 0;
  while (i < n) {
    i += receive(data + i, n - i);
    handle_ready();
  }
}

void Device::handle(const Frame& f) {
  rx_pending_ = true;  // any valid frame feeds the watchdog (stamped at the next supervise)
  // A host that said HELLO with another version is not configured or started (v3 §4):
  // only what makes the apparatus safe (STOP, ESTOP) and the status still work.
  if (!host_ok_ && (f.type == kSetController || f.type == kSetLimits ||
                    f.type == kSetReference || f.type == kArm || f.type == kStart))
    return nak(f, NakReason::kBadVersion);
  switch (f.type) {
    case kHello: on_hello(f); break;
    case kSetController: on_set_controller(f); break;
    case kSetLimits: on_set_limits(f); break;
    case kSetReference: on_set_reference(f); break;
    case kArm: on_arm(f); break;
    case kStart: on_start(f); break;
    case kStop: on_stop(f); break;
    case kEstop: on_estop(f); break;
    case kHeartbeat:
      if (f.len != 0) nak(f, NakReason::kBadLength);
      break;  // not answered: it only feeds the watchdog
    case kGetStatus:
      if (f.len != 0) nak(f, NakReason::kBadLength);
      else send_status(f.tag);
      break;
    default: nak(f, NakReason::kUnknownType);
  }
}

void Device::on_hello(const Frame& f) {
  if (f.len != 1) return nak(f, NakReason::kBadLength);
  // The reply is sent whatever the host's version: its prefix is the v1 one, so an older
  // host reads protocol = 4 and reports the mismatch; until it says HELLO 4 this device
  // refuses its configuration (NAK BAD_VERSION). Built in read_tx (loop context).
  host_ok_ = f.payload[0] == kProtocolVersion;
  const uint8_t state = uint8_t(state_);
  queue(kHelloReply, f.tag, &state, 1);
}

size_t Device::build_hello(uint8_t state, uint8_t* buf, size_t cap) const {
  Writer w(buf, cap);
  w.u8(kProtocolVersion);
  w.str(kFirmwareVersion);
  w.u32(kDtMinUs);
  w.u32(kDtMaxUs);
  w.u16(uint16_t(kMaxPayload));
  w.u8(state);
  w.u8(kNumControllers);
  for (uint8_t id = 0; id < kNumControllers; ++id) {
    const ControllerInfo* info = controller_info(id);
    w.u8(info->id);
    w.u8(info->min_params);
    w.u8(info->max_params);
    w.u8(info->dt_index);
    w.str(info->name);
  }
  w.u16(kMaxOutputDelay);  // v2: appended, so the v1 prefix still parses
  w.u8(uint8_t(kMaxSignals));  // v3: measured signals per sample, the apparatus
  w.u8(apparatus_.n_sensors);
  w.str(apparatus_.name);
  // v4: the apparatus's ceilings, the watchdog range, the ceiling windows
  w.u8(apparatus_.polarity);
  w.f64(apparatus_.u_max);
  w.f64(apparatus_.u_fault);
  w.f64(apparatus_.max_run_s);
  w.u16(uint16_t(kWatchdogMinMs));
  w.u16(uint16_t(kWatchdogMaxMs));
  w.u8(apparatus_.n_windows);
  for (size_t i = 0; i < apparatus_.n_windows && i < kMaxSignals; ++i) {
    w.f64(apparatus_.y_min[i]);
    w.f64(apparatus_.y_max[i]);
  }
  return w.ok() ? w.size() : 0;
}

static bool configurable(State s) {
  return s == State::kDisarmed || s == State::kFault || s == State::kEstopped;
}

void Device::on_set_controller(const Frame& f) {
  if (!configurable(state_)) return nak(f, NakReason::kBadState);
  // v3: id:u8 flags:u8 dt_us:u32 output_delay_samples:u16 n_y:u8 n:u8 params:f64[n]
  // [F_v K_a]. A v2 frame has length 9 + 8n' (+16), never 10 + 8n (+16): BAD_LENGTH.
  if (f.len < kSetControllerHeaderBytes) return nak(f, NakReason::kBadLength);
  Reader rd(f.payload, f.len);
  uint8_t id = rd.u8(), flags = rd.u8();
  uint32_t dt_us = rd.u32();
  uint16_t delay = rd.u16();
  uint8_t n_y = rd.u8();
  uint8_t n = rd.u8();
  bool cascade = (flags & kFlagCascadeVelocityLoop) != 0;
  bool operating_point = (flags & kFlagOperatingPoint) != 0;
  size_t expect = kSetControllerHeaderBytes + 8 * size_t(n) + (cascade ? 16 : 0) +
                  (operating_point ? 16 : 0);
  if (f.len != expect) return nak(f, NakReason::kBadLength);
  if (flags & ~(kFlagCascadeVelocityLoop | kFlagOperatingPoint))
    return nak(f, NakReason::kBadParamValue);
  if (n > kMaxParams) return nak(f, NakReason::kBadParamCount);
  if (delay > kMaxOutputDelay) return nak(f, NakReason::kBadDelay);
  double p[kMaxParams];
  for (size_t i = 0; i < n; ++i) p[i] = rd.f64();
  double F_v = 0.0, K_a = 1.0;
  if (cascade) {
    F_v = rd.f64();
    K_a = rd.f64();
    if (id == kCtrlCartVelocity) return nak(f, NakReason::kBadParamValue);
    if (!(finite(F_v) && F_v > 0.0)) return nak(f, NakReason::kBadParamValue, n);
    if (!(finite(K_a) && K_a > 0.0)) return nak(f, NakReason::kBadParamValue, uint8_t(n + 1));
  }
  // the operating point: |u_op| below the apparatus's clamp ceiling (START checks
  // |u_op| + u_max against it), of the apparatus's polarity; fields n (+2 with the cascade)
  double u_op = 0.0, y_op = 0.0;
  if (operating_point) {
    const uint8_t at = uint8_t(n + (cascade ? 2 : 0));
    u_op = rd.f64();
    y_op = rd.f64();
    if (!finite(u_op) || !(std::fabs(u_op) < apparatus_.u_max) ||
        (apparatus_.polarity == kPolarityUnipolar && u_op < 0.0))
      return nak(f, NakReason::kBadParamValue, at);
    if (!finite(y_op)) return nak(f, NakReason::kBadParamValue, uint8_t(at + 1));
  }
  Validation v = validate_controller(id, dt_us, p, n);
  if (!v.ok()) return nak(f, v.reason, v.detail);
  // the apparatus must have the sensors the controller reads (a cart cannot run the
  // pendulum's state feedback), and n_y must be what the params say; the open-loop card
  // reads none, so it records as many as there are (0.4.2: fig. 12.5's x beside the level)
  const bool counted = id != kCtrlOpenLoop;
  if (n_y == 0 || n_y > apparatus_.n_sensors ||
      (counted && n_y != controller_signal_count(id, p, n)))
    return nak(f, NakReason::kBadSignals);
  ctrl_.configure(id, dt_us, p, n, cascade, F_v, K_a);
  n_y_ = n_y;  // measured and recorded; the controller reads the first ctrl_.n_y()
  u_op_ = u_op;
  y_op_ = y_op;
  delay_.set_length(delay);  // validated above: always succeeds
  dt_us_ = dt_us;
  size_t b = 10000 / dt_us;  // one telemetry frame per ~10 ms
  batch_size_ = b < 1 ? 1 : (b > kMaxBatch ? kMaxBatch : b);
  ack(f);
}

void Device::on_set_limits(const Frame& f) {
  if (!configurable(state_)) return nak(f, NakReason::kBadState);
  // v4: u_max:f64 u_fault:f64 watchdog_ms:u16 max_samples:u32 n:u8 then
  // n x (y_min:f64 y_max:f64). A run can only narrow the apparatus's ceilings.
  if (f.len < kSetLimitsHeaderBytes) return nak(f, NakReason::kBadLength);
  Reader rd(f.payload, f.len);
  Limits l = ceiling_limits(apparatus_);
  const double u_max = rd.f64(), u_fault = rd.f64();
  const uint16_t watchdog_ms = rd.u16();
  const uint32_t max_samples = rd.u32();
  const uint8_t n = rd.u8();
  if (f.len != kSetLimitsHeaderBytes + 16 * size_t(n)) return nak(f, NakReason::kBadLength);
  if (!(finite(u_max) && u_max > 0.0 && u_max <= apparatus_.u_max))
    return nak(f, NakReason::kBadLimits, 0);
  if (!(finite(u_fault) && u_fault >= 0.0 && u_fault <= apparatus_.u_fault))
    return nak(f, NakReason::kBadLimits, 1);
  if (watchdog_ms < kWatchdogMinMs || watchdog_ms > kWatchdogMaxMs)
    return nak(f, NakReason::kBadLimits, 2);
  if (max_samples < 1) return nak(f, NakReason::kBadLimits, 3);
  if (n > kMaxSignals) return nak(f, NakReason::kBadLimits, 4);
  l.u_max = u_max;
  l.u_fault = u_fault == 0.0 ? apparatus_.u_fault : u_fault;  // 0: the ceiling, never off
  l.watchdog_ms = watchdog_ms;
  l.max_samples = max_samples;
  l.n_windows = n;
  for (uint8_t i = 0; i < n; ++i) {
    const double lo = rd.f64(), hi = rd.f64();
    // inside the ceiling window (±inf only where the ceiling is infinite)
    if (std::isnan(lo) || std::isnan(hi) || !(lo < hi) || lo < apparatus_.window_min(i) ||
        hi > apparatus_.window_max(i))
      return nak(f, NakReason::kBadLimits, uint8_t(5 + i));  // window i
    l.y_min[i] = lo;
    l.y_max[i] = hi;
  }
  limits_ = l;
  ack(f);
}

void Device::on_set_reference(const Frame& f) {
  // v4: kind:u8 a:f64 b:f64 c:f64 d:f64, r(t) = c + shape(t)
  if (f.len != kSetReferenceBytes) return nak(f, NakReason::kBadLength);
  Reader rd(f.payload, f.len);
  Reference r;
  r.kind = rd.u8();
  r.a = rd.f64();
  r.b = rd.f64();
  r.c = rd.f64();
  r.d = rd.f64();
  if (r.kind > kRefSweep || !finite(r.a) || !finite(r.b) || !finite(r.c) || !finite(r.d))
    return nak(f, NakReason::kBadReference);
  if (r.kind == kRefSweep && !(r.b > 0.0 && r.d >= 0.0))
    return nak(f, NakReason::kBadReference);
  if (state_ == State::kRunning) {  // latest wins, applied at the next sample
    pending_ref_ = r;
    ref_pending_ = true;
  } else {
    ref_ = r;
    ref_pending_ = false;
  }
  ack(f);
}

void Device::on_arm(const Frame& f) {
  if (f.len != 0) return nak(f, NakReason::kBadLength);
  if (estop_open_) return nak(f, NakReason::kEstopActive);  // the loop is open now
  if (state_ == State::kRunning) return nak(f, NakReason::kBadState);
  if (!ctrl_.configured()) return nak(f, NakReason::kNoController);
  fault_ = FaultCode::kNone;
  ack(f);
  if (state_ != State::kArmed) set_state(State::kArmed);
}

void Device::on_start(const Frame& f) {
  if (f.len != 0) return nak(f, NakReason::kBadLength);
  if (estop_open_) return nak(f, NakReason::kEstopActive);
  switch (state_) {
    case State::kArmed: break;
    case State::kEstopped: return nak(f, NakReason::kEstopLatched);
    case State::kFault: return nak(f, NakReason::kFaultLatched);
    case State::kDisarmed: return nak(f, NakReason::kNotArmed);
    default: return nak(f, NakReason::kBadState);
  }
  // the run's length: max_samples x Δt within the apparatus's longest run
  const uint32_t ms = max_samples();
  if (ms == 0 || double(uint64_t(ms) * uint64_t(dt_us_)) > apparatus_.max_run_s * 1e6)
    return nak(f, NakReason::kBadLimits, 3);
  // around an operating point the actuator reaches |u_op| + u_max: within the ceiling
  if (std::fabs(u_op_) + limits_.u_max > apparatus_.u_max)
    return nak(f, NakReason::kBadLimits, 0);
  run_samples_ = ms;
  ctrl_.reset();  // sims' state0: zeros
  delay_.clear();  // sims' delay line starts with zeros
  v_ = 0.0;
  k_ = 0;
  batch_n_ = 0;
  batch_drop_ = false;
  telemetry_seq_ = 0;
  gap_ = false;
  run_ticked_ = false;
  overrun_pending_ = false;
  ack(f);
  set_state(State::kRunning);
}

void Device::on_stop(const Frame& f) {
  if (f.len != 0) return nak(f, NakReason::kBadLength);
  if (state_ == State::kEstopped) return nak(f, NakReason::kEstopLatched);
  zero_output();
  if (state_ == State::kRunning) flush_telemetry();
  ack(f);
  if (state_ != State::kDisarmed) set_state(State::kDisarmed);
}

void Device::on_estop(const Frame& f) {
  if (f.len != 0) return nak(f, NakReason::kBadLength);
  estop_input();
  ack(f);
}

void Device::estop_input() {
  zero_output();  // at once, not at the next tick, and not N samples later
  State prev = state_;
  if (prev == State::kRunning) flush_telemetry();
  fault_ = FaultCode::kEstop;
  uint8_t buf[18];
  Writer w(buf, sizeof buf);
  w.u8(uint8_t(FaultCode::kEstop));
  w.u8(uint8_t(prev));
  w.u32(now_us_);
  w.u32(k_);
  w.f64(0.0);
  queue(kFault, 0, buf, w.size());
  if (prev != State::kEstopped) set_state(State::kEstopped);
}

void Device::report_overrun() { overrun_pending_ = true; }

// ---------------------------------------------------------------- supervise, tick

void Device::supervise(uint32_t now_us, bool estop_loop_open) {
  now_us_ = now_us;
  if (rx_pending_) {  // frames since the last call: stamped now (at most 1 ms late)
    last_rx_us_ = now_us;
    rx_pending_ = false;
  }
  // the normally-closed e-stop loop: open = button pressed or a broken wire. Latched once
  // (FAULT estop + STATUS); ARM and START are refused while it stays open.
  estop_open_ = estop_loop_open;
  if (estop_loop_open && state_ != State::kEstopped) estop_input();
  if (state_ == State::kArmed || state_ == State::kRunning) {
    const uint32_t quiet_us = now_us - last_rx_us_;  // wraps correctly (unsigned)
    if (quiet_us >= limits_.watchdog_ms * 1000u) fault(FaultCode::kWatchdog, quiet_us * 1e-3);
  }
}

double Device::tick(uint32_t now_us, const double* sensors, size_t n_sensors) {
  supervise(now_us, estop_open_);  // the watchdog and the e-stop loop first
  if (state_ != State::kRunning) {
    zero_output();
    return output_;
  }
  if (k_ >= run_samples_) {  // max_samples taken (the last one held for its Δt): done
    end_run();
    return output_;
  }
  // overrun: a late tick (ISR blocked) or one the sketch reported
  if (overrun_pending_ ||
      (run_ticked_ && now_us - last_tick_us_ > dt_us_ + dt_us_ / 2)) {
    overrun_pending_ = false;
    fault(FaultCode::kOverrun, double(now_us - last_tick_us_));
    return output_;
  }
  last_tick_us_ = now_us;
  run_ticked_ = true;

  uint8_t flags = 0;
  if (ref_pending_) {
    ref_ = pending_ref_;
    ref_pending_ = false;
    flags |= kSampleRefChanged;
  }
  const uint32_t quiet_us = now_us - last_rx_us_;
  if (2 * quiet_us > limits_.watchdog_ms * 1000u) flags |= kSampleHostQuiet;
  const size_t n_y = n_y_;
  double y[kMaxSignals];
  for (size_t i = 0; i < n_y; ++i) {
    y[i] = i < n_sensors ? sensors[i] : NAN;  // a missing sensor is a sensor fault
    if (!finite(y[i])) {
      fault(FaultCode::kSensor, y[i]);
      return output_;
    }
  }
  for (size_t i = 0; i < n_y; ++i) {
    // track ends, water level window, the pendulum beyond ±π/2 (the host's window or the
    // apparatus's ceiling window; ±inf: none)
    if (y[i] < limits_.y_min[i] || y[i] > limits_.y_max[i]) {
      fault(FaultCode::kStateLimit, y[i]);
      return output_;
    }
  }
  y[0] -= y_op_;  // deviation variables (y_op = 0: the same bits)
  const double dt = double(dt_us_) / 1e6;
  const double t = double(k_) * dt;  // sims: t = arange(n) * dt
  const double r = ref_.at(t);
  // controller output v (after its own saturation); the controller sees its own undelayed v
  const double v = ctrl_.output(y, r);
  // Checked before v enters the delay line (so a bad value never reaches the actuator).
  // Without the cascade v is the future actuator value: the hard limit applies to it now.
  if (!finite(v) || (!ctrl_.cascade() && std::fabs(v) > limits_.u_fault)) {
    fault(FaultCode::kOutputLimit, v);
    return output_;
  }
  // dead time made by the program: v of N samples ago (0 for the first N samples)
  const double w = delay_.step(v);
  double u = ctrl_.actuate(y, w);  // cascade: fig. 4.11 velocity loop on the delayed v_0
  if (!finite(u) || std::fabs(u) > limits_.u_fault) {
    fault(FaultCode::kOutputLimit, u);
    return output_;
  }
  if (u > limits_.u_max || u < -limits_.u_max) {  // the clamp acts on the actuator value
    u = saturation(u, limits_.u_max);
    flags |= kSampleClamped;
  }
  if (apparatus_.polarity == kPolarityUnipolar && u_op_ + u < 0.0) {  // a pump cannot suck
    u = 0.0 - u_op_;
    flags |= kSampleClamped;
  }
  v_ = v;
  output_ = u_op_ + u;  // the actuator; telemetry keeps the controller's deviation u
  push_sample(now_us, y, v, u, r, flags);
  ++k_;
  return output_;
}

void Device::zero_output() {
  output_ = 0.0;
  v_ = 0.0;
  delay_.clear();  // nothing stale comes out after a re-arm
}

void Device::end_run() {
  zero_output();
  flush_telemetry();
  set_state(State::kDisarmed);  // STATUS; no FAULT: a normal end
}

void Device::fault(FaultCode code, double value) {
  State prev = state_;
  zero_output();
  if (prev == State::kRunning) flush_telemetry();
  fault_ = code;
  uint8_t buf[18];
  Writer w(buf, sizeof buf);
  w.u8(uint8_t(code));
  w.u8(uint8_t(prev));
  w.u32(now_us_);
  w.u32(k_);
  w.f64(value);
  queue(kFault, 0, buf, w.size());
  set_state(State::kFault);
}

void Device::set_state(State s) {
  state_ = s;
  if (s != State::kRunning) zero_output();
  send_status(0);
}

// ---------------------------------------------------------------- event queue

void Device::ack(const Frame& f) {
  uint8_t b = f.type;
  queue(kAck, f.tag, &b, 1);
}

void Device::nak(const Frame& f, NakReason reason, uint8_t detail) {
  uint8_t b[3] = {f.type, uint8_t(reason), detail};
  queue(kNak, f.tag, b, 3);
}

void Device::send_status(uint8_t tag) {
  uint8_t buf[TxEvent::kPayload];
  Writer w(buf, sizeof buf);
  w.u8(uint8_t(state_));
  w.u8(uint8_t(fault_));
  w.u8(ctrl_.configured() ? ctrl_.id() : 0xFF);
  w.u32(dt_us_);
  w.u32(k_);
  w.u32(parser_.stats().frames_ok);
  w.u32(parser_.stats().errors());
  w.u32(tx_dropped_);
  queue(kStatus, tag, buf, w.size());
}

bool Device::queue(uint8_t type, uint8_t tag, const uint8_t* payload, size_t len) {
  if (events_free() == 0 || len > TxEvent::kPayload) {  // whole frames only
    ++tx_dropped_;
    return false;
  }
  TxEvent& e = ev_[ev_wr_ % kEvCap];
  e.type = type;
  e.tag = tag;
  e.len = uint8_t(len);
  if (len) std::memcpy(e.payload, payload, len);
  e.sample_bytes = 0;
  publish_fence();
  ev_wr_ = ev_wr_ + 1;
  return true;
}

void Device::push_sample(uint32_t t_us, const double* y, double v, double u, double r,
                         uint8_t flags) {
  const size_t n_y = n_y_, size = telemetry_sample_bytes(n_y);
  if (batch_n_ == 0) {  // a new batch: room for all of it, or it is dropped whole
    batch_first_ = k_;
    batch_start_ = s_wr_;
    const size_t used = size_t(s_wr_ - s_rd_);
    batch_drop_ = kSampleCap - used < batch_size_ * size || events_free() <= kEvReserved;
  }
  if (!batch_drop_) {
    if (gap_) {
      flags |= kSampleGap;
      gap_ = false;
    }
    uint8_t b[kMaxTelemetrySampleBytes];
    Writer w(b, sizeof b);
    w.u32(t_us);
    for (size_t i = 0; i < n_y; ++i) w.f32(float(y[i]));
    w.f32(float(v));
    w.f32(float(u));
    w.f32(float(r));
    w.u8(flags);
    for (size_t i = 0; i < size; ++i) samples_[(s_wr_ + i) % kSampleCap] = b[i];
    s_wr_ += uint32_t(size);
  }
  if (++batch_n_ >= batch_size_) flush_telemetry();
}

void Device::flush_telemetry() {
  if (batch_n_ == 0) return;
  const uint32_t seq = telemetry_seq_++;  // a dropped frame leaves a gap in seq
  const uint32_t bytes = s_wr_ - batch_start_;
  if (batch_drop_ || events_free() <= kEvReserved) {
    s_wr_ = batch_start_;  // unpublished: forget this batch's samples
    ++tx_dropped_;
    gap_ = true;
  } else {
    TxEvent& e = ev_[ev_wr_ % kEvCap];
    e.type = kTelemetry;
    e.tag = 0;
    Writer w(e.payload, TxEvent::kPayload);
    w.u32(seq);
    w.u32(batch_first_);
    w.u8(uint8_t(batch_n_));
    w.u8(n_y_);
    e.len = uint8_t(w.size());
    e.sample_bytes = uint16_t(bytes);
    publish_fence();
    ev_wr_ = ev_wr_ + 1;
  }
  batch_n_ = 0;
  batch_drop_ = false;
}

// ---------------------------------------------------------------- transmit (loop)

bool Device::build_next_frame() {
  if (ev_rd_ == ev_wr_) return false;
  publish_fence();
  const TxEvent& e = ev_[ev_rd_ % kEvCap];
  uint8_t payload[kMaxPayload];
  size_t len = 0;
  if (e.type == kHelloReply) {
    len = build_hello(e.payload[0], payload, sizeof payload);
  } else {
    std::memcpy(payload, e.payload, e.len);
    len = e.len;
    if (e.type == kTelemetry) {
      const uint32_t rd = s_rd_;
      for (size_t i = 0; i < e.sample_bytes && len < sizeof payload; ++i)
        payload[len++] = samples_[(rd + i) % kSampleCap];
      publish_fence();
      s_rd_ = rd + e.sample_bytes;
    }
  }
  out_len_ = encode_frame(e.type, e.tag, payload, len, out_, sizeof out_);
  out_pos_ = 0;
  publish_fence();
  ev_rd_ = ev_rd_ + 1;
  return true;
}

size_t Device::tx_pending() const {
  size_t n = out_len_ - out_pos_;
  const uint32_t wr = ev_wr_;
  for (uint32_t i = ev_rd_; i != wr; ++i) {
    const TxEvent& e = ev_[i % kEvCap];
    const size_t payload = e.type == kHelloReply ? kMaxPayload : size_t(e.len) + e.sample_bytes;
    const size_t decoded = payload + kFrameOverhead;
    n += decoded + decoded / 254 + 1 + 1;  // COBS overhead + the delimiter
  }
  return n;
}

size_t Device::read_tx(uint8_t* out, size_t cap) {
  size_t n = 0;
  while (n < cap) {
    if (out_pos_ >= out_len_ && !build_next_frame()) break;
    size_t m = out_len_ - out_pos_;
    if (m > cap - n) m = cap - n;
    if (m) std::memcpy(out + n, out_ + out_pos_, m);
    out_pos_ += m;
    n += m;
  }
  return n;
}

}  // namespace cl
