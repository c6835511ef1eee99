#pragma once
// Tait equation of state, P = P0 ((rho / rho0)^gamma - 1) with gamma = 7, P0 = rho0 c0^2 / gamma.
#include <cmath>

namespace sloshsph {

struct TaitEos {
  double rho0;
  double c0;
  static constexpr double gamma = 7.0;

  double p0() const { return rho0 * c0 * c0 / gamma; }
  double pressure(double rho) const {
    const double r = rho / rho0;
    const double r2 = r * r;
    const double r3 = r2 * r;
    return p0() * (r3 * r3 * r - 1.0);  // gamma = 7 by multiplication, not pow()
  }
  double density(double pressure) const {
    return rho0 * std::pow(1.0 + pressure / p0(), 1.0 / gamma);
  }
};

}  // namespace sloshsph
