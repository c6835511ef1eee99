#pragma once
// Blow-up guard: stops a run that has gone unphysical, naming where and what.
#include <array>
#include <stdexcept>
#include <string>
#include <utility>

#include "sloshsph/state.hpp"

namespace sloshsph {

// What the guard stopped a run for, by name as case files give it (validation.expect).
inline constexpr std::array<const char*, 4> guard_quantities = {"non_finite", "domain",
                                                                "compression", "expansion"};

class BlowUp : public std::runtime_error {
 public:
  explicit BlowUp(const std::string& what, std::string quantity = {})
      : std::runtime_error(what), quantity_(std::move(quantity)) {}
  // One of guard_quantities (empty if not from the guard).
  const std::string& quantity() const { return quantity_; }

 private:
  std::string quantity_;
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
  // Positions only (finite, inside the domain): what the cell lists need, checked before they
  // are built, so that a particle flung far or a NaN position is a named blow-up, never a grid
  // of gigabytes over the particles' bounding box.
  void check_positions(const SimulationState<Dim>& state) const;

 private:
  bool inside(const Vec<Dim>& x) const {
    return (x.array() >= domain_lower.array()).all() && (x.array() <= domain_upper.array()).all();
  }
  // The first offender in particle order (a reproducible message); returns if there is none.
  void throw_first_offender(const SimulationState<Dim>& state, bool positions_only) const;
};

extern template struct BlowUpGuard<2>;
extern template struct BlowUpGuard<3>;

}  // namespace sloshsph
