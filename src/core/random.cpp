// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/random.hpp"

#include <cmath>

namespace primrecon {

double standard_normal(Rng& rng) {
  // Box-Muller with our own uniform draws, so that values are identical on every platform.
  double u1 = uniform01(rng);
  while (u1 <= 0.0) u1 = uniform01(rng);
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace primrecon
