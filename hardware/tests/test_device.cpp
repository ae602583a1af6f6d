// Device state machine and safety: handshake, parameter validation, ARM/START/STOP,
// watchdog, e-stop latch, state and output limits, telemetry batches.
#include <cmath>
#include <cstring>
#include <vector>

#include "device.hpp"
#include "test_util.hpp"

using namespace cl;

namespace {

struct Host {
  Device dev;
  FrameParser rx;
  std::vector<Frame> got;
  uint32_t now = 0;
  uint8_t tag = 0;

  void send(uint8_t type, const std::vector<uint8_t>& payload = {}) {
    uint8_t w[kMaxEncoded + 1];
    size_t n = encode_frame(type, ++tag, payload.data(), payload.size(), w, sizeof w);
    dev.feed(w, n);
    drain();
  }
  void drain() {
    uint8_t b[256];
    size_t n;
    while ((n = dev.read_tx(b, sizeof b)) > 0)
      for (size_t i = 0; i < n; ++i)
        if (rx.push(b[i])) got.push_back(rx.frame());
  }
  double tick(double y) {
    double u = dev.tick(now, &y, 1);
    now += dev.dt_us();
    drain();
    return u;
  }
  // last reply of `type` to our last tag
  const Frame* reply(uint8_t type) const {
    for (size_t i = got.size(); i-- > 0;)
      if (got[i].type == type && got[i].tag == tag) return &got[i];
    return nullptr;
  }
  bool acked() const { return reply(kAck) != nullptr; }
  NakReason nak_reason() const {
    const Frame* f = reply(kNak);
    return f ? NakReason(f->payload[1]) : NakReason::kOk;
  }
  size_t count(uint8_t type) const {
    size_t n = 0;
    for (const Frame& f : got) n += f.type == type;
    return n;
  }
};

std::vector<uint8_t> set_controller(uint8_t id, uint32_t dt_us, const std::vector<double>& p,
                                    bool cascade = false, double F_v = 0, double K_a = 0,
                                    uint16_t delay = 0, uint8_t n_y = 1) {
  std::vector<uint8_t> b(kSetControllerHeaderBytes + 8 * p.size() + (cascade ? 16 : 0));
  Writer w(b.data(), b.size());
  w.u8(id);
  w.u8(cascade ? kFlagCascadeVelocityLoop : 0);
  w.u32(dt_us);
  w.u16(delay);
  w.u8(n_y);
  w.u8(uint8_t(p.size()));
  for (double x : p) w.f64(x);
  if (cascade) { w.f64(F_v); w.f64(K_a); }
  return b;
}

// v3: u_max, u_fault, watchdog, then one (y_min, y_max) window per measured signal
std::vector<uint8_t> set_limits(double u_max, double u_fault,
                                const std::vector<std::pair<double, double>>& windows,
                                uint16_t wd_ms) {
  std::vector<uint8_t> b(kSetLimitsHeaderBytes + 16 * windows.size());
  Writer w(b.data(), b.size());
  w.f64(u_max); w.f64(u_fault); w.u16(wd_ms); w.u8(uint8_t(windows.size()));
  for (const auto& win : windows) { w.f64(win.first); w.f64(win.second); }
  return b;
}

std::vector<uint8_t> set_limits(double u_max, double u_fault, double y_min, double y_max,
                                uint16_t wd_ms) {
  return set_limits(u_max, u_fault, {{y_min, y_max}}, wd_ms);
}

std::vector<uint8_t> set_reference(uint8_t kind, double a, double b_) {
  std::vector<uint8_t> b(17);
  Writer w(b.data(), b.size());
  w.u8(kind); w.f64(a); w.f64(b_);
  return b;
}

const double kInf = INFINITY;

struct Sample {
  double y, v, u, r;
  uint8_t flags;
};

// every telemetry sample the host received, in order
std::vector<Sample> samples(const Host& h) {
  std::vector<Sample> out;
  for (const Frame& f : h.got) {
    if (f.type != kTelemetry) continue;
    Reader rd(f.payload, f.len);
    rd.u32();
    rd.u32();
    uint8_t n = rd.u8();
    uint8_t n_y = rd.u8();
    for (uint8_t i = 0; i < n; ++i) {
      Sample s;
      rd.u32();
      s.y = rd.f32();
      for (uint8_t j = 1; j < n_y; ++j) rd.f32();
      s.v = rd.f32();
      s.u = rd.f32();
      s.r = rd.f32();
      s.flags = rd.u8();
      out.push_back(s);
    }
  }
  return out;
}

// P controller (5.2) u = 2 (0.1 − y) without saturation, Δt = 1 ms, output delay n
void start_p(Host& h, uint16_t n, double u_max = 10.0, double u_fault = 0.0) {
  h.send(kSetController, set_controller(kCtrlP, 1000, {2.0, 0.0, kInf, 0.001}, false, 0, 0, n));
  CHECK(h.acked());
  h.send(kSetLimits, set_limits(u_max, u_fault, -1, 1, 200));
  h.send(kSetReference, set_reference(kRefConstant, 0.1, 0));
  h.send(kArm);
  h.send(kStart);
  CHECK(h.dev.state() == State::kRunning);
}

double y_at(int k) { return 0.001 * double(k % 37) - 0.01; }  // any varying measurement
double v_at(int k) { return 2.0 * (0.1 - y_at(k)); }

// Feed k ticks of y_at, heartbeats every 50; returns the actuator outputs.
std::vector<double> run(Host& h, int n, int k0 = 0) {
  std::vector<double> u;
  for (int k = k0; k < k0 + n; ++k) {
    if (k % 50 == 0) h.send(kHeartbeat);
    u.push_back(h.tick(y_at(k)));
  }
  return u;
}

}  // namespace

// Output delay line: the controller output v reaches the actuator N samples later
// (sims.blocks.delay_step), safety acts on the actuator at once and clears the line.
void test_output_delay() {
  // N = 0, 1, 100: u[k] = v[k − N], 0 for k < N; telemetry carries v and the delayed u
  for (uint16_t n : {uint16_t(0), uint16_t(1), uint16_t(100)}) {
    Host h;
    start_p(h, n);
    CHECK_EQ(h.dev.output_delay(), size_t(n));
    std::vector<double> u = run(h, 250);
    h.send(kStop);
    bool exact = true;
    for (int k = 0; k < 250; ++k) exact = exact && u[k] == (k < n ? 0.0 : v_at(k - n));
    CHECK(exact);
    std::vector<Sample> s = samples(h);
    CHECK_EQ(s.size(), size_t(250));
    bool tel = s.size() == 250;
    for (size_t k = 0; tel && k < s.size(); ++k)
      tel = s[k].v == float(v_at(int(k))) && s[k].u == float(u[k]) &&
            s[k].y == float(y_at(int(k)));
    CHECK(tel);
  }

  // e-stop with a full line: actuator 0 at once, line cleared, nothing stale after re-arm
  {
    Host h;
    start_p(h, 100);
    std::vector<double> u = run(h, 150);
    CHECK(u.back() != 0.0);
    CHECK(!h.dev.delay_line().empty());
    h.send(kEstop);
    CHECK_EQ(h.dev.output(), 0.0);
    CHECK(h.dev.delay_line().empty());
    CHECK_EQ(h.tick(0.0), 0.0);
    h.send(kArm);
    h.send(kStart);
    std::vector<double> again = run(h, 150);
    bool fresh = true;
    for (int k = 0; k < 150; ++k) fresh = fresh && again[k] == (k < 100 ? 0.0 : v_at(k - 100));
    CHECK(fresh);
    h.dev.estop_input();  // the button: the same
    CHECK_EQ(h.dev.output(), 0.0);
    CHECK(h.dev.delay_line().empty());
  }

  // watchdog with a full line: the fault tick outputs 0 (not N samples later), line cleared
  {
    Host h;
    start_p(h, 100);
    run(h, 150);
    int ticks = 0;
    double u = 1.0;
    while ((u = h.tick(0.0)) != 0.0 && ticks < 1000) ++ticks;
    CHECK(h.dev.last_fault() == FaultCode::kWatchdog);
    CHECK(ticks < 250);
    CHECK(h.dev.delay_line().empty());
    h.send(kArm);
    h.send(kStart);
    CHECK_EQ(h.tick(0.0), 0.0);  // the first sample after re-arm: a zero, not a stale v
  }

  // STOP and state-limit faults clear the line too
  {
    Host h;
    start_p(h, 10);
    run(h, 20);
    h.send(kStop);
    CHECK(h.dev.delay_line().empty());
    CHECK_EQ(h.dev.output(), 0.0);
    h.send(kArm);
    h.send(kStart);
    run(h, 20);
    CHECK_EQ(h.tick(2.0), 0.0);  // y outside [-1, 1]
    CHECK(h.dev.last_fault() == FaultCode::kStateLimit);
    CHECK(h.dev.delay_line().empty());
  }

  // the clamp acts on the actuator value (delayed), telemetry v is the unclamped output
  {
    Host h;
    start_p(h, 2, 0.15);
    double u0 = h.tick(0.0), u1 = h.tick(0.0), u2 = h.tick(0.0);
    CHECK_EQ(u0, 0.0);
    CHECK_EQ(u1, 0.0);
    CHECK_EQ(u2, 0.15);  // v = 0.2 clamped to u_max when it reaches the actuator
    h.send(kStop);
    std::vector<Sample> s = samples(h);
    CHECK_EQ(s.size(), size_t(3));
    if (s.size() == 3) {
      CHECK(!(s[0].flags & kSampleClamped) && !(s[1].flags & kSampleClamped));
      CHECK(s[2].flags & kSampleClamped);
      CHECK_EQ(s[0].v, float(0.2));
      CHECK_EQ(s[2].u, float(0.15));
    }
  }

  // the hard limit u_fault refuses v before it enters the line (never reaches the actuator)
  {
    Host h;
    start_p(h, 100, 10.0, 0.15);
    CHECK_EQ(h.tick(0.0), 0.0);  // v = 0.2 > u_fault at sample 0
    CHECK(h.dev.last_fault() == FaultCode::kOutputLimit);
    CHECK(h.dev.delay_line().empty());
  }

  // cascade: the delayed v_0 drives the fig. 4.11 velocity loop, which runs every sample
  {
    Host h;
    const double F_v = 35.0, K_a = 35.0 * 0.083 / (1.0 + 35.0 * 0.083);
    const std::vector<double> p = {4.0, 4.0, 0.015, 0.001};
    h.send(kSetController, set_controller(kCtrlIp, 1000, p, true, F_v, K_a, 3));
    CHECK(h.acked());
    h.send(kSetLimits, set_limits(1e3, 0, -1, 1, 200));
    h.send(kSetReference, set_reference(kRefConstant, 0.02, 0));
    h.send(kArm);
    h.send(kStart);
    Controller outer;
    outer.configure(kCtrlIp, 1000, p.data(), p.size(), false, 0, 0);
    CartVelocityLoop inner;
    inner.F_v = F_v;
    inner.K_a = K_a;
    inner.dt = 0.001;
    std::vector<double> v;
    bool same = true;
    for (int k = 0; k < 20; ++k) {
      double y = 1e-4 * k * k;
      v.push_back(outer.step(&y, 0.02, k * 0.001));
      double want = inner.step(y, k < 3 ? 0.0 : v[size_t(k - 3)]);
      same = same && h.tick(y) == want;
    }
    CHECK(same);
  }

  // validation: N ≤ 4096, refused with BAD_DELAY (the previous N stays); v1 layout refused
  {
    Host h;
    h.send(kSetController, set_controller(kCtrlP, 1000, {2.0, 0.0, kInf, 0.001}, false, 0, 0,
                                          kMaxOutputDelay));
    CHECK(h.acked());
    CHECK_EQ(h.dev.output_delay(), size_t(kMaxOutputDelay));
    h.send(kSetController, set_controller(kCtrlP, 1000, {2.0, 0.0, kInf, 0.001}, false, 0, 0,
                                          kMaxOutputDelay + 1));
    CHECK_EQ(h.nak_reason(), NakReason::kBadDelay);
    CHECK_EQ(h.dev.output_delay(), size_t(kMaxOutputDelay));
    // the v1 SET_CONTROLLER (no delay field): 7 + 8n bytes
    std::vector<uint8_t> v1(7 + 8 * 4);
    Writer w(v1.data(), v1.size());
    w.u8(kCtrlP); w.u8(0); w.u32(1000); w.u8(4);
    for (double x : {2.0, 0.0, 1.0, 0.001}) w.f64(x);
    h.send(kSetController, v1);
    CHECK_EQ(h.nak_reason(), NakReason::kBadLength);
    // full line at N = 4096 (Δt = 1 ms: L = 4.096 s)
    h.send(kSetReference, set_reference(kRefConstant, 0.1, 0));
    h.send(kArm);
    h.send(kStart);
    std::vector<double> u = run(h, 4200);
    bool exact = true;
    for (int k = 0; k < 4200; ++k)
      exact = exact && u[size_t(k)] == (k < 4096 ? 0.0 : v_at(k - 4096));
    CHECK(exact);
  }
}

void test_output_delay();
void test_protocol_v3();

void test_device() {
  // handshake
  {
    Host h;
    h.send(kHello, {kProtocolVersion});
    const Frame* f = h.reply(kHelloReply);
    CHECK(f != nullptr);
    if (f) {
      Reader rd(f->payload, f->len);
      CHECK_EQ(rd.u8(), kProtocolVersion);
      uint8_t len = rd.u8();
      CHECK_EQ(std::string(reinterpret_cast<const char*>(f->payload + 2), len),
               std::string(kFirmwareVersion));
      // v3: after the controller list and v2's maximum output delay, the measured signals
      // per sample, the apparatus's sensors and its name (the default: "generic", 4)
      const std::string name = "generic";
      const size_t tail = f->len - name.size();
      CHECK_EQ(std::string(reinterpret_cast<const char*>(f->payload + tail), name.size()),
               name);
      CHECK_EQ(f->payload[tail - 1], uint8_t(name.size()));
      CHECK_EQ(f->payload[tail - 2], uint8_t(kMaxSignals));  // sensors
      CHECK_EQ(f->payload[tail - 3], uint8_t(kMaxSignals));  // signals per sample
      CHECK_EQ(uint16_t(f->payload[tail - 5] | (f->payload[tail - 4] << 8)), kMaxOutputDelay);
    }
    h.send(kHello, {});
    CHECK_EQ(h.nak_reason(), NakReason::kBadLength);
    h.send(0x7E);
    CHECK_EQ(h.nak_reason(), NakReason::kUnknownType);
  }

  // parameter validation with reasons
  {
    Host h;
    h.send(kSetController, set_controller(42, 1000, {1, 0, kInf, 0.001}));
    CHECK_EQ(h.nak_reason(), NakReason::kUnknownController);
    h.send(kSetController, set_controller(kCtrlP, 1000, {1, 0, kInf}));
    CHECK_EQ(h.nak_reason(), NakReason::kBadParamCount);
    h.send(kSetController, set_controller(kCtrlP, 1000, {1, 0, -1.0, 0.001}));
    CHECK_EQ(h.nak_reason(), NakReason::kBadParamValue);
    CHECK_EQ(h.reply(kNak)->payload[2], 2);
    h.send(kSetController, set_controller(kCtrlP, 1000, {NAN, 0, 1.0, 0.001}));
    CHECK_EQ(h.nak_reason(), NakReason::kBadParamValue);
    h.send(kSetController, set_controller(kCtrlP, 1000, {1, 0, 1.0, 0.01}));
    CHECK_EQ(h.nak_reason(), NakReason::kBadDt);
    h.send(kSetController, set_controller(kCtrlP, 100, {1, 0, 1.0, 0.0001}));
    CHECK_EQ(h.nak_reason(), NakReason::kBadDt);
    h.send(kSetController, set_controller(kCtrlImcP, 1000, {2, 0.015, 1.5, 0.001}));
    CHECK_EQ(h.nak_reason(), NakReason::kBadParamValue);
    h.send(kSetLimits, set_limits(-1, 0, -1, 1, 200));
    CHECK_EQ(h.nak_reason(), NakReason::kBadLimits);
    h.send(kSetLimits, set_limits(1, 0, -1, 1, 300));
    CHECK_EQ(h.nak_reason(), NakReason::kBadLimits);
    h.send(kArm);
    CHECK_EQ(h.nak_reason(), NakReason::kNoController);
    h.send(kStart);
    CHECK_EQ(h.nak_reason(), NakReason::kNotArmed);
  }

  // P control (5.2) run: ARM, START, telemetry, STOP; output clamp
  {
    Host h;
    h.send(kSetController, set_controller(kCtrlP, 1000, {2.0, 0.0, kInf, 0.001}));
    CHECK(h.acked());
    h.send(kSetLimits, set_limits(0.5, 0, -0.4, 0.4, 200));
    CHECK(h.acked());
    h.send(kSetReference, set_reference(kRefConstant, 0.1, 0));
    CHECK(h.acked());
    h.tick(0.0);
    CHECK_EQ(h.tick(0.0), 0.0);  // DISARMED: 0
    h.send(kArm);
    CHECK(h.acked());
    CHECK(h.dev.state() == State::kArmed);
    h.send(kSetController, set_controller(kCtrlP, 1000, {2.0, 0.0, kInf, 0.001}));
    CHECK_EQ(h.nak_reason(), NakReason::kBadState);
    h.send(kStart);
    CHECK(h.acked());
    CHECK(h.dev.state() == State::kRunning);
    CHECK_EQ(h.tick(0.05), 2.0 * (0.1 - 0.05));
    CHECK_EQ(h.tick(-0.3), 0.5);  // 0.8 clamped to u_max
    for (int i = 0; i < 8; ++i) h.tick(0.0);
    CHECK_EQ(h.count(kTelemetry), size_t(1));  // 10 samples per frame at 1 ms
    const Frame* tf = nullptr;
    for (const Frame& f : h.got) if (f.type == kTelemetry) tf = &f;
    if (tf) {
      Reader rd(tf->payload, tf->len);
      CHECK_EQ(rd.u32(), 0u);   // seq
      CHECK_EQ(rd.u32(), 0u);   // first sample
      CHECK_EQ(rd.u8(), 10);
      CHECK_EQ(rd.u8(), 1);     // n_y
      CHECK_EQ(tf->len, kTelemetryHeaderBytes + 10 * telemetry_sample_bytes(1));
      uint8_t flags1 = tf->payload[kTelemetryHeaderBytes + 2 * telemetry_sample_bytes(1) - 1];
      CHECK(flags1 & kSampleClamped);
    }
    h.tick(0.0);
    h.send(kStop);
    CHECK(h.acked());
    CHECK_EQ(h.count(kTelemetry), size_t(2));  // the partial batch is flushed at STOP
    CHECK(h.dev.state() == State::kDisarmed);
    CHECK_EQ(h.tick(0.0), 0.0);
  }

  // watchdog: host silence -> output 0 and FAULT within the timeout (< 250 ms)
  {
    Host h;
    h.send(kSetController, set_controller(kCtrlP, 1000, {1.0, 0.0, kInf, 0.001}));
    h.send(kSetReference, set_reference(kRefConstant, 1.0, 0));
    h.send(kArm);
    h.send(kStart);
    int ticks = 0;
    while (h.tick(0.0) != 0.0 && ticks < 1000) ++ticks;
    CHECK(ticks >= 190 && ticks < 250);
    CHECK(h.dev.state() == State::kFault);
    CHECK(h.dev.last_fault() == FaultCode::kWatchdog);
    CHECK_EQ(h.count(kFault), size_t(1));
    h.send(kStart);
    CHECK_EQ(h.nak_reason(), NakReason::kFaultLatched);
    // heartbeats keep it alive
    h.send(kArm);
    h.send(kStart);
    bool alive = true;
    for (int i = 0; i < 1000; ++i) {
      if (i % 50 == 0) h.send(kHeartbeat);
      alive = alive && h.tick(0.0) == 1.0;
    }
    CHECK(alive);
    CHECK(h.dev.state() == State::kRunning);
  }

  // e-stop: output 0 at once, START refused until re-ARM, STOP does not clear it
  {
    Host h;
    h.send(kSetController, set_controller(kCtrlP, 1000, {1.0, 0.0, kInf, 0.001}));
    h.send(kSetReference, set_reference(kRefConstant, 1.0, 0));
    h.send(kArm);
    h.send(kStart);
    CHECK_EQ(h.tick(0.0), 1.0);
    h.send(kEstop);
    CHECK_EQ(h.dev.output(), 0.0);
    CHECK(h.dev.state() == State::kEstopped);
    CHECK_EQ(h.tick(0.0), 0.0);
    h.send(kStart);
    CHECK_EQ(h.nak_reason(), NakReason::kEstopLatched);
    h.send(kStop);
    CHECK_EQ(h.nak_reason(), NakReason::kEstopLatched);
    h.send(kArm);
    CHECK(h.acked());
    h.send(kStart);
    CHECK(h.acked());
    CHECK_EQ(h.tick(0.0), 1.0);
    h.dev.estop_input();  // the button
    CHECK_EQ(h.dev.output(), 0.0);
    CHECK(h.dev.state() == State::kEstopped);
  }

  // state limit (track end), output hard limit, non-finite sensor, overrun
  {
    Host h;
    h.send(kSetController, set_controller(kCtrlP, 1000, {1.0, 0.0, kInf, 0.001}));
    h.send(kSetLimits, set_limits(5, 3, -0.2, 0.2, 200));
    h.send(kSetReference, set_reference(kRefConstant, 0.1, 0));
    h.send(kArm);
    h.send(kStart);
    h.tick(0.1);
    CHECK_EQ(h.tick(0.25), 0.0);
    CHECK(h.dev.last_fault() == FaultCode::kStateLimit);
    h.send(kSetReference, set_reference(kRefConstant, 4.0, 0));
    h.send(kArm);
    h.send(kStart);
    CHECK_EQ(h.tick(0.1), 0.0);  // |u| = 3.9 > u_fault = 3
    CHECK(h.dev.last_fault() == FaultCode::kOutputLimit);
    h.send(kArm);
    h.send(kStart);
    CHECK_EQ(h.tick(NAN), 0.0);
    CHECK(h.dev.last_fault() == FaultCode::kSensor);
    h.send(kSetReference, set_reference(kRefConstant, 0.1, 0));
    h.send(kArm);
    h.send(kStart);
    h.tick(0.0);
    h.now += 1000;  // one tick missed
    CHECK_EQ(h.tick(0.0), 0.0);
    CHECK(h.dev.last_fault() == FaultCode::kOverrun);
  }

  // cascade: IP position loop through the fig. 4.11 velocity loop
  {
    Host h;
    double F_v = 35.0, K_a = 35.0 * 0.083 / (1.0 + 35.0 * 0.083);
    h.send(kSetController, set_controller(kCtrlIp, 1000, {4.0, 4.0, 0.015, 0.001}, true,
                                          F_v, K_a));
    CHECK(h.acked());
    h.send(kSetLimits, set_limits(3.3, 0, -0.4, 0.4, 200));
    h.send(kSetReference, set_reference(kRefSquare, 0.02, 0.25));
    h.send(kArm);
    h.send(kStart);
    double y0 = 0.0, y1 = 1e-5, y2 = 3e-5;
    double u0 = h.tick(y0);  // r(0) = 0.02 sgn(sin 0) = 0: x_c = 0 and y = 0
    CHECK_EQ(u0, 0.0);
    double u1 = h.tick(y1);
    double r1 = 0.02 * 1.0;
    double xc1 = 0.001 * (0.0 - y0);  // integrator after sample 0 (e = 0)
    double v0 = saturation(-4.0 * y1 + 4.0 * xc1, 0.015);
    CHECK_EQ(u1, F_v * (v0 / K_a - (y1 - y0) / 0.001));
    double xc2 = xc1 + 0.001 * (r1 - y1);
    double v0b = saturation(-4.0 * y2 + 4.0 * xc2, 0.015);
    CHECK_EQ(h.tick(y2), F_v * (v0b / K_a - (y2 - y1) / 0.001));
  }

  // telemetry never tears a frame when the host stops reading (drops whole frames)
  {
    Device d;
    uint8_t w[kMaxEncoded + 1];
    std::vector<uint8_t> p = set_controller(kCtrlP, 250, {1.0, 0.0, kInf, 0.00025});
    d.feed(w, encode_frame(kSetController, 1, p.data(), p.size(), w, sizeof w));
    d.feed(w, encode_frame(kArm, 2, nullptr, 0, w, sizeof w));
    d.feed(w, encode_frame(kStart, 3, nullptr, 0, w, sizeof w));
    uint32_t now = 0;
    for (int i = 0; i < 3000; ++i) {
      double y = 0.0;
      if (i % 100 == 0) d.feed(w, encode_frame(kHeartbeat, 4, nullptr, 0, w, sizeof w));
      d.tick(now, &y, 1);
      now += 250;
    }
    CHECK(d.tx_dropped() > 0);
    CHECK(d.state() == State::kRunning);
    FrameParser rx;
    std::vector<uint8_t> all(d.tx_pending());
    d.read_tx(all.data(), all.size());
    size_t frames = 0;
    for (uint8_t b : all) frames += rx.push(b);
    CHECK(frames > 0);
    CHECK_EQ(rx.stats().errors(), 0u);
  }

  test_output_delay();
  test_protocol_v3();
}

// A state-feedback law over two measured signals: u = −y_0 − 2 y_1 (no states, no logs,
// no saturated signals, r_f unused): [n_w, n_y, n_log, a_0, rate·Δt, u_max, n_s,
// start (3), column (2), value (2)].
const std::vector<double> kTwoSignalLaw = {0, 2, 0, 0, kInf, kInf, 0, 0, 0, 2, 0, 1, -1, -2};

struct MultiHost : Host {
  double tick2(double y0, double y1) {
    const double y[2] = {y0, y1};
    double u = dev.tick(now, y, 2);
    now += dev.dt_us();
    drain();
    return u;
  }
};

void test_protocol_v3() {
  // version negotiation: a v2 host gets the reply (protocol 3: it reports the mismatch)
  // and then NAK BAD_VERSION for everything that configures or starts; STOP and ESTOP
  // still work; a v3 HELLO lifts it
  {
    Host h;
    h.send(kHello, {2});
    const Frame* f = h.reply(kHelloReply);
    CHECK(f != nullptr && f->payload[0] == kProtocolVersion);
    CHECK(!h.dev.host_version_ok());
    h.send(kSetController, set_controller(kCtrlP, 1000, {2.0, 0.0, kInf, 0.001}));
    CHECK_EQ(h.nak_reason(), NakReason::kBadVersion);
    h.send(kSetLimits, set_limits(1, 0, -1, 1, 200));
    CHECK_EQ(h.nak_reason(), NakReason::kBadVersion);
    h.send(kArm);
    CHECK_EQ(h.nak_reason(), NakReason::kBadVersion);
    h.send(kEstop);
    CHECK(h.acked());
    CHECK(h.dev.state() == State::kEstopped);
    h.send(kHello, {kProtocolVersion});
    CHECK(h.dev.host_version_ok());
    h.send(kSetController, set_controller(kCtrlP, 1000, {2.0, 0.0, kInf, 0.001}));
    CHECK(h.acked());
  }
  // the v2 layouts are refused by their length, never misread
  {
    Host h;
    std::vector<uint8_t> v2(9 + 8 * 4);
    Writer w(v2.data(), v2.size());
    w.u8(kCtrlP); w.u8(0); w.u32(1000); w.u16(0); w.u8(4);
    for (double x : {2.0, 0.0, 1.0, 0.001}) w.f64(x);
    h.send(kSetController, v2);
    CHECK_EQ(h.nak_reason(), NakReason::kBadLength);
    std::vector<uint8_t> lim2(34);
    Writer wl(lim2.data(), lim2.size());
    wl.f64(1); wl.f64(0); wl.f64(-1); wl.f64(1); wl.u16(200);
    h.send(kSetLimits, lim2);
    CHECK_EQ(h.nak_reason(), NakReason::kBadLength);
    h.send(kSetLimits, set_limits(1, 0, {{-1, 1}, {-2, 2}, {-3, 3}, {-4, 4}, {-5, 5}}, 200));
    CHECK_EQ(h.nak_reason(), NakReason::kBadLimits);
    h.send(kSetLimits, set_limits(1, 0, {{-1, 1}, {2, -2}}, 200));
    CHECK_EQ(h.nak_reason(), NakReason::kBadLimits);
    CHECK_EQ(h.reply(kNak)->payload[2], 5);  // window 1
  }
  // n_y must be the controller's, and the apparatus must have the sensors
  {
    Host h;
    h.send(kSetController, set_controller(kCtrlP, 1000, {2.0, 0.0, kInf, 0.001}, false, 0, 0,
                                          0, 2));
    CHECK_EQ(h.nak_reason(), NakReason::kBadSignals);
    h.send(kSetController, set_controller(kCtrlStateFeedback, 1000, kTwoSignalLaw, false, 0,
                                          0, 0, 1));
    CHECK_EQ(h.nak_reason(), NakReason::kBadSignals);
    h.send(kSetController, set_controller(kCtrlStateFeedback, 1000, kTwoSignalLaw, false, 0,
                                          0, 0, 2));
    CHECK(h.acked());
  }
  {
    struct CartHost : Host {
      CartHost() { dev = Device(Apparatus{"cart", 1}); }
    } h;
    h.send(kSetController, set_controller(kCtrlStateFeedback, 1000, kTwoSignalLaw, false, 0,
                                          0, 0, 2));
    CHECK_EQ(h.nak_reason(), NakReason::kBadSignals);  // a cart has no angle encoder
    h.send(kSetController, set_controller(kCtrlP, 1000, {2.0, 0.0, kInf, 0.001}));
    CHECK(h.acked());
  }
  // two signals: both in the telemetry, the step sees both, the window of y_1 (the
  // pendulum's ±π/2) faults the run, a missing sensor is a sensor fault
  {
    MultiHost h;
    h.send(kHello, {kProtocolVersion});
    h.send(kSetController, set_controller(kCtrlStateFeedback, 1000, kTwoSignalLaw, false, 0,
                                          0, 0, 2));
    h.send(kSetLimits, set_limits(100, 0, {{-0.5, 0.5}, {-1.5707963267948966,
                                                         1.5707963267948966}}, 200));
    CHECK(h.acked());
    h.send(kSetReference, set_reference(kRefConstant, 0, 0));
    h.send(kArm);
    h.send(kStart);
    CHECK(h.dev.state() == State::kRunning);
    bool exact = true;
    for (int k = 0; k < 10; ++k) {
      const double y0 = 0.01 * k, y1 = -0.1 * k;
      exact = exact && h.tick2(y0, y1) == -y0 - 2.0 * y1;
    }
    CHECK(exact);
    const Frame* tf = nullptr;
    for (const Frame& f : h.got)
      if (f.type == kTelemetry) tf = &f;
    CHECK(tf != nullptr);
    if (tf) {
      Reader rd(tf->payload, tf->len);
      rd.u32(); rd.u32();
      CHECK_EQ(rd.u8(), 10);
      CHECK_EQ(rd.u8(), 2);
      CHECK_EQ(tf->len, kTelemetryHeaderBytes + 10 * telemetry_sample_bytes(2));
      bool values = true;
      for (int k = 0; k < 10; ++k) {
        rd.u32();
        const float y0 = rd.f32(), y1 = rd.f32(), v = rd.f32(), u = rd.f32();
        rd.f32(); rd.u8();
        values = values && y0 == float(0.01 * k) && y1 == float(-0.1 * k) &&
                 v == float(-0.01 * k - 2.0 * (-0.1 * k)) && u == v;
      }
      CHECK(values);
    }
    CHECK(h.tick2(0.0, 1.6) == 0.0);  // fallen: beyond π/2
    CHECK(h.dev.state() == State::kFault);
    CHECK(h.dev.last_fault() == FaultCode::kStateLimit);
    h.send(kArm);
    h.send(kStart);
    CHECK(h.dev.state() == State::kRunning);
    CHECK(h.tick(0.0) == 0.0);  // one sensor only: the second is missing
    CHECK(h.dev.last_fault() == FaultCode::kSensor);
  }
}
