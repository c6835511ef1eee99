#pragma once
// Error metrics of the validation cases against analytic references, and the stability
// figures of the stress cases, computed after a run from its state and output files.
#include <filesystem>
#include <string>
#include <vector>

#include "sloshsph/run.hpp"

namespace sloshsph {

struct ValidationOutcome {
  double error = 0.0;              // the metric's error norm (NaN if it could not be computed)
  std::string detail;              // what was compared, in words and numbers
  std::size_t particles_lost = 0;  // fluid particles outside the tank polygon
  double max_kinetic = 0.0;        // J per unit depth
  double energy_change = 0.0;      // change of kinetic + potential energy over the run (J)
};

// metric: hydrostatic_profile | full_compartment | sloshing_period | free_fall | still_water |
// stability (stress cases: error is the largest compression).
ValidationOutcome evaluate_validation(const std::string& metric, const Point2& initial_centroid,
                                      const TankRun& run, const std::filesystem::path& directory);

// Period of an oscillation from the mean-crossings of x(t) (linear interpolation); NaN when
// fewer than three crossings.
double oscillation_period(const std::vector<double>& t, const std::vector<double>& x);

// Lowest sloshing mode of a rectangular tank: omega^2 = g k tanh(k h), k = pi / L.
double sloshing_period_reference(double gravity, double length, double depth);

std::size_t particles_outside(const TankGeometry& geometry, const ParticleSet<2>& fluid);

Point2 centroid(const ParticleSet<2>& fluid);

}  // namespace sloshsph
