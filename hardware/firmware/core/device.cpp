#include "device.hpp"

#include <cmath>

namespace cl {

namespace {

double sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }  // (5.7)

bool finite(double x) { return std::isfinite(x); }

}  // namespace

double Reference::at(double t) const {
  switch (kind) {
    case kRefStep: return t >= b - 1e-12 ? a : 0.0;      // sims.references.step
    case kRefSquare: return a * sgn(std::sin(b * t));    // a_0 sgn(sin ωt) (5.6)/(5.19)
    case kRefSine: return a * std::sin(b * t);           // a_0 sin ωt (4.5)
    default: return a;                                   // constant
  }
}

Device::Device() {}
Device::Device(Apparatus apparatus) : apparatus_(apparatus) {}

// ---------------------------------------------------------------- receive

void Device::feed(const uint8_t* data, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (parser_.push(data[i])) handle(parser_.frame());
  }
}

void Device::handle(const Frame& f) {
  rx_since_tick_ = true;  // any valid frame feeds the watchdog (stamped at the next tick)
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
  // host reads protocol = 3 and reports the mismatch; until it says HELLO 3 this device
  // refuses its configuration (NAK BAD_VERSION).
  host_ok_ = f.payload[0] == kProtocolVersion;
  uint8_t buf[kMaxPayload];
  Writer w(buf, sizeof buf);
  w.u8(kProtocolVersion);
  w.str(kFirmwareVersion);
  w.u32(kDtMinUs);
  w.u32(kDtMaxUs);
  w.u16(uint16_t(kMaxPayload));
  w.u8(uint8_t(state_));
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
  send(kHelloReply, f.tag, buf, w.size());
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
  size_t expect = kSetControllerHeaderBytes + 8 * size_t(n) + (cascade ? 16 : 0);
  if (f.len != expect) return nak(f, NakReason::kBadLength);
  if (flags & ~kFlagCascadeVelocityLoop) return nak(f, NakReason::kBadParamValue);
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
  Validation v = validate_controller(id, dt_us, p, n);
  if (!v.ok()) return nak(f, v.reason, v.detail);
  // the apparatus must have the sensors the controller reads (a cart cannot run the
  // pendulum's state feedback), and n_y must be what the params say
  if (n_y == 0 || n_y > apparatus_.n_sensors || n_y != controller_signal_count(id, p, n))
    return nak(f, NakReason::kBadSignals);
  ctrl_.configure(id, dt_us, p, n, cascade, F_v, K_a);
  delay_.set_length(delay);  // validated above: always succeeds
  dt_us_ = dt_us;
  size_t b = 10000 / dt_us;  // one telemetry frame per ~10 ms
  batch_size_ = b < 1 ? 1 : (b > kMaxBatch ? kMaxBatch : b);
  ack(f);
}

void Device::on_set_limits(const Frame& f) {
  if (!configurable(state_)) return nak(f, NakReason::kBadState);
  // v3: u_max:f64 u_fault:f64 watchdog_ms:u16 n:u8 then n x (y_min:f64 y_max:f64)
  if (f.len < kSetLimitsHeaderBytes) return nak(f, NakReason::kBadLength);
  Reader rd(f.payload, f.len);
  Limits l;
  l.u_max = rd.f64();
  l.u_fault = rd.f64();
  l.watchdog_ms = rd.u16();
  const uint8_t n = rd.u8();
  if (f.len != kSetLimitsHeaderBytes + 16 * size_t(n)) return nak(f, NakReason::kBadLength);
  if (!(finite(l.u_max) && l.u_max > 0.0)) return nak(f, NakReason::kBadLimits, 0);
  if (!(finite(l.u_fault) && l.u_fault >= 0.0)) return nak(f, NakReason::kBadLimits, 1);
  if (l.watchdog_ms < kWatchdogMinMs || l.watchdog_ms > kWatchdogMaxMs)
    return nak(f, NakReason::kBadLimits, 2);
  if (n > kMaxSignals) return nak(f, NakReason::kBadLimits, 3);
  l.n_windows = n;
  for (uint8_t i = 0; i < n; ++i) {
    l.y_min[i] = rd.f64();
    l.y_max[i] = rd.f64();
    if (std::isnan(l.y_min[i]) || std::isnan(l.y_max[i]) || !(l.y_min[i] < l.y_max[i]))
      return nak(f, NakReason::kBadLimits, uint8_t(4 + i));  // window i
  }
  limits_ = l;
  ack(f);
}

void Device::on_set_reference(const Frame& f) {
  if (f.len != 17) return nak(f, NakReason::kBadLength);
  Reader rd(f.payload, f.len);
  Reference r;
  r.kind = rd.u8();
  r.a = rd.f64();
  r.b = rd.f64();
  if (r.kind > kRefSine || !finite(r.a) || !finite(r.b))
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
  if (state_ == State::kRunning) return nak(f, NakReason::kBadState);
  if (!ctrl_.configured()) return nak(f, NakReason::kNoController);
  fault_ = FaultCode::kNone;
  ack(f);
  if (state_ != State::kArmed) set_state(State::kArmed);
}

void Device::on_start(const Frame& f) {
  if (f.len != 0) return nak(f, NakReason::kBadLength);
  switch (state_) {
    case State::kArmed: break;
    case State::kEstopped: return nak(f, NakReason::kEstopLatched);
    case State::kFault: return nak(f, NakReason::kFaultLatched);
    case State::kDisarmed: return nak(f, NakReason::kNotArmed);
    default: return nak(f, NakReason::kBadState);
  }
  ctrl_.reset();  // sims' state0: zeros
  delay_.clear();  // sims' delay line starts with zeros
  v_ = 0.0;
  k_ = 0;
  batch_n_ = 0;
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
  send(kFault, 0, buf, w.size());
  if (prev != State::kEstopped) set_state(State::kEstopped);
}

void Device::report_overrun() { overrun_pending_ = true; }

// ---------------------------------------------------------------- tick

double Device::tick(uint32_t now_us, const double* sensors, size_t n_sensors) {
  now_us_ = now_us;
  if (rx_since_tick_) {
    last_rx_us_ = now_us;
    rx_since_tick_ = false;
  }
  const uint32_t quiet_us = now_us - last_rx_us_;  // wraps correctly (unsigned)
  const uint32_t timeout_us = limits_.watchdog_ms * 1000u;
  if (state_ == State::kArmed || state_ == State::kRunning) {
    if (quiet_us >= timeout_us) fault(FaultCode::kWatchdog, quiet_us * 1e-3);
  }
  if (state_ != State::kRunning) {
    zero_output();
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
  if (2 * quiet_us > timeout_us) flags |= kSampleHostQuiet;
  const size_t n_y = ctrl_.n_y();
  double y[kMaxSignals];
  for (size_t i = 0; i < n_y; ++i) {
    y[i] = i < n_sensors ? sensors[i] : NAN;  // a missing sensor is a sensor fault
    if (!finite(y[i])) {
      fault(FaultCode::kSensor, y[i]);
      return output_;
    }
  }
  for (size_t i = 0; i < n_y && i < limits_.n_windows; ++i) {
    // track ends, water level window, the pendulum beyond ±π/2
    if (y[i] < limits_.y_min[i] || y[i] > limits_.y_max[i]) {
      fault(FaultCode::kStateLimit, y[i]);
      return output_;
    }
  }
  const double dt = double(dt_us_) / 1e6;
  const double t = double(k_) * dt;  // sims: t = arange(n) * dt
  const double r = ref_.at(t);
  // controller output v (after its own saturation); the controller sees its own undelayed v
  const double v = ctrl_.output(y, r);
  const bool hard_limit = limits_.u_fault > 0.0;
  // Checked before v enters the delay line (so a bad value never reaches the actuator).
  // Without the cascade v is the future actuator value: the hard limit applies to it now.
  if (!finite(v) ||
      (!ctrl_.cascade() && hard_limit && std::fabs(v) > limits_.u_fault)) {
    fault(FaultCode::kOutputLimit, v);
    return output_;
  }
  // dead time made by the program: v of N samples ago (0 for the first N samples)
  const double w = delay_.step(v);
  double u = ctrl_.actuate(y, w);  // cascade: fig. 4.11 velocity loop on the delayed v_0
  if (!finite(u) || (hard_limit && std::fabs(u) > limits_.u_fault)) {
    fault(FaultCode::kOutputLimit, u);
    return output_;
  }
  if (u > limits_.u_max || u < -limits_.u_max) {  // the clamp acts on the actuator value
    u = saturation(u, limits_.u_max);
    flags |= kSampleClamped;
  }
  v_ = v;
  output_ = u;
  push_sample(now_us, y, v, u, r, flags);
  ++k_;
  return output_;
}

void Device::zero_output() {
  output_ = 0.0;
  v_ = 0.0;
  delay_.clear();  // nothing stale comes out after a re-arm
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
  send(kFault, 0, buf, w.size());
  set_state(State::kFault);
}

void Device::set_state(State s) {
  state_ = s;
  if (s != State::kRunning) zero_output();
  send_status(0);
}

// ---------------------------------------------------------------- transmit

void Device::ack(const Frame& f) {
  uint8_t b = f.type;
  send(kAck, f.tag, &b, 1);
}

void Device::nak(const Frame& f, NakReason reason, uint8_t detail) {
  uint8_t b[3] = {f.type, uint8_t(reason), detail};
  send(kNak, f.tag, b, 3);
}

void Device::send_status(uint8_t tag) {
  uint8_t buf[32];
  Writer w(buf, sizeof buf);
  w.u8(uint8_t(state_));
  w.u8(uint8_t(fault_));
  w.u8(ctrl_.configured() ? ctrl_.id() : 0xFF);
  w.u32(dt_us_);
  w.u32(k_);
  w.u32(parser_.stats().frames_ok);
  w.u32(parser_.stats().errors());
  w.u32(tx_dropped_);
  send(kStatus, tag, buf, w.size());
}

void Device::push_sample(uint32_t t_us, const double* y, double v, double u, double r,
                         uint8_t flags) {
  if (batch_n_ == 0) batch_first_ = k_;
  if (gap_) {
    flags |= kSampleGap;
    gap_ = false;
  }
  const size_t n_y = ctrl_.n_y(), size = telemetry_sample_bytes(n_y);
  Writer w(batch_ + kTelemetryHeaderBytes + batch_n_ * size, size);
  w.u32(t_us);
  for (size_t i = 0; i < n_y; ++i) w.f32(float(y[i]));
  w.f32(float(v));
  w.f32(float(u));
  w.f32(float(r));
  w.u8(flags);
  if (++batch_n_ >= batch_size_) flush_telemetry();
}

void Device::flush_telemetry() {
  if (batch_n_ == 0) return;
  Writer w(batch_, kTelemetryHeaderBytes);
  w.u32(telemetry_seq_++);
  w.u32(batch_first_);
  w.u8(uint8_t(batch_n_));
  w.u8(uint8_t(ctrl_.n_y()));
  size_t before = tx_dropped_;
  send(kTelemetry, 0, batch_,
       kTelemetryHeaderBytes + batch_n_ * telemetry_sample_bytes(ctrl_.n_y()));
  if (tx_dropped_ != before) gap_ = true;
  batch_n_ = 0;
}

void Device::send(uint8_t type, uint8_t tag, const uint8_t* payload, size_t len) {
  uint8_t wire[kMaxEncoded + 1];
  size_t n = encode_frame(type, tag, payload, len, wire, sizeof wire);
  if (n == 0 || kTxCap - tx_count_ < n) {  // whole frames only: never a torn frame
    ++tx_dropped_;
    return;
  }
  for (size_t i = 0; i < n; ++i) tx_[(tx_head_ + tx_count_ + i) % kTxCap] = wire[i];
  tx_count_ += n;
}

size_t Device::read_tx(uint8_t* out, size_t cap) {
  size_t n = tx_count_ < cap ? tx_count_ : cap;
  for (size_t i = 0; i < n; ++i) out[i] = tx_[(tx_head_ + i) % kTxCap];
  tx_head_ = (tx_head_ + n) % kTxCap;
  tx_count_ -= n;
  return n;
}

}  // namespace cl
