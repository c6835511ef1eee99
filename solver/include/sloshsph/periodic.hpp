#pragma once
// Periodic axes of the domain. A small value type: per axis whether it is periodic, and the
// period [lower, lower + length). Positions on periodic axes are kept wrapped into the period
// (the integrator's drift wraps them), so two particles are less than one length apart on
// every periodic axis, and the minimum image is a single compare-and-shift per axis.
//
// With no periodic axis the box is inert: displacement() is xa - xb and wrap() is the identity.
// Hot loops branch once on any() and take the plain difference (pair_vector<false>).
#include <array>
#include <cmath>

#include "sloshsph/types.hpp"

namespace sloshsph {

template <int Dim>
struct PeriodicBox {
  using VecD = Vec<Dim>;

  std::array<bool, Dim> periodic{};  // all false: no periodic axis
  VecD lower = VecD::Zero();
  VecD length = VecD::Ones();

  // A box periodic along the given axis with period [lower, lower + length).
  static PeriodicBox along(int axis, double lower, double length) {
    PeriodicBox box;
    box.periodic[static_cast<std::size_t>(axis)] = true;
    box.lower[axis] = lower;
    box.length[axis] = length;
    return box;
  }

  bool any() const {
    for (const bool p : periodic) {
      if (p) return true;
    }
    return false;
  }
  bool is_periodic(int axis) const { return periodic[static_cast<std::size_t>(axis)]; }

  // Minimum image of xa - xb. Exact for wrapped positions (|xa - xb| < length per axis); for
  // others it still shifts by at most one length.
  VecD displacement(const VecD& xa, const VecD& xb) const {
    VecD r = xa - xb;
    for (int d = 0; d < Dim; ++d) {
      if (!periodic[static_cast<std::size_t>(d)]) continue;
      const double half = 0.5 * length[d];
      if (r[d] > half) {
        r[d] -= length[d];
      } else if (r[d] < -half) {
        r[d] += length[d];
      }
    }
    return r;
  }

  // x moved into [lower, lower + length) on every periodic axis (by whole periods).
  VecD wrap(const VecD& x) const {
    VecD y = x;
    for (int d = 0; d < Dim; ++d) {
      if (!periodic[static_cast<std::size_t>(d)]) continue;
      const double upper = lower[d] + length[d];
      if (y[d] >= lower[d] && y[d] < upper) continue;
      if (!std::isfinite(y[d])) continue;  // left to the blow-up guard
      y[d] -= length[d] * std::floor((y[d] - lower[d]) / length[d]);
      // Round-off can land a hair below lower or on upper.
      if (y[d] < lower[d]) y[d] += length[d];
      if (y[d] >= upper) y[d] = lower[d];
    }
    return y;
  }
};

// The pair vector a loop compiled for one case: the minimum image when Periodic, else the
// plain difference (no cost).
template <bool Periodic, int Dim>
inline Vec<Dim> pair_vector(const PeriodicBox<Dim>& box, const Vec<Dim>& xa, const Vec<Dim>& xb) {
  if constexpr (Periodic) {
    return box.displacement(xa, xb);
  } else {
    (void)box;
    return xa - xb;
  }
}

}  // namespace sloshsph
