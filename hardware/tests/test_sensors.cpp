// Sensor conversions against the lecture's numbers (ex. 4.3, (12.2)).
#include <cmath>

#include "sensors.hpp"
#include "test_util.hpp"

void test_sensors() {
  using namespace cl::sensors;
  // ex. 4.3: 0.00171 mm per count (printed to 3 significant digits)
  CHECK(std::fabs(kMetersPerCount * 1e3 - 0.00171) < 0.000005);
  CHECK(std::fabs(cart_position_m(1000) - 1000 * kMetersPerCount) < 1e-15);
  CHECK(std::fabs(cart_position_m(-584) + 584 * kMetersPerCount) < 1e-15);
  // 12-bit full scale is 3.3 V
  CHECK(std::fabs(adc_volts(4095, 12) - 3.3) < 1e-12);
  CHECK(adc_volts(0, 12) == 0.0);
  // (12.2) at a few sensor values, against the polynomial written out
  for (double x : {0.3, 0.6, 0.9, 1.2}) {
    const double expected = 0.160 + 0.369 * x - 0.664 * x * x + 0.190 * x * x * x;
    CHECK(std::fabs(tank_level_m(500.0 * x) - expected) < 1e-12);
  }
  // the level decreases over the calibrated range (drained tank: x grows as y falls)
  CHECK(tank_level_m(500.0 * 0.7) > tank_level_m(500.0 * 1.0));
  CHECK(a0_10bit_from_12bit(4092) == 1023.0);
}
