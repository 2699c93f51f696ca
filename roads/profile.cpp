#include "roads/profile.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace worldsmith::roads {

std::vector<double> road_profile(std::span<const double> ground, double spacing, double max_grade, double smoothing_m) {
  if (!(spacing > 0.0) || !(max_grade >= 0.0) || !(smoothing_m >= 0.0))
    throw std::invalid_argument("road_profile: spacing must be positive, grade and smoothing not negative");
  const auto n = std::ptrdiff_t(ground.size());
  const auto half = std::ptrdiff_t(std::floor(smoothing_m / spacing / 2.0));
  // Moving average by a running sum; the window shrinks symmetrically at the ends so they keep their height.
  std::vector<double> prefix(static_cast<std::size_t>(n) + 1, 0.0), z(static_cast<std::size_t>(n));
  for (std::ptrdiff_t i = 0; i < n; ++i) prefix[std::size_t(i + 1)] = prefix[std::size_t(i)] + ground[std::size_t(i)];
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const std::ptrdiff_t r = std::min({half, i, n - 1 - i});
    z[std::size_t(i)] = (prefix[std::size_t(i + r + 1)] - prefix[std::size_t(i - r)]) / double(2 * r + 1);
  }
  const double step = max_grade * spacing * (1.0 - 1e-12);  // a hair under, so rounding never makes a step steeper
  for (std::ptrdiff_t i = 1; i < n; ++i)
    z[std::size_t(i)] = std::clamp(z[std::size_t(i)], z[std::size_t(i - 1)] - step, z[std::size_t(i - 1)] + step);
  for (std::ptrdiff_t i = n - 2; i >= 0; --i)
    z[std::size_t(i)] = std::clamp(z[std::size_t(i)], z[std::size_t(i + 1)] - step, z[std::size_t(i + 1)] + step);
  return z;
}

}  // namespace worldsmith::roads
