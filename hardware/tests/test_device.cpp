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
                                    bool cascade = false, double F_v = 0, double K_a = 0) {
  std::vector<uint8_t> b(7 + 8 * p.size() + (cascade ? 16 : 0));
  Writer w(b.data(), b.size());
  w.u8(id);
  w.u8(cascade ? kFlagCascadeVelocityLoop : 0);
  w.u32(dt_us);
  w.u8(uint8_t(p.size()));
  for (double x : p) w.f64(x);
  if (cascade) { w.f64(F_v); w.f64(K_a); }
  return b;
}

std::vector<uint8_t> set_limits(double u_max, double u_fault, double y_min, double y_max,
                                uint16_t wd_ms) {
  std::vector<uint8_t> b(34);
  Writer w(b.data(), b.size());
  w.f64(u_max); w.f64(u_fault); w.f64(y_min); w.f64(y_max); w.u16(wd_ms);
  return b;
}

std::vector<uint8_t> set_reference(uint8_t kind, double a, double b_) {
  std::vector<uint8_t> b(17);
  Writer w(b.data(), b.size());
  w.u8(kind); w.f64(a); w.f64(b_);
  return b;
}

const double kInf = INFINITY;

}  // namespace

void test_device() {
  // handshake
  {
    Host h;
    h.send(kHello, {1});
    const Frame* f = h.reply(kHelloReply);
    CHECK(f != nullptr);
    if (f) {
      Reader rd(f->payload, f->len);
      CHECK_EQ(rd.u8(), kProtocolVersion);
      uint8_t len = rd.u8();
      CHECK_EQ(std::string(reinterpret_cast<const char*>(f->payload + 2), len),
               std::string(kFirmwareVersion));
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
      CHECK_EQ(tf->len, kTelemetryHeaderBytes + 10 * kTelemetrySampleBytes);
      uint8_t flags1 = tf->payload[kTelemetryHeaderBytes + kTelemetrySampleBytes + 16];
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
    h.send(kSetController, set_controller(kCtrlIP, 1000, {4.0, 4.0, 0.015, 0.001}, true,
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
}
