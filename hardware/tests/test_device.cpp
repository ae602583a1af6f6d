// Device state machine and safety: handshake, parameter validation, ARM/START/STOP,
// watchdog, e-stop latch, state and output limits, telemetry batches; v4 (test_protocol_v4):
// the ceilings, max_samples, supervise() (watchdog at Δt = 1 s, the e-stop loop), SWEEP and
// offset references, HELLO v4, no framing in tick()/supervise()/handle_ready().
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

using Windows = std::vector<std::pair<double, double>>;
const Windows kNoWindows;

// v4: u_max, u_fault, watchdog, max_samples, then one (y_min, y_max) window per signal
std::vector<uint8_t> set_limits(double u_max, double u_fault,
                                const std::vector<std::pair<double, double>>& windows,
                                uint16_t wd_ms, uint32_t max_samples = 1000000) {
  std::vector<uint8_t> b(kSetLimitsHeaderBytes + 16 * windows.size());
  Writer w(b.data(), b.size());
  w.f64(u_max); w.f64(u_fault); w.u16(wd_ms); w.u32(max_samples);
  w.u8(uint8_t(windows.size()));
  for (const auto& win : windows) { w.f64(win.first); w.f64(win.second); }
  return b;
}

std::vector<uint8_t> set_limits(double u_max, double u_fault, double y_min, double y_max,
                                uint16_t wd_ms, uint32_t max_samples = 1000000) {
  return set_limits(u_max, u_fault, {{y_min, y_max}}, wd_ms, max_samples);
}

// v4: kind, a, b, c (offset), d (the sweep's rate)
std::vector<uint8_t> set_reference(uint8_t kind, double a, double b_, double c = 0.0,
                                   double d = 0.0) {
  std::vector<uint8_t> b(kSetReferenceBytes);
  Writer w(b.data(), b.size());
  w.u8(kind); w.f64(a); w.f64(b_); w.f64(c); w.f64(d);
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

// HELLO_REPLY fields (v4: the v3 payload, then the apparatus's ceilings)
struct Hello {
  bool ok = false;
  uint8_t protocol = 0, state = 0, n_ctrl = 0, max_signals = 0, sensors = 0, polarity = 0xFF;
  std::string fw, name;
  uint32_t dt_min = 0, dt_max = 0;
  uint16_t max_payload = 0, max_output_delay = 0, wd_min = 0, wd_max = 0;
  double u_max = 0, u_fault = 0, max_run_s = 0;
  std::vector<std::pair<double, double>> windows;
};

Hello parse_hello(const Frame& f) {
  Hello h;
  Reader rd(f.payload, f.len);
  auto str = [&rd]() {
    std::string s;
    for (uint8_t n = rd.u8(); n > 0; --n) s += char(rd.u8());
    return s;
  };
  h.protocol = rd.u8();
  h.fw = str();
  h.dt_min = rd.u32();
  h.dt_max = rd.u32();
  h.max_payload = rd.u16();
  h.state = rd.u8();
  h.n_ctrl = rd.u8();
  for (uint8_t i = 0; i < h.n_ctrl; ++i) {
    rd.u8(); rd.u8(); rd.u8(); rd.u8();
    str();
  }
  h.max_output_delay = rd.u16();
  h.max_signals = rd.u8();
  h.sensors = rd.u8();
  h.name = str();
  h.polarity = rd.u8();
  h.u_max = rd.f64();
  h.u_fault = rd.f64();
  h.max_run_s = rd.f64();
  h.wd_min = rd.u16();
  h.wd_max = rd.u16();
  for (uint8_t n = rd.u8(), i = 0; i < n; ++i) {
    const double lo = rd.f64();
    h.windows.push_back({lo, rd.f64()});
  }
  h.ok = rd.ok() && rd.remaining() == 0;
  return h;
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
    // this loop's u reaches ~140: an apparatus whose ceilings allow it
    CHECK(h.dev.set_ceilings(1e3, 1e3, 3600.0, kPolarityBipolar, 0, nullptr, nullptr));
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
void test_protocol_v4();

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
      // per sample, the apparatus's sensors and its name (the default: "generic", 4);
      // v4 appends the ceilings (test_protocol_v4)
      Hello hello = parse_hello(*f);
      CHECK(hello.ok);
      CHECK_EQ(hello.name, std::string("generic"));
      CHECK_EQ(hello.sensors, uint8_t(kMaxSignals));
      CHECK_EQ(hello.max_signals, uint8_t(kMaxSignals));
      CHECK_EQ(hello.max_output_delay, kMaxOutputDelay);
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
    h.send(kSetLimits, set_limits(1, 0, -1, 1, 1001));  // v4: watchdog 100 ... 1000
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
    std::vector<uint8_t> p = set_controller(kCtrlP, kDtMinUs, {1.0, 0.0, kInf, kDtMinUs * 1e-6});
    d.feed(w, encode_frame(kSetController, 1, p.data(), p.size(), w, sizeof w));
    d.feed(w, encode_frame(kArm, 2, nullptr, 0, w, sizeof w));
    d.feed(w, encode_frame(kStart, 3, nullptr, 0, w, sizeof w));
    uint32_t now = 0;
    for (int i = 0; i < 3000; ++i) {
      double y = 0.0;
      if (i % 100 == 0) d.feed(w, encode_frame(kHeartbeat, 4, nullptr, 0, w, sizeof w));
      d.tick(now, &y, 1);
      now += kDtMinUs;
    }
    CHECK(d.tx_dropped() > 0);
    CHECK(d.state() == State::kRunning);
    FrameParser rx;
    std::vector<uint8_t> all(kMaxEncoded);
    size_t frames = 0, m;
    while ((m = d.read_tx(all.data(), all.size())) > 0)  // v4: read_tx builds the frames
      for (size_t i = 0; i < m; ++i) frames += rx.push(all[i]);
    CHECK(frames > 0);
    CHECK_EQ(rx.stats().errors(), 0u);
  }

  test_output_delay();
  test_protocol_v3();
  test_protocol_v4();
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
  // The samples (y0, y1, v, u) of the last TELEMETRY frame received, after checking that
  // it holds `n` samples of two signals (empty if there is none).
  struct Sample2 { float y0, y1, v, u; };
  std::vector<Sample2> last_telemetry(int n) const {
    const Frame* tf = nullptr;
    for (const Frame& f : got)
      if (f.type == kTelemetry) tf = &f;
    CHECK(tf != nullptr);
    std::vector<Sample2> out;
    if (!tf) return out;
    Reader rd(tf->payload, tf->len);
    rd.u32(); rd.u32();
    CHECK_EQ(rd.u8(), n);
    CHECK_EQ(rd.u8(), 2);
    CHECK_EQ(tf->len, kTelemetryHeaderBytes + n * telemetry_sample_bytes(2));
    for (int k = 0; k < n; ++k) {
      rd.u32();
      Sample2 s{};
      s.y0 = rd.f32(); s.y1 = rd.f32(); s.v = rd.f32(); s.u = rd.f32();
      rd.f32(); rd.u8();
      out.push_back(s);
    }
    return out;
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
    CHECK_EQ(h.reply(kNak)->payload[2], 4);  // v4: n is field 4
    h.send(kSetLimits, set_limits(1, 0, {{-1, 1}, {2, -2}}, 200));
    CHECK_EQ(h.nak_reason(), NakReason::kBadLimits);
    CHECK_EQ(h.reply(kNak)->payload[2], 6);  // v4: window 1 is field 5 + 1
    // the v3 SET_LIMITS (19 + 16 n: no max_samples) is never 23 + 16 n'
    std::vector<uint8_t> lim3(19 + 16);
    Writer w3(lim3.data(), lim3.size());
    w3.f64(1); w3.f64(0); w3.u16(200); w3.u8(1); w3.f64(-1); w3.f64(1);
    h.send(kSetLimits, lim3);
    CHECK_EQ(h.nak_reason(), NakReason::kBadLength);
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
    // 0.4.2: the open-loop card reads no signal: it records any n_y up to the sensors
    h.send(kSetController, set_controller(kCtrlOpenLoop, 1000, {}, false, 0, 0, 0, 2));
    CHECK(h.acked());
    h.send(kSetController, set_controller(kCtrlOpenLoop, 1000, {}, false, 0, 0, 0, 0));
    CHECK_EQ(h.nak_reason(), NakReason::kBadSignals);
  }
  {
    struct TankHost : Host {
      TankHost() { dev.set_apparatus(Apparatus{"tank", 2}); }
    } h;
    h.send(kSetController, set_controller(kCtrlOpenLoop, 1000, {}, false, 0, 0, 0, 3));
    CHECK_EQ(h.nak_reason(), NakReason::kBadSignals);  // the tank has two sensors
    h.send(kSetController, set_controller(kCtrlP, 1000, {2.0, 0.0, kInf, 0.001}, false, 0, 0,
                                          0, 2));
    CHECK_EQ(h.nak_reason(), NakReason::kBadSignals);  // a P loop reads one: exactly 1
    h.send(kSetController, set_controller(kCtrlOpenLoop, 1000, {}, false, 0, 0, 0, 2));
    CHECK(h.acked());
  }
  {
    struct CartHost : Host {
      CartHost() { dev.set_apparatus(Apparatus{"cart", 1}); }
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
    h.send(kSetLimits, set_limits(10, 0, {{-0.5, 0.5}, {-1.5707963267948966,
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
    const auto samples = h.last_telemetry(10);
    CHECK_EQ(samples.size(), 10u);
    bool values = true;
    for (size_t k = 0; k < samples.size(); ++k) {
      const auto& s = samples[k];
      values = values && s.y0 == float(0.01 * k) && s.y1 == float(-0.1 * k) &&
               s.v == float(-0.01 * k - 2.0 * (-0.1 * k)) && s.u == s.v;
    }
    CHECK(values);
    CHECK(h.tick2(0.0, 1.6) == 0.0);  // fallen: beyond π/2
    CHECK(h.dev.state() == State::kFault);
    CHECK(h.dev.last_fault() == FaultCode::kStateLimit);
    h.send(kArm);
    h.send(kStart);
    CHECK(h.dev.state() == State::kRunning);
    CHECK(h.tick(0.0) == 0.0);  // one sensor only: the second is missing
    CHECK(h.dev.last_fault() == FaultCode::kSensor);
  }
  // 0.4.2: the open-loop card (u = r) records two signals it does not read (fig. 12.5: the
  // tank's level and its raw reading x), both in the telemetry, both windowed
  {
    MultiHost h;
    h.send(kHello, {kProtocolVersion});
    h.send(kSetController, set_controller(kCtrlOpenLoop, 1000, {}, false, 0, 0, 0, 2));
    h.send(kSetLimits, set_limits(10, 0, {{-0.01, 0.2}, {0.0, 2.0}}, 200));
    CHECK(h.acked());
    h.send(kSetReference, set_reference(kRefConstant, -0.84, 0));
    h.send(kArm);
    h.send(kStart);
    bool held = true;
    for (int k = 0; k < 10; ++k)
      held = held && h.tick2(0.169 - 0.001 * k, 0.5 + 0.01 * k) == -0.84;
    CHECK(held);
    const auto samples = h.last_telemetry(10);
    CHECK_EQ(samples.size(), 10u);
    bool values = true;
    for (size_t k = 0; k < samples.size(); ++k) {
      const auto& s = samples[k];
      values = values && s.y0 == float(0.169 - 0.001 * k) &&
               s.y1 == float(0.5 + 0.01 * k) && s.v == float(-0.84);
    }
    CHECK(values);
    CHECK(h.tick2(0.1, 2.5) == 0.0);  // x beyond its window: the second signal is watched
    CHECK(h.dev.last_fault() == FaultCode::kStateLimit);
  }
}

namespace {

// the types of the frames received from index `from` on
std::vector<uint8_t> types_from(const Host& h, size_t from) {
  std::vector<uint8_t> out;
  for (size_t i = from; i < h.got.size(); ++i) out.push_back(h.got[i].type);
  return out;
}

uint8_t nak_detail(const Host& h) {
  const Frame* f = h.reply(kNak);
  return f ? f->payload[2] : 0xEE;
}

// P controller u = K (r − y), Δt = dt_us, reference constant r, the limits given
void start_gain(Host& h, double K, double r, uint32_t dt_us = 1000,
                const std::vector<uint8_t>& limits = {}) {
  h.send(kSetController,
         set_controller(kCtrlP, dt_us, {K, 0.0, kInf, double(dt_us) * 1e-6}));
  CHECK(h.acked());
  if (!limits.empty()) {
    h.send(kSetLimits, limits);
    CHECK(h.acked());
  }
  h.send(kSetReference, set_reference(kRefConstant, r, 0));
  h.send(kArm);
  h.send(kStart);
  CHECK(h.dev.state() == State::kRunning);
}

double v3_reference(uint8_t kind, double a, double b, double t) {  // v3's Reference::at
  switch (kind) {
    case kRefStep: return t >= b - 1e-12 ? a : 0.0;
    case kRefSquare: {
      const double s = std::sin(b * t);
      return a * (s > 0.0 ? 1.0 : (s < 0.0 ? -1.0 : 0.0));
    }
    case kRefSine: return a * std::sin(b * t);
    default: return a;
  }
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

void test_protocol_v4() {
  // constants
  CHECK_EQ(kProtocolVersion, 4);
  CHECK_EQ(std::string(kFirmwareVersion), std::string("control-lab-fw 0.4.2"));
  CHECK_EQ(kDtMaxUs, 1000000u);
  CHECK_EQ(kWatchdogMinMs, 100u);
  CHECK_EQ(kWatchdogMaxMs, 1000u);
  CHECK_EQ(int(NakReason::kEstopActive), 17);

  // limits can no longer be lifted: the generic ceilings are u_max = u_fault = 10
  {
    Host h;
    CHECK_EQ(h.dev.limits().u_max, 10.0);   // the defaults are the ceilings
    CHECK_EQ(h.dev.limits().u_fault, 10.0);
    h.send(kSetLimits, set_limits(1e300, 0, kNoWindows, 200));
    CHECK_EQ(h.nak_reason(), NakReason::kBadLimits);
    CHECK_EQ(nak_detail(h), 0);
    h.send(kSetLimits, set_limits(kInf, 0, kNoWindows, 200));
    CHECK_EQ(nak_detail(h), 0);
    h.send(kSetLimits, set_limits(NAN, 0, kNoWindows, 200));
    CHECK_EQ(nak_detail(h), 0);
    h.send(kSetLimits, set_limits(10.5, 0, kNoWindows, 200));  // above the ceiling
    CHECK_EQ(nak_detail(h), 0);
    h.send(kSetLimits, set_limits(5, 1e300, kNoWindows, 200));
    CHECK_EQ(nak_detail(h), 1);
    h.send(kSetLimits, set_limits(5, kInf, kNoWindows, 200));
    CHECK_EQ(nak_detail(h), 1);
    h.send(kSetLimits, set_limits(5, -1, kNoWindows, 200));
    CHECK_EQ(nak_detail(h), 1);
    h.send(kSetLimits, set_limits(5, 0, kNoWindows, 200, 0));  // max_samples >= 1
    CHECK_EQ(nak_detail(h), 3);
    // generic has no windows (±inf ceilings): ±inf windows allowed
    h.send(kSetLimits, set_limits(5, 0, {{-kInf, kInf}}, 200));
    CHECK(h.acked());
    h.send(kSetLimits, set_limits(10, 10, kNoWindows, 200));
    CHECK(h.acked());
    // u_fault 0 means the ceiling, not "off"
    h.send(kSetLimits, set_limits(5, 0, kNoWindows, 200));
    CHECK(h.acked());
    CHECK_EQ(h.dev.limits().u_fault, 10.0);
    CHECK_EQ(h.dev.limits().u_max, 5.0);
  }
  {  // a run with u_fault 0: |v| = 15 > the ceiling 10 faults (v3: off, clamped to u_max)
    Host h;
    start_gain(h, 1.0, 15.0, 1000, set_limits(5, 0, kNoWindows, 200));
    CHECK_EQ(h.tick(0.0), 0.0);
    CHECK(h.dev.last_fault() == FaultCode::kOutputLimit);
  }
  {  // without any SET_LIMITS: the ceilings (clamp at 10, hard limit 10)
    Host h;
    start_gain(h, 1.0, 9.0);
    CHECK_EQ(h.tick(-0.5), 9.5);
    CHECK_EQ(h.tick(-2.0), 0.0);  // 11 > u_fault = 10
    CHECK(h.dev.last_fault() == FaultCode::kOutputLimit);
  }
  // a board's ceiling windows: a run can narrow them, never lift them; beyond the n given
  // windows the ceiling's applies
  {
    Host h;
    const double lo[2] = {-0.5, -1.0}, hi[2] = {0.5, 1.0};
    CHECK(h.dev.set_ceilings(3.0, 4.0, 60.0, kPolarityBipolar, 2, lo, hi));
    CHECK_EQ(h.dev.limits().u_max, 3.0);
    CHECK_EQ(h.dev.limits().y_max[0], 0.5);
    CHECK(!h.dev.set_ceilings(NAN, 4.0, 60.0, kPolarityBipolar, 0, nullptr, nullptr));
    CHECK(!h.dev.set_ceilings(3.0, 4.0, 60.0, 2, 0, nullptr, nullptr));
    CHECK_EQ(h.dev.apparatus().u_max, 3.0);  // unchanged by a refused call
    h.send(kSetLimits, set_limits(3.5, 0, kNoWindows, 200));
    CHECK_EQ(nak_detail(h), 0);
    h.send(kSetLimits, set_limits(3, 4.5, kNoWindows, 200));
    CHECK_EQ(nak_detail(h), 1);
    h.send(kSetLimits, set_limits(3, 0, {{-1, 0.4}}, 200));
    CHECK_EQ(nak_detail(h), 5);
    h.send(kSetLimits, set_limits(3, 0, {{-0.4, kInf}}, 200));
    CHECK_EQ(nak_detail(h), 5);
    h.send(kSetLimits, set_limits(3, 0, {{-0.4, 0.4}, {-2, 0.9}}, 200));
    CHECK_EQ(nak_detail(h), 6);
    h.send(kSetLimits, set_limits(3, 0, {{-0.4, 0.4}, {NAN, 0.9}}, 200));
    CHECK_EQ(nak_detail(h), 6);
    h.send(kSetLimits, set_limits(3, 0, {{-0.4, 0.4}}, 200));
    CHECK(h.acked());
    CHECK_EQ(h.dev.limits().y_min[1], -1.0);  // signal 1: the ceiling window
    CHECK_EQ(h.dev.limits().u_fault, 4.0);
    h.send(kSetLimits, set_limits(3, 0, kNoWindows, 200, 1000));  // no window: the ceiling's
    CHECK(h.acked());
    start_gain(h, 1.0, 0.0);
    h.tick(0.45);  // inside the ceiling window
    CHECK(h.dev.state() == State::kRunning);
    CHECK_EQ(h.tick(0.6), 0.0);
    CHECK(h.dev.last_fault() == FaultCode::kStateLimit);
  }

  // watchdog range 100 ... 1000 ms (20 and 40 were v3's)
  {
    Host h;
    for (uint16_t wd : {uint16_t(20), uint16_t(40), uint16_t(99), uint16_t(1001)}) {
      h.send(kSetLimits, set_limits(1, 0, kNoWindows, wd));
      CHECK_EQ(h.nak_reason(), NakReason::kBadLimits);
      CHECK_EQ(nak_detail(h), 2);
    }
    for (uint16_t wd : {uint16_t(100), uint16_t(250), uint16_t(1000)}) {
      h.send(kSetLimits, set_limits(1, 0, kNoWindows, wd));
      CHECK(h.acked());
      CHECK_EQ(h.dev.limits().watchdog_ms, uint32_t(wd));
    }
  }

  // the watchdog at Δt = 1 s: supervise() every 1 ms trips it watchdog_ms (+ ≤ 2 ms) after
  // the last host frame, not at the next 1-s tick
  for (uint16_t wd : {uint16_t(100), uint16_t(200), uint16_t(1000)}) {
    Host h;
    start_gain(h, 1.0, 1.0, 1000000, set_limits(5, 0, kNoWindows, wd, 100));
    h.dev.supervise(0, false);
    CHECK_EQ(h.tick(0.0), 1.0);  // sample 0 at t = 0; the next tick would be at 1 s
    CHECK(h.dev.drive_enabled());
    // a heartbeat 30.3 ms later (between two supervise calls): the last host frame
    uint32_t t = 1000, last_frame = 0, trip = 0;
    for (; t < 3000000 && trip == 0; t += 1000) {
      if (t == 31000) {
        h.send(kHeartbeat);
        last_frame = 30300;
      }
      h.dev.supervise(t, false);
      if (h.dev.state() != State::kRunning) trip = t;
      else CHECK_EQ(h.dev.output(), 1.0);
    }
    h.drain();
    CHECK(trip > 0);
    CHECK(trip >= last_frame + wd * 1000u);
    CHECK(trip <= last_frame + wd * 1000u + 2000u);
    CHECK(trip < 1000000u || wd == 1000);  // before the next tick
    CHECK(h.dev.last_fault() == FaultCode::kWatchdog);
    CHECK_EQ(h.dev.output(), 0.0);
    CHECK(!h.dev.drive_enabled());
    CHECK_EQ(h.count(kFault), size_t(1));
  }
  {  // ARMED is watched too
    Host h;
    h.send(kSetController, set_controller(kCtrlP, 1000, {1.0, 0.0, kInf, 0.001}));
    h.send(kArm);
    h.dev.supervise(0, false);
    for (uint32_t t = 1000; t <= 202000; t += 1000) h.dev.supervise(t, false);
    CHECK(h.dev.state() == State::kFault);
    CHECK(h.dev.last_fault() == FaultCode::kWatchdog);
  }

  // the e-stop loop: open -> latched at once from supervise (FAULT estop once + STATUS),
  // ARM and START NAKed ESTOP_ACTIVE while it stays open; closed: ARM re-arms
  {
    Host h;
    start_gain(h, 1.0, 1.0);
    h.dev.supervise(h.now, false);
    CHECK_EQ(h.tick(0.0), 1.0);
    CHECK(h.dev.drive_enabled());
    const size_t from = h.got.size();
    h.dev.supervise(h.now, true);
    CHECK_EQ(h.dev.output(), 0.0);
    CHECK(!h.dev.drive_enabled());
    CHECK(h.dev.state() == State::kEstopped);
    CHECK(h.dev.estop_loop_open());
    for (int i = 0; i < 5; ++i) {
      h.dev.supervise(h.now + 1000 * uint32_t(i), true);
      h.tick(0.0);  // tick keeps the loop's last state: still latched
    }
    h.drain();
    // the partial batch, then one FAULT estop and one STATUS(ESTOPPED)
    CHECK(types_from(h, from) == std::vector<uint8_t>({kTelemetry, kFault, kStatus}));
    const Frame* fault = nullptr;
    for (const Frame& f : h.got) if (f.type == kFault) fault = &f;
    CHECK(fault && fault->payload[0] == uint8_t(FaultCode::kEstop) &&
          fault->payload[1] == uint8_t(State::kRunning));
    h.send(kArm);
    CHECK_EQ(h.nak_reason(), NakReason::kEstopActive);
    h.send(kStart);
    CHECK_EQ(h.nak_reason(), NakReason::kEstopActive);
    h.send(kGetStatus);  // still answered
    CHECK(h.reply(kStatus) != nullptr);
    h.dev.supervise(h.now, false);  // closed again: still latched until an explicit ARM
    CHECK(h.dev.state() == State::kEstopped);
    h.send(kStart);
    CHECK_EQ(h.nak_reason(), NakReason::kEstopLatched);
    h.send(kArm);
    CHECK(h.acked());
    h.send(kStart);
    CHECK(h.acked());
    CHECK_EQ(h.tick(0.0), 1.0);
    // a loop open while DISARMED latches too (a broken wire before any run)
    Host d;
    d.dev.supervise(0, true);
    d.drain();
    CHECK(d.dev.state() == State::kEstopped);
    CHECK_EQ(d.count(kFault), size_t(1));
    d.send(kSetController, set_controller(kCtrlP, 1000, {1.0, 0.0, kInf, 0.001}));
    CHECK(d.acked());  // configuring is allowed
    d.send(kArm);
    CHECK_EQ(d.nak_reason(), NakReason::kEstopActive);
  }

  // max_samples: the run ends by itself (the last sample held for its Δt), a normal end:
  // the last telemetry, STATUS(DISARMED), no FAULT
  {
    Host h;
    start_gain(h, 1.0, 1.0, 1000, set_limits(5, 0, kNoWindows, 200, 25));
    CHECK_EQ(h.dev.max_samples(), 25u);
    std::vector<double> u = run(h, 30);
    bool ran = true;
    for (int k = 0; k < 25; ++k) ran = ran && u[size_t(k)] == 1.0 - y_at(k);
    CHECK(ran);
    CHECK_EQ(u[25], 0.0);
    CHECK(h.dev.state() == State::kDisarmed);
    CHECK(h.dev.last_fault() == FaultCode::kNone);
    CHECK_EQ(h.count(kFault), size_t(0));
    CHECK_EQ(samples(h).size(), size_t(25));
    CHECK_EQ(h.dev.sample_index(), 25u);
    const Frame& last = h.got.back();
    CHECK(last.type == kStatus && last.payload[0] == uint8_t(State::kDisarmed) &&
          last.payload[1] == uint8_t(FaultCode::kNone));
    CHECK(h.got[h.got.size() - 2].type == kTelemetry);  // samples 20 .. 24 flushed first
    h.send(kArm);  // a new run: the same length again
    h.send(kStart);
    run(h, 30);
    CHECK_EQ(samples(h).size(), size_t(50));
  }
  // max_samples × Δt beyond the apparatus's longest run: START refused (BAD_LIMITS 3);
  // the default max_samples is max_run_s / Δt
  {
    Host h;
    CHECK(h.dev.set_ceilings(10, 10, 1.0, kPolarityBipolar, 0, nullptr, nullptr));
    h.send(kSetController, set_controller(kCtrlP, 1000, {1.0, 0.0, kInf, 0.001}));
    CHECK_EQ(h.dev.max_samples(), 1000u);  // 1 s / 1 ms
    h.send(kSetLimits, set_limits(5, 0, kNoWindows, 200, 1001));
    CHECK(h.acked());
    h.send(kArm);
    h.send(kStart);
    CHECK_EQ(h.nak_reason(), NakReason::kBadLimits);
    CHECK_EQ(nak_detail(h), 3);
    CHECK(h.dev.state() == State::kArmed);
    h.send(kStop);
    h.send(kSetLimits, set_limits(5, 0, kNoWindows, 200, 1000));
    h.send(kArm);
    h.send(kStart);
    CHECK(h.acked());
    h.send(kStop);
    // a longer Δt after SET_LIMITS: checked at START
    h.send(kSetController, set_controller(kCtrlP, 10000, {1.0, 0.0, kInf, 0.01}));
    h.send(kArm);
    h.send(kStart);
    CHECK_EQ(nak_detail(h), 3);
    h.send(kStop);
    // the default: 100 samples at 10 ms
    CHECK(h.dev.set_ceilings(10, 10, 1.0, kPolarityBipolar, 0, nullptr, nullptr));
    CHECK_EQ(h.dev.max_samples(), 100u);
    h.send(kSetReference, set_reference(kRefConstant, 1.0, 0));
    h.send(kArm);
    h.send(kStart);
    CHECK(h.acked());
    for (int k = 0; k < 120; ++k) {
      h.send(kHeartbeat);
      h.tick(0.0);
    }
    CHECK_EQ(samples(h).size(), size_t(100));
    CHECK(h.dev.state() == State::kDisarmed);
  }

  // SET_REFERENCE v4: offset c, SWEEP (kind 4); c = 0 gives v3's samples bit for bit
  {
    bool v3_same = true;
    for (uint8_t kind : {uint8_t(kRefConstant), uint8_t(kRefStep), uint8_t(kRefSquare),
                         uint8_t(kRefSine)})
      for (double a : {0.3, -0.2, 0.0})
        for (int k = 0; k < 3000; ++k) {
          const double t = double(k) * 0.001, b = 2.5;
          Reference r;
          r.kind = kind; r.a = a; r.b = b;
          v3_same = v3_same && same_bits(r.at(t), v3_reference(kind, a, b, t));
        }
    CHECK(v3_same);
    Reference sweep, sine;
    sweep.kind = kRefSweep; sweep.a = 0.5; sweep.b = 3.0; sweep.d = 0.0;
    sine.kind = kRefSine; sine.a = 0.5; sine.b = 3.0;
    bool d0 = true, formula = true;
    for (int k = 0; k < 2000; ++k) {
      const double t = double(k) * 0.01;
      d0 = d0 && same_bits(sweep.at(t), sine.at(t));
      Reference s = sweep;
      s.d = 0.2; s.c = -0.1;
      formula = formula && s.at(t) == -0.1 + 0.5 * std::sin((3.0 / 0.2) * (std::exp(0.2 * t) - 1.0));
    }
    CHECK(d0);
    CHECK(formula);
    Reference off;
    off.kind = kRefStep; off.a = 1.0; off.b = 0.5; off.c = 0.25;
    CHECK_EQ(off.at(0.0), 0.25);
    CHECK_EQ(off.at(0.6), 1.25);

    Host h;
    h.send(kSetReference, set_reference(kRefSweep, 0.5, 0.0, 0, 0.1));  // b > 0
    CHECK_EQ(h.nak_reason(), NakReason::kBadReference);
    h.send(kSetReference, set_reference(kRefSweep, 0.5, 1.0, 0, -0.1));  // d >= 0
    CHECK_EQ(h.nak_reason(), NakReason::kBadReference);
    h.send(kSetReference, set_reference(kRefSine, 0.5, 1.0, kInf, 0));
    CHECK_EQ(h.nak_reason(), NakReason::kBadReference);
    h.send(kSetReference, set_reference(kRefSine, 0.5, 1.0, 0, NAN));
    CHECK_EQ(h.nak_reason(), NakReason::kBadReference);
    h.send(kSetReference, set_reference(5, 0.5, 1.0, 0, 0));
    CHECK_EQ(h.nak_reason(), NakReason::kBadReference);
    std::vector<uint8_t> v3ref(17);  // kind a b: v3's layout
    Writer w(v3ref.data(), v3ref.size());
    w.u8(kRefSine); w.f64(1); w.f64(1);
    h.send(kSetReference, v3ref);
    CHECK_EQ(h.nak_reason(), NakReason::kBadLength);
    // the samples of a run: r in the telemetry is c + the sweep at t = k Δt
    h.send(kSetController, set_controller(kCtrlP, 10000, {1.0, 0.0, kInf, 0.01}));
    h.send(kSetReference, set_reference(kRefSweep, 0.5, 2.0, 0.1, 0.3));
    CHECK(h.acked());
    h.send(kArm);
    h.send(kStart);
    for (int k = 0; k < 200; ++k) {
      h.send(kHeartbeat);
      h.tick(y_at(k));
    }
    h.send(kStop);
    std::vector<Sample> s = samples(h);
    CHECK_EQ(s.size(), size_t(200));
    bool rs = s.size() == 200;
    for (size_t k = 0; rs && k < s.size(); ++k) {
      const double t = double(k) * 0.01;
      const double r = 0.1 + 0.5 * std::sin((2.0 / 0.3) * (std::exp(0.3 * t) - 1.0));
      rs = s[k].r == float(r) && s[k].v == float(r - y_at(int(k)));
    }
    CHECK(rs);
  }

  // HELLO_REPLY v4: v3's payload, then polarity, the ceilings, the watchdog range and the
  // ceiling windows
  {
    Host h;
    h.send(kHello, {kProtocolVersion});
    Hello g = parse_hello(*h.reply(kHelloReply));
    CHECK(g.ok);
    CHECK_EQ(g.protocol, 4);
    CHECK_EQ(g.fw, std::string("control-lab-fw 0.4.2"));
    CHECK_EQ(g.dt_min, kDtMinUs);
    CHECK_EQ(g.dt_max, 1000000u);
    CHECK_EQ(g.polarity, uint8_t(kPolarityBipolar));
    CHECK_EQ(g.u_max, 10.0);
    CHECK_EQ(g.u_fault, 10.0);
    CHECK_EQ(g.max_run_s, 3600.0);
    CHECK_EQ(g.wd_min, 100);
    CHECK_EQ(g.wd_max, 1000);
    CHECK(g.windows.empty());
    Apparatus tank;
    tank.name = "tank";
    tank.n_sensors = 1;
    tank.polarity = kPolarityUnipolar;
    tank.u_max = 3.3;
    tank.u_fault = 3.5;
    tank.max_run_s = 900.0;
    tank.n_windows = 1;
    tank.y_min[0] = 0.0;
    tank.y_max[0] = 0.3;
    h.dev.set_apparatus(tank);
    h.send(kHello, {kProtocolVersion});
    Hello t = parse_hello(*h.reply(kHelloReply));
    CHECK(t.ok);
    CHECK_EQ(t.name, std::string("tank"));
    CHECK_EQ(t.sensors, 1);
    CHECK_EQ(t.polarity, uint8_t(kPolarityUnipolar));
    CHECK_EQ(t.u_max, 3.3);
    CHECK_EQ(t.u_fault, 3.5);
    CHECK_EQ(t.max_run_s, 900.0);
    CHECK(t.windows.size() == 1 && t.windows[0].first == 0.0 && t.windows[0].second == 0.3);
  }

  // UNIPOLAR (a pump): u < 0 clamped to 0 with CLAMPED; BIPOLAR passes it
  {
    Host h;
    CHECK(h.dev.set_ceilings(10, 10, 3600, kPolarityUnipolar, 0, nullptr, nullptr));
    start_gain(h, 1.0, 0.1);
    CHECK_EQ(h.tick(0.0), 0.1);
    CHECK_EQ(h.tick(0.3), 0.0);  // v = −0.2
    h.send(kStop);
    std::vector<Sample> s = samples(h);
    CHECK(s.size() == 2 && !(s[0].flags & kSampleClamped) && (s[1].flags & kSampleClamped));
    CHECK(s.size() == 2 && s[1].u == 0.0f && s[1].v == float(0.1 - 0.3));
    Host b;
    start_gain(b, 1.0, 0.1);
    CHECK_EQ(b.tick(0.3), 0.1 - 0.3);
  }

  // receive / frame_ready / handle_ready: one frame at a time
  {
    Device d;
    uint8_t w1[kMaxEncoded + 1], w2[kMaxEncoded + 1];
    const size_t n1 = encode_frame(kGetStatus, 1, nullptr, 0, w1, sizeof w1);
    const size_t n2 = encode_frame(kHeartbeat, 2, nullptr, 0, w2, sizeof w2);
    std::vector<uint8_t> both(w1, w1 + n1);
    both.insert(both.end(), w2, w2 + n2);
    CHECK(!d.frame_ready());
    CHECK_EQ(d.receive(both.data(), both.size()), n1);  // up to and including frame 1
    CHECK(d.frame_ready());
    CHECK_EQ(d.receive(both.data() + n1, n2), size_t(0));  // handle_ready first
    CHECK_EQ(d.tx_queued(), size_t(0));
    d.handle_ready();
    CHECK(!d.frame_ready());
    CHECK_EQ(d.tx_queued(), size_t(1));  // the STATUS, not yet built
    CHECK_EQ(d.receive(both.data() + n1, n2), n2);
    d.handle_ready();
    CHECK_EQ(d.rx_stats().frames_ok, 2u);
    CHECK_EQ(d.receive(w1, n1 - 1), n1 - 1);  // no delimiter yet: all consumed, no frame
    CHECK(!d.frame_ready());
  }

  // no framing in ISR context: tick() and supervise() (and handle_ready(), which the
  // sketch calls under noInterrupts()) never CRC or COBS-encode; read_tx() builds the
  // frames. (v3 encoded every frame in tick(): this fails there.)
  {
    Host h;
    start_gain(h, 1.0, 1.0);
    h.dev.supervise(h.now, false);
    const FramingCounters before = framing_counters();
    for (int k = 0; k < 35; ++k) {  // 3 full telemetry batches, then a partial one
      h.dev.supervise(h.now, false);
      const double y0 = 0.0;
      h.dev.tick(h.now, &y0, 1);
      h.now += 1000;
    }
    double y = -20.0;  // v = 21 beyond the hard limit: FAULT output_limit, partial batch
    h.dev.tick(h.now, &y, 1);
    h.dev.supervise(h.now, true);  // and the e-stop loop
    CHECK_EQ(framing_counters().crc_calls, before.crc_calls);
    CHECK_EQ(framing_counters().encode_calls, before.encode_calls);
    CHECK_EQ(h.dev.tx_built(), size_t(0));  // nothing built yet
    CHECK(h.dev.tx_pending() > 0);  // but something waits (the sketch checks this)
    // 3 batches + the partial one + FAULT + STATUS + FAULT estop + STATUS
    CHECK_EQ(h.dev.tx_queued(), size_t(8));
    // handle_ready queues its answer without framing it
    uint8_t w[kMaxEncoded + 1];
    const size_t n = encode_frame(kGetStatus, 9, nullptr, 0, w, sizeof w);
    CHECK_EQ(h.dev.receive(w, n), n);
    const FramingCounters parsed = framing_counters();
    h.dev.handle_ready();
    CHECK_EQ(framing_counters().crc_calls, parsed.crc_calls);
    CHECK_EQ(framing_counters().encode_calls, parsed.encode_calls);
    const size_t from = h.got.size();
    const size_t bound = h.dev.tx_pending();
    std::vector<uint8_t> all(bound + 1);
    const size_t got = h.dev.read_tx(all.data(), all.size());
    CHECK(got > 0 && got <= bound);  // tx_pending() is an upper bound
    CHECK_EQ(h.dev.tx_pending(), size_t(0));
    for (size_t i = 0; i < got; ++i)
      if (h.rx.push(all[i])) h.got.push_back(h.rx.frame());
    CHECK_EQ(framing_counters().encode_calls, parsed.encode_calls + 9);
    CHECK(types_from(h, from) ==
          std::vector<uint8_t>({kTelemetry, kTelemetry, kTelemetry, kTelemetry, kFault,
                                kStatus, kFault, kStatus, kStatus}));
    CHECK_EQ(h.dev.tx_queued(), size_t(0));
    CHECK_EQ(samples(h).size(), size_t(35));
  }

  // the frame order of v3 at STOP, ESTOP and a fault: the partial batch first
  {
    Host h;
    start_gain(h, 1.0, 1.0);
    size_t from = h.got.size();
    run(h, 13);
    h.send(kStop);
    CHECK(types_from(h, from) ==
          std::vector<uint8_t>({kTelemetry, kTelemetry, kAck, kStatus}));
    h.send(kArm);
    h.send(kStart);
    from = h.got.size();
    run(h, 3);
    h.send(kEstop);
    CHECK(types_from(h, from) ==
          std::vector<uint8_t>({kTelemetry, kFault, kStatus, kAck}));
    h.send(kArm);
    h.send(kStart);
    from = h.got.size();
    run(h, 4);
    h.tick(NAN);
    CHECK(types_from(h, from) == std::vector<uint8_t>({kTelemetry, kFault, kStatus}));
  }

  // 0.4.1: SET_CONTROLLER's operating point (ch. 14's leaky tank, u = 0.8 V, y = 0.07 m):
  // the controller sees y − y_op, the actuator gets u_op + u, telemetry keeps the
  // deviations, and every safe state is 0 (not u_op)
  {
    auto with_op = [](double K, double u_op, double y_op) {
      std::vector<uint8_t> b = set_controller(kCtrlP, 1000, {K, 0.0, kInf, 1e-3});
      b[1] = kFlagOperatingPoint;
      const size_t at = b.size();
      b.resize(at + 16);
      Writer w(b.data() + at, 16);
      w.f64(u_op);
      w.f64(y_op);
      return b;
    };
    Host h;
    const double lo[1] = {-0.05}, hi[1] = {0.2};
    CHECK(h.dev.set_ceilings(10.0, 100.0, 10800.0, kPolarityBipolar, 1, lo, hi));
    h.send(kSetController, with_op(2.0, 0.8, 0.07));
    CHECK(h.acked());
    h.send(kSetLimits, set_limits(0.8, 0, {{-0.01, 0.2}}, 200));
    CHECK(h.acked());
    h.send(kSetReference, set_reference(kRefConstant, 0.01, 0));
    h.send(kArm);
    CHECK_EQ(h.dev.output(), 0.0);  // ARMED: 0 V, not the operating point
    h.send(kStart);
    CHECK(h.dev.state() == State::kRunning);
    // level 0.07 (the operating point): e = 0.01 − 0 → u = 0.02, the pump gets 0.82
    CHECK_EQ(h.tick(0.07), 0.8 + 2.0 * (0.01 - (0.07 - 0.07)));
    // level 0.2: y = 0.13, u = 2 (0.01 − 0.13) = −0.24 → 0.56
    CHECK_EQ(h.tick(0.2), 0.8 + 2.0 * (0.01 - (0.2 - 0.07)));
    h.send(kSetLimits, set_limits(0.8, 0, {{-0.5, 0.2}}, 200));
    CHECK_EQ(h.nak_reason(), NakReason::kBadState);  // limits change only between runs
    h.send(kStop);
    CHECK_EQ(h.dev.output(), 0.0);
    h.drain();
    const std::vector<Sample> all = samples(h);
    CHECK_EQ(all.size(), size_t(2));
    CHECK_EQ(double(all[0].y), double(float(0.07 - 0.07)));  // telemetry: y − y_op
    CHECK_EQ(double(all[1].y), double(float(0.2 - 0.07)));
    CHECK_EQ(double(all[1].u), double(float(2.0 * (0.01 - (0.2 - 0.07)))));  // the deviation
    // the window is on the sensor (the absolute level): 0.21 > 0.2 faults
    h.send(kArm);
    h.send(kStart);
    CHECK_EQ(h.tick(0.21), 0.0);
    CHECK(h.dev.last_fault() == FaultCode::kStateLimit);
    // the clamp acts on the deviation: an empty tank (level 0, y = −0.07) with K = 20 asks
    // u = 20 (0.01 + 0.07) = 1.6, clamped to u_max = 0.8: the pump gets 0.8 + 0.8 = 1.6
    {
      Host c;
      CHECK(c.dev.set_ceilings(10.0, 100.0, 10800.0, kPolarityBipolar, 1, lo, hi));
      c.send(kSetController, with_op(20.0, 0.8, 0.07));
      c.send(kSetLimits, set_limits(0.8, 0, {{-0.01, 0.2}}, 200));
      CHECK(c.acked());
      c.send(kSetReference, set_reference(kRefConstant, 0.01, 0));
      c.send(kArm);
      c.send(kStart);
      CHECK(c.dev.state() == State::kRunning);
      CHECK_EQ(c.tick(0.0), 0.8 + 0.8);
      c.send(kStop);
      const std::vector<Sample> cs = samples(c);
      CHECK_EQ(cs.size(), size_t(1));
      CHECK(cs[0].flags & kSampleClamped);
      CHECK_EQ(double(cs[0].u), double(float(0.8)));  // the clamped deviation
      CHECK_EQ(double(cs[0].v), double(float(20.0 * (0.01 - (0.0 - 0.07)))));
    }
    // |u_op| + u_max beyond the ceiling: START refused (BAD_LIMITS, u_max)
    Host g;
    CHECK(g.dev.set_ceilings(1.0, 10.0, 10800.0, kPolarityBipolar, 0, nullptr, nullptr));
    g.send(kSetController, with_op(2.0, 0.8, 0.07));
    CHECK(g.acked());
    g.send(kSetLimits, set_limits(0.5, 0, kNoWindows, 200));
    g.send(kSetReference, set_reference(kRefConstant, 0.0, 0));
    g.send(kArm);
    g.send(kStart);
    CHECK_EQ(g.nak_reason(), NakReason::kBadLimits);
    CHECK_EQ(nak_detail(g), 0);
    g.send(kStop);
    // u_op non-finite, at or above the clamp ceiling, negative on a unipolar apparatus,
    // y_op non-finite: BAD_PARAM_VALUE naming the field (n = 4 params: 4, 5)
    g.send(kSetController, with_op(2.0, NAN, 0.0));
    CHECK_EQ(g.nak_reason(), NakReason::kBadParamValue);
    CHECK_EQ(nak_detail(g), 4);
    g.send(kSetController, with_op(2.0, 1.0, 0.0));
    CHECK_EQ(nak_detail(g), 4);
    g.send(kSetController, with_op(2.0, 0.5, kInf));
    CHECK_EQ(nak_detail(g), 5);
    CHECK(g.dev.set_ceilings(3.3, 3.3, 600.0, kPolarityUnipolar, 0, nullptr, nullptr));
    g.send(kSetController, with_op(2.0, -0.1, 0.0));
    CHECK_EQ(nak_detail(g), 4);
    // a unipolar pump around u_op: the actuator never goes below 0 (u clamped to −u_op)
    Host p;
    CHECK(p.dev.set_ceilings(3.3, 3.3, 600.0, kPolarityUnipolar, 0, nullptr, nullptr));
    p.send(kSetController, with_op(10.0, 0.8, 0.0));
    p.send(kSetLimits, set_limits(2.0, 0, kNoWindows, 200, 1000));
    CHECK(p.acked());
    p.send(kSetReference, set_reference(kRefConstant, 0.0, 0));
    p.send(kArm);
    p.send(kStart);
    CHECK_EQ(p.tick(0.1), 0.0);  // u = −1 → −0.8: the pump at 0 V, flagged clamped
    p.send(kStop);
    CHECK(samples(p).back().flags & kSampleClamped);
    CHECK_EQ(double(samples(p).back().u), double(float(-0.8)));
  }
}
