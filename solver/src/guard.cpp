#include "sloshsph/guard.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace sloshsph {

template <int Dim>
void BlowUpGuard<Dim>::check(SimulationState<Dim>& state) const {
  const auto& f = state.fluid;
  const std::size_t n = f.size();
  double worst = 0.0, fastest2 = 0.0;
  bool bad = false;
#pragma omp parallel for schedule(static) reduction(max : worst, fastest2) reduction(|| : bad)
  for (std::size_t i = 0; i < n; ++i) {
    fastest2 = std::max(fastest2, f.velocity[i].squaredNorm());
    const double relative = f.density[i] / rho0 - 1.0;
    const double deviation = std::abs(relative);
    worst = std::max(worst, deviation);
    const bool finite =
        f.position[i].allFinite() && f.velocity[i].allFinite() && std::isfinite(f.density[i]);
    bad = bad || !finite || !inside(f.position[i]) || !density_within_bounds(relative);
  }
  state.step_compression = worst;
  state.step_speed = std::sqrt(fastest2);
  state.max_compression = std::max(state.max_compression, worst);
  state.max_speed = std::max(state.max_speed, state.step_speed);
  if (bad) throw_first_offender(state, false);
}

template <int Dim>
void BlowUpGuard<Dim>::check_positions(const SimulationState<Dim>& state) const {
  const auto& x = state.fluid.position;
  const std::size_t n = x.size();
  bool bad = false;
#pragma omp parallel for schedule(static) reduction(|| : bad)
  for (std::size_t i = 0; i < n; ++i) bad = bad || !x[i].allFinite() || !inside(x[i]);
  if (bad) throw_first_offender(state, true);
}

template <int Dim>
void BlowUpGuard<Dim>::throw_first_offender(const SimulationState<Dim>& state,
                                            bool positions_only) const {
  const auto& f = state.fluid;
  for (std::size_t i = 0; i < f.size(); ++i) {
    std::ostringstream s;
    s << "blow-up at step " << state.step << ", t = " << state.time << " s: fluid particle id "
      << f.id[i] << " ";
    std::string quantity = "non_finite";
    if (!f.position[i].allFinite()) {
      s << "has a non-finite position";
    } else if (!inside(f.position[i])) {
      s << "left the domain at position (" << f.position[i].transpose() << ")";
      quantity = "domain";
    } else if (positions_only) {
      continue;
    } else if (!f.velocity[i].allFinite()) {
      s << "has a non-finite velocity";
    } else if (!std::isfinite(f.density[i])) {
      s << "has a non-finite density";
    } else if (!density_within_bounds(f.density[i] / rho0 - 1.0)) {
      const double relative = f.density[i] / rho0 - 1.0;
      quantity = relative > 0 ? "compression" : "expansion";
      s << "has density " << f.density[i] << " kg/m^3, rho/rho0 - 1 = " << relative << ", past the "
        << quantity << " bound " << (relative > 0 ? max_density_deviation : max_density_deficit)
        << ", at (" << f.position[i].transpose() << ") moving at " << f.velocity[i].norm()
        << " m/s";
    } else {
      continue;
    }
    throw BlowUp(s.str(), quantity);
  }
}

template struct BlowUpGuard<2>;
template struct BlowUpGuard<3>;

}  // namespace sloshsph
