// Sensor conversions of the lecture's apparatus: raw readings -> the plant output y.
// Portable (no Arduino headers) so the host tests check them against sims.
#pragma once

namespace cl {
namespace sensors {

constexpr double kPi = 3.14159265358979323846;

// Cart encoder (exercise 4.3): 500 P/R in A/B quadrature = 2000 counts per motor turn,
// gear 1/50, tyre diameter 54.5 mm: pi * D / (2000 * 50) = 0.00171 mm per count.
constexpr double kEncoderCountsPerRev = 2000.0;
constexpr double kGearRatio = 50.0;
constexpr double kWheelDiameterM = 0.0545;
constexpr double kMetersPerCount = kPi * kWheelDiameterM / (kEncoderCountsPerRev * kGearRatio);

inline double cart_position_m(long counts) { return double(counts) * kMetersPerCount; }

// Pendulum angle encoder (ch. 7.3: "θ の計測の分解能は 0.00677 rad = 0.388°"), θ = 0 upright
// at power-up (the pendulum is held upright when the board starts).
constexpr double kPendulumRadPerCount = 0.00677;
inline double pendulum_angle_rad(long counts) { return double(counts) * kPendulumRadPerCount; }

// Arduino Due ADC: `bits`-bit reading over the 3.3 V reference (RC circuit, ch. 1-3).
inline double adc_volts(long count, int bits) {
  return double(count) * 3.3 / double((1L << bits) - 1);
}

// Water-level sensor (ch. 12): x = A0/500 where A0 is the 10-bit reading (the text
// multiplies A0 by 3.3/1024 to get volts), level y [m] by the fitted cubic (12.2).
inline double tank_level_m(double a0_10bit) {
  const double x = a0_10bit / 500.0;
  return 0.160 + x * (0.369 + x * (-0.664 + x * 0.190));  // (12.2), Horner form
}

// A 12-bit reading (the sketch's resolution) as the text's 10-bit A0.
inline double a0_10bit_from_12bit(long count12) { return double(count12) / 4.0; }

}  // namespace sensors
}  // namespace cl
