// fig5.14 closed loop in C++, the same work per sample as sims' generated kernel:
// plant output (velocity loop of fig. 4.11 with the drive dead zone) before and after the
// controller, sensor offset + noise + quantization, input/output disturbances, the IMC step
// (5.20)-(5.24) with the saturation (5.17), stores of X, Y, YM, U, UA, LOG, exact ZOH, the
// divergence check.
#include <cmath>
static inline double sat(double x, double a) { return x > a ? a : (x < -a ? -a : x); }
static inline double dz(double x, double d) { return x > d ? x - d : (x < -d ? x + d : 0.0); }
static inline double quantize(double x, double q) { return q <= 0.0 ? x : q * std::floor(x / q); }
static inline double loop_voltage(double v0, const double* p) {
  double k = p[0], d = p[1], Fv = p[2], Ka = p[3];
  double g = Fv * v0 / Ka;
  if (g > d) return (g + Fv * k * d) / (1.0 + Fv * k);
  if (g < -d) return (g - Fv * k * d) / (1.0 + Fv * k);
  return g;
}
static inline void plant_output(const double* x, const double* u, const double* p, double* y) {
  double volt = loop_voltage(u[0], p);
  y[0] = x[0];
  y[1] = p[0] * dz(volt, p[1]);
  y[2] = volt;
}
static inline void imc_step(double* s, const double* p, const double* y, const double* r,
                            double* u, double* log) {
  double F1 = p[0], vmax = p[1], af = p[2], dt = p[3];
  double ym = s[1];
  double e = r[0] - (y[0] - ym);
  double xf = af * s[0] + (1.0 - af) * e;
  s[0] = xf;
  u[0] = sat(F1 * (xf - y[0]), vmax);
  s[1] = ym + dt * sat(F1 * (xf - ym), vmax);
  log[0] = xf; log[1] = ym; log[2] = e;
}
extern "C" long fig514_loop(double* cs, const double* cp, double* x, const double* pp,
                            double Ad, double Bd, const double* ref, long n,
                            const double* d_in, const double* d_out, const double* noise,
                            const double* offset, const double* quant, double dt, double limit,
                            double* X, double* Y, double* YM, double* U, double* UA,
                            double* LOG) {
  double y[3] = {0, 0, 0}, ym[3] = {0, 0, 0}, u[1] = {0}, ua[1] = {0}, log[3] = {0, 0, 0};
  for (long k = 0; k < n; ++k) {
    plant_output(x, ua, pp, y);
    for (int j = 0; j < 3; ++j) {
      double yv = y[j] + d_out[3 * k + j];
      Y[3 * k + j] = yv;
      ym[j] = quantize(yv + offset[j] + noise[3 * k + j], quant[j]);
    }
    double r[1] = {ref[k]};
    imc_step(cs, cp, ym, r, u, log);
    ua[0] = u[0] + d_in[k];
    plant_output(x, ua, pp, y);
    for (int j = 0; j < 3; ++j) Y[3 * k + j] = y[j] + d_out[3 * k + j];
    X[k] = x[0];
    U[k] = u[0];
    UA[k] = ua[0];
    for (int j = 0; j < 3; ++j) YM[3 * k + j] = ym[j];
    for (int j = 0; j < 3; ++j) LOG[3 * k + j] = log[j];
    x[0] = Ad * x[0] + Bd * ua[0];
    if (!std::isfinite(x[0]) || std::fabs(x[0]) > limit) return k + 1;
  }
  return n;
}
