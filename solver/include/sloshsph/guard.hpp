#pragma once
// Blow-up guard: stops a run that has gone unphysical, naming where and what.
#include <stdexcept>
#include <string>

#include "sloshsph/state.hpp"

namespace sloshsph {

class BlowUp : public std::runtime_error {
 public:
  explicit BlowUp(const std::string& what) : std::runtime_error(what) {}
};

template <int Dim>
struct BlowUpGuard {
  double rho0 = 1000.0;
  double max_density_deviation = 0.10;  // rho/rho0 - 1 above this stops the run
  // Spray thrown off a slam keeps the density it had as it left (continuity), below rho0; only
  // a deficit far past any compression the case can produce means trouble.
  double max_density_deficit = 0.30;  // 1 - rho/rho0 above this stops the run
  bool density_within_bounds(double relative) const {
    return relative <= max_density_deviation && -relative <= max_density_deficit;
  }
  Vec<Dim> domain_lower = Vec<Dim>::Constant(-1e30);
  Vec<Dim> domain_upper = Vec<Dim>::Constant(1e30);

  // Throws BlowUp; also updates state.max_compression.
  void check(SimulationState<Dim>& state) const;
};

extern template struct BlowUpGuard<2>;
extern template struct BlowUpGuard<3>;

}  // namespace sloshsph
