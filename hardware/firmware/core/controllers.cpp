#include "controllers.hpp"

#include <cmath>

namespace cl {

namespace {

constexpr size_t kHead = 9;  // mode_imc header: n2, F_1, 1/T(0), v_max, a_f, use_imc,
                             // e_max, 1/C_1, n

// state_feedback header: n_w, n_y, n_log, a_0, rate·Δt, u_max, n_s; then the limits a
// (n_s), start (n_rows + 1), column (nnz), value (nnz) of the sparse rows over
// z = [w; y; r_f; s] (sims/controllers/state_feedback.py: HEADER, MAX_W, MAX_Y, MAX_LOG,
// MAX_S)
constexpr size_t kSfHeader = 7;
constexpr int kSfMaxW = int(kMaxState) - 1;  // state [r_f, w (n_w)]
constexpr int kSfMaxY = 4;                   // measured signals (TELEMETRY)
constexpr int kSfMaxLog = int(kMaxLog);
constexpr int kSfMaxS = 6;                   // saturated signals: nested (10.18)–(10.22), IMC (11.20)
constexpr size_t kSfMaxZ =
    size_t(kSfMaxW) + size_t(kSfMaxY) + 1 + size_t(kSfMaxS);  // [w; y; r_f; s]

bool finite(double x) { return std::isfinite(x); }
bool positive_or_inf(double x) { return x > 0.0 && !std::isnan(x); }  // a limit: > 0, inf ok

size_t mode_imc_count(int n2, int n) {
  return kHead + size_t(n2) + size_t(n2 * n2) + size_t(n2) + size_t(n * n) + size_t(n) +
         size_t(n);
}

Validation bad(NakReason r, size_t i = 0xFF) {
  Validation v;
  v.reason = r;
  v.detail = uint8_t(i);
  return v;
}

// An integer in [lo, hi] (false for NaN and ±inf).
bool integer_in(double x, double lo, double hi) {
  return x >= lo && x <= hi && x == std::floor(x);
}

// The state_feedback layout (n within the card's counts already): sizes within the
// firmware's bounds, n_s limits each > 0 (∞ allowed), exactly 7 + n_s + n_rows + 1 + 2·nnz
// values, `start` from 0 non-decreasing, every column inside z = [w; y; r_f; s], row 0
// (the lag's input e) reading only [w; y] and the saturated signal s_k's row only
// [w; y; r_f; s_1 … s_{k−1}]. Everything state_feedback's step needs to stay inside p, s,
// y, log and its z.
Validation state_feedback_layout(const double* p, size_t n) {
  if (!integer_in(p[0], 0.0, kSfMaxW)) return bad(NakReason::kBadParamValue, 0);
  if (!integer_in(p[1], 1.0, kSfMaxY)) return bad(NakReason::kBadParamValue, 1);
  if (!integer_in(p[2], 0.0, kSfMaxLog)) return bad(NakReason::kBadParamValue, 2);
  if (!integer_in(p[6], 0.0, kSfMaxS)) return bad(NakReason::kBadParamValue, 6);
  const int n_w = int(p[0]), n_y = int(p[1]), n_log = int(p[2]), n_s = int(p[6]);
  const size_t first = kSfHeader + size_t(n_s);  // start[0]
  const size_t n_rows = size_t(n_s + n_w + n_log + 2);
  const size_t col = first + n_rows + 1;  // first column entry
  if (n < col) return bad(NakReason::kBadParamCount);  // start[n_rows] is not there
  for (size_t i = kSfHeader; i < first; ++i) {
    if (!positive_or_inf(p[i])) return bad(NakReason::kBadParamValue, i);
  }
  if (p[first] != 0.0) return bad(NakReason::kBadParamValue, first);
  for (size_t i = first + 1; i < col; ++i) {  // start[k] <= kMaxParams: int() defined
    if (!integer_in(p[i], p[i - 1], double(kMaxParams)))
      return bad(NakReason::kBadParamValue, i);
  }
  const size_t nnz = size_t(p[first + n_rows]);
  if (n != col + 2 * nnz) return bad(NakReason::kBadParamCount);
  const double width = double(n_w + n_y + 1 + n_s);  // columns of z
  for (size_t k = 0; k < n_rows; ++k) {
    // row 0: [w; y]; row k <= n_s: [w; y; r_f; s_1 … s_{k−1}]; the others: all of z
    const double end = k == 0 ? double(n_w + n_y)
                       : k <= size_t(n_s) ? double(n_w + n_y + int(k)) : width;
    for (size_t i = col + size_t(p[first + k]); i < col + size_t(p[first + k + 1]); ++i) {
      if (!integer_in(p[i], 0.0, end - 1.0)) return bad(NakReason::kBadParamValue, i);
    }
  }
  return Validation{};
}

// Rate-limited first-order lag of sims.blocks.rate_limited_lag_step (figs. 7.5, 8.6):
// ṙ_f = sat((r_0 − r_f)/T_0, rate), a = e^{−Δt/T_0}, limit = rate·Δt per sample.
double rate_limited_lag_step(double* s, size_t i, double u, double a, double limit) {
  double x = s[i];
  double delta = (1.0 - a) * (u - x);
  if (delta > limit) {
    delta = limit;
  } else if (delta < -limit) {
    delta = -limit;
  }
  x = x + delta;
  s[i] = x;
  return x;
}

// Forward-Euler integrator of sims.blocks.integrator_step: returns ∫e up to the previous
// sample, then adds e·Δt (what the Arduino program computes for (5.8)/(5.13)).
double integrator_step(double* s, size_t i, double e, double dt) {
  double out = s[i];
  s[i] = out + dt * e;
  return out;
}

// First-order lag 1/(T s + 1), exact at Δt (sims.blocks.lag_step): x = a x + (1 - a) u.
double lag_step(double* s, size_t i, double u, double a) {
  double x = a * s[i] + (1.0 - a) * u;
  s[i] = x;
  return x;
}

// mode_imc._loop_input: v_l = F_1 (x_1 + X x_2) + ref / T(0), returns v_l and z_1.
double loop_input(double x1, const double* x2, const double* p, int n2, double ref,
                  double* z1_out) {
  double z1 = x1;
  for (int i = 0; i < n2; ++i) z1 += p[kHead + i] * x2[i];
  *z1_out = z1;
  return p[1] * z1 + ref * p[2];
}

// mode_imc._ss_update: x[off:off+n] <- Ad x + Bd v (Ad at p[a0], row-major; Bd at p[b0]).
void ss_update(double* x, size_t off, int n, size_t a0, size_t b0, const double* p,
               double v) {
  double tmp[kModeImcMaxOrder];
  for (int r = 0; r < n; ++r) {
    double acc = p[b0 + r] * v;
    for (int c = 0; c < n; ++c) acc += p[a0 + size_t(r * n + c)] * x[off + c];
    tmp[r] = acc;
  }
  for (int r = 0; r < n; ++r) x[off + r] = tmp[r];
}

}  // namespace

const ControllerInfo* controller_info(uint8_t id) {
  return id < kNumControllers ? &kControllerInfo[id] : nullptr;
}

Validation check_layout(uint8_t id, const double* p, size_t n) {
  const ControllerInfo* info = controller_info(id);
  if (!info) return bad(NakReason::kUnknownController);
  if (n < info->min_params || n > info->max_params) return bad(NakReason::kBadParamCount);
  if (id == kCtrlModeImc) {
    double n2d = p[0], nd = p[8];
    if (!(n2d >= 0.0 && n2d <= kModeImcMaxOrder - 1 && n2d == std::floor(n2d)))
      return bad(NakReason::kBadParamValue, 0);
    if (!(nd == n2d + 1.0)) return bad(NakReason::kBadParamValue, 8);
    if (n != mode_imc_count(int(n2d), int(nd))) return bad(NakReason::kBadParamCount);
  }
  if (id == kCtrlStateFeedback) return state_feedback_layout(p, n);
  return Validation{};
}

Validation validate_controller(uint8_t id, uint32_t dt_us, const double* p, size_t n) {
  const ControllerInfo* info = controller_info(id);
  if (!info) return bad(NakReason::kUnknownController);
  if (dt_us < kDtMinUs || dt_us > kDtMaxUs) return bad(NakReason::kBadDt);
  if (n < info->min_params || n > info->max_params) return bad(NakReason::kBadParamCount);
  for (size_t i = 0; i < n; ++i) {
    if (std::isnan(p[i])) return bad(NakReason::kBadParamValue, i);
  }
  const double dt = double(dt_us) / 1e6;  // nearest double to Δt, as sims' literal
  if (info->dt_index != 0xFF) {
    double pdt = p[info->dt_index];
    if (!(std::fabs(pdt - dt) <= 1e-9 * dt)) return bad(NakReason::kBadDt, info->dt_index);
  }
  switch (id) {
    case kCtrlCartVelocity:
      if (!(finite(p[0]) && p[0] > 0.0)) return bad(NakReason::kBadParamValue, 0);
      if (!(finite(p[1]) && p[1] > 0.0)) return bad(NakReason::kBadParamValue, 1);
      break;
    case kCtrlP:
    case kCtrlPi:
    case kCtrlIp:
      for (size_t i = 0; i < 2; ++i)
        if (!finite(p[i])) return bad(NakReason::kBadParamValue, i);
      if (!positive_or_inf(p[2])) return bad(NakReason::kBadParamValue, 2);
      break;
    case kCtrlImcP:
      if (!finite(p[0])) return bad(NakReason::kBadParamValue, 0);
      if (!positive_or_inf(p[1])) return bad(NakReason::kBadParamValue, 1);
      if (!(p[2] >= 0.0 && p[2] < 1.0)) return bad(NakReason::kBadParamValue, 2);
      break;
    case kCtrlPiAw:
      if (!finite(p[0])) return bad(NakReason::kBadParamValue, 0);
      if (!(p[1] > 0.0)) return bad(NakReason::kBadParamValue, 1);  // T_I = inf: P only
      if (!positive_or_inf(p[2])) return bad(NakReason::kBadParamValue, 2);
      if (!(finite(p[3]) && p[3] >= 0.0)) return bad(NakReason::kBadParamValue, 3);
      break;
    case kCtrlModeImc: {
      double n2d = p[0], nd = p[8];
      if (!(n2d >= 0.0 && n2d <= kModeImcMaxOrder - 1 && n2d == std::floor(n2d)))
        return bad(NakReason::kBadParamValue, 0);
      if (!(nd == n2d + 1.0)) return bad(NakReason::kBadParamValue, 8);
      int n2 = int(n2d), no = int(nd);
      if (n != mode_imc_count(n2, no)) return bad(NakReason::kBadParamCount);
      const size_t must_be_finite[] = {1, 2, 7};  // F_1, 1/T(0), 1/C_1
      for (size_t i : must_be_finite)
        if (!finite(p[i])) return bad(NakReason::kBadParamValue, i);
      if (p[7] == 0.0) return bad(NakReason::kBadParamValue, 7);
      if (!positive_or_inf(p[3])) return bad(NakReason::kBadParamValue, 3);
      if (!(p[4] >= 0.0 && p[4] < 1.0)) return bad(NakReason::kBadParamValue, 4);
      if (!(p[5] == 0.0 || p[5] == 1.0)) return bad(NakReason::kBadParamValue, 5);
      if (!positive_or_inf(p[6])) return bad(NakReason::kBadParamValue, 6);
      for (size_t i = kHead; i < n; ++i)
        if (!finite(p[i])) return bad(NakReason::kBadParamValue, i);
      break;
    }
    case kCtrlStateFeedback: {
      Validation layout = state_feedback_layout(p, n);
      if (!layout.ok()) return layout;
      if (!(p[3] >= 0.0 && p[3] < 1.0)) return bad(NakReason::kBadParamValue, 3);  // a_0
      if (!(p[4] >= 0.0)) return bad(NakReason::kBadParamValue, 4);  // rate·Δt, inf ok
      if (!positive_or_inf(p[5])) return bad(NakReason::kBadParamValue, 5);  // u_max
      const size_t n_s = size_t(p[6]);
      const size_t n_rows = n_s + size_t(p[0]) + size_t(p[2]) + 2;
      const size_t nnz = size_t(p[kSfHeader + n_s + n_rows]);
      for (size_t i = n - nnz; i < n; ++i)  // the values
        if (!finite(p[i])) return bad(NakReason::kBadParamValue, i);
      break;
    }
    default:
      return bad(NakReason::kUnknownController);
  }
  return Validation{};
}

size_t controller_state_size(uint8_t id, const double* p, size_t n) {
  const ControllerInfo* info = controller_info(id);
  if (!info) return 0;
  if (info->n_state != kStateFromParams) return info->n_state;
  if (id == kCtrlStateFeedback) return n > 0 ? 1 + size_t(p[0]) : 0;  // [r_f, w (n_w)]
  if (id != kCtrlModeImc || n < kHead) return 0;
  // mode_imc.state_size: n_2 observer states, plus x_f and the model's n with IMC
  size_t n2 = size_t(p[0]), no = size_t(p[8]);
  return n2 + (p[5] > 0.5 ? 1 + no : 0);
}

double CartVelocityLoop::step(double y, double v0) {
  const double p[3] = {F_v, K_a, dt};
  double log[kMaxLog];
  return controller_step(kCtrlCartVelocity, p, s, &y, v0, log);
}

size_t controller_log_size(uint8_t id, const double* p, size_t n) {
  const ControllerInfo* info = controller_info(id);
  if (!info) return 0;
  if (info->n_log != kFromParams) return info->n_log;
  return n > 2 ? size_t(p[2]) : 0;  // state_feedback: [n_w, n_y, n_log, ...]
}

size_t controller_signal_count(uint8_t id, const double* p, size_t n) {
  const ControllerInfo* info = controller_info(id);
  if (!info) return 0;
  if (info->n_y != kFromParams) return info->n_y;
  return n > 1 ? size_t(p[1]) : 0;  // state_feedback: [n_w, n_y, ...]
}

void Controller::configure(uint8_t id, uint32_t dt_us, const double* params, size_t n,
                           bool cascade, double F_v, double K_a) {
  id_ = id;
  n_params_ = n;
  for (size_t i = 0; i < n; ++i) p_[i] = params[i];
  n_state_ = controller_state_size(id, params, n);
  n_y_ = controller_signal_count(id, params, n);
  n_log_ = controller_log_size(id, params, n);
  cascade_ = cascade && id != kCtrlCartVelocity;
  inner_.F_v = F_v;
  inner_.K_a = K_a;
  inner_.dt = double(dt_us) / 1e6;  // nearest double to Δt, as sims' literal
  configured_ = true;
  reset();
}

void Controller::reset() {
  for (double& s : s_) s = 0.0;
  for (double& l : log_) l = 0.0;
  inner_.reset();
}

double Controller::step(const double* y, double r, double /*t*/) {
  return actuate(y, output(y, r));
}

double Controller::output(const double* y, double r) {
  return controller_step(id_, p_, s_, y, r, log_);  // cart_velocity: r is v_0 (fig. 4.11)
}

double Controller::actuate(const double* y, double w) {
  return cascade_ ? inner_.step(y[0], w) : w;
}

double controller_step(uint8_t id, const double* p, double* s, const double* ys, double r,
                       double* log) {
  const double y = ys[0];  // the single-output controllers measure one signal
  switch (id) {
    case kCtrlCartVelocity: {  // cart_velocity.cart_velocity_step, fig. 4.11
      double F_v = p[0], K_a = p[1], dt = p[2];
      double ydot = 0.0;
      if (s[1] > 0.5) ydot = (y - s[0]) / dt;  // (4.6)
      s[0] = y;
      s[1] = 1.0;
      double v1 = r / K_a;          // gain compensation (4.16), K_a of (4.15)
      log[0] = ydot; log[1] = v1;
      return F_v * (v1 - ydot);     // velocity feedback (4.9)
    }
    case kCtrlP: {  // pid.p_step
      double e = r - y;
      double v1 = p[0] * e;  // (5.2)
      log[0] = e; log[1] = 0.0; log[2] = v1;
      return saturation(v1, p[2]);  // (5.17)
    }
    case kCtrlPi: {  // pid.pi_step
      double e = r - y;
      double x_c = integrator_step(s, 0, e, p[3]);
      double v1 = p[0] * e + p[1] * x_c;  // (5.8)
      log[0] = e; log[1] = x_c; log[2] = v1;
      return saturation(v1, p[2]);  // (5.17)
    }
    case kCtrlIp: {  // pid.ip_step
      double e = r - y;
      double x_c = integrator_step(s, 0, e, p[3]);
      double v1 = -p[0] * y + p[1] * x_c;  // (5.13)
      log[0] = e; log[1] = x_c; log[2] = v1;
      return saturation(v1, p[2]);  // (5.17), fig. 5.9
    }
    case kCtrlImcP: {  // imc.imc_p_step
      double F_1 = p[0], v_max = p[1], a_f = p[2], dt = p[3];
      double y_m = s[1];
      double e_imc = r - (y - y_m);
      double x_f = lag_step(s, 0, e_imc, a_f);  // C_0(s) (5.24)
      double u = saturation(F_1 * (x_f - y), v_max);  // P (5.21)
      // P_M: the same saturated P loop around 1/s, exact over Δt (ZOH)
      s[1] = y_m + dt * saturation(F_1 * (x_f - y_m), v_max);
      log[0] = x_f; log[1] = y_m; log[2] = e_imc;
      return u;
    }
    case kCtrlPiAw: {  // pi_aw.pi_aw_step
      double K_P = p[0], T_I = p[1], v_max = p[2], inv_T_t = p[3], dt = p[4];
      double e = r - y;
      double integral = s[0];
      double u_l = K_P * e + integral;
      double v = saturation(u_l, v_max);
      integrator_step(s, 0, K_P * e / T_I + (v - u_l) * inv_T_t, dt);  // fig. 13.9
      log[0] = e; log[1] = integral; log[2] = u_l;
      return v;
    }
    case kCtrlModeImc: {  // mode_imc.mode_imc_step
      int n2 = int(p[0]);
      double v_max = p[3], a_f = p[4], use_imc = p[5], e_max = p[6], c1_inv = p[7];
      int n = int(p[8]);
      size_t x0 = kHead + size_t(n2);        // Ad22
      size_t b0 = x0 + size_t(n2 * n2);      // Bd2
      size_t am = b0 + size_t(n2);           // Adm (n·n)
      size_t bm = am + size_t(n * n);        // Bdm (n)
      size_t cm = bm + size_t(n);            // Cm (n)
      double ref = r, y_m = 0.0, xf = 0.0;
      if (use_imc > 0.5) {
        for (int i = 0; i < n; ++i) y_m += p[cm + i] * s[n2 + 1 + i];
        double e = r - saturation(y - y_m, e_max);  // modified IMC: fig. 13.4
        xf = lag_step(s, size_t(n2), e, a_f);        // C_0 (2.18), (6.22)
        ref = xf;
      }
      double z1 = 0.0;
      // x_1 = y / C_1 (2.11)(6.14); ẑ_1 = x_1 + X x̂_2 (2.13)(6.16); v_l (6.13)(6.17)
      double v_l = loop_input(y * c1_inv, s, p, n2, ref, &z1);
      double v = saturation(v_l, v_max);
      ss_update(s, 0, n2, x0, b0, p, v);  // reduced observer (6.15), exact at Δt
      if (use_imc > 0.5) {
        size_t off = size_t(n2) + 1;
        double z1m = 0.0;
        double v_lm = loop_input(s[off], s + off + 1, p, n2, xf, &z1m);
        ss_update(s, off, n, am, bm, p, saturation(v_lm, v_max));  // P_M
      }
      log[0] = v_l; log[1] = z1; log[2] = xf; log[3] = y_m;
      return v;
    }
    case kCtrlStateFeedback: {  // state_feedback.state_feedback_step
      // observers (7.30)(7.31)(9.23), integrators (8.2)(16.27), IMC models (8.8)(16.25),
      // filters (16.26) and nested saturations (10.18)–(10.22): the states w of one
      // discrete linear system and n_s saturated signals, the rows sparse over z
      const int n_w = int(p[0]), n_y = int(p[1]), n_log = int(p[2]), n_s = int(p[6]);
      const int n_rows = n_s + n_w + n_log + 2;
      const size_t start = kSfHeader + size_t(n_s);
      const int nnz = int(p[start + size_t(n_rows)]);
      const size_t col = start + size_t(n_rows) + 1;  // entry i: column p[col + i]
      const size_t val = col + size_t(nnz);           // and value p[val + i]
      double z[kSfMaxZ];  // [w; y; r_f; s]: the new w is computed from the old one
      for (int i = 0; i < n_w; ++i) z[i] = s[1 + i];
      for (int j = 0; j < n_y; ++j) z[n_w + j] = ys[j];
      for (int j = 0; j <= n_s; ++j) z[n_w + n_y + j] = 0.0;  // r_f, s: not known yet
      double e = r;        // the lag's input (fig. 8.5: r_0 − (q − q_M))
      for (int i = int(p[start]); i < int(p[start + 1]); ++i)
        e += p[val + size_t(i)] * z[int(p[col + size_t(i)])];
      const double r_f = rate_limited_lag_step(s, 0, e, p[3], p[4]);  // figs. 7.5, 8.6
      z[n_w + n_y] = r_f;
      double u = 0.0;
      for (int k = 1; k < n_rows; ++k) {
        double acc = 0.0;
        for (int i = int(p[start + size_t(k)]); i < int(p[start + size_t(k) + 1]); ++i)
          acc += p[val + size_t(i)] * z[int(p[col + size_t(i)])];
        if (k <= n_s) {
          z[n_w + n_y + k] = saturation(acc, p[kSfHeader + size_t(k) - 1]);  // (5.18)
        } else if (k <= n_s + n_w) {
          s[k - n_s] = acc;  // w ← A w + B [y; r_f; s]
        } else if (k == n_s + n_w + 1) {
          u = saturation(acc, p[5]);  // (5.17)
        } else {
          log[k - n_s - n_w - 2] = acc;  // the scenario's logged signals
        }
      }
      return u;
    }
    default:
      return 0.0;
  }
}

}  // namespace cl
