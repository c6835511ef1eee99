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

// metric: hydrostatic_profile | full_compartment | sloshing_period | sloshing_damping |
// free_fall | poiseuille |
// taylor_green | still_water | dam_break_experiment | gauge_experiment | stability (stress cases:
// error is the largest compression).
ValidationOutcome evaluate_validation(const std::string& metric, const Point2& initial_centroid,
                                      const TankRun& run, const std::filesystem::path& directory);
// 3-D: hydrostatic_profile, full_compartment, gauge_experiment and stability (the case reader
// refuses the others in a 3-D case).
ValidationOutcome evaluate_validation(const std::string& metric, const TankRun3& run,
                                      const std::filesystem::path& directory);

// The 2-D/3-D consistency case (metric two_d_consistency): the 3-D case document of a
// chord-periodic wing box with extruded rib openings, as the 2-D wing-tank section it
// extrudes (same phases, scheme and outputs; no validation section).
Json two_d_section_of(const Json& three_d_case);
// The 3-D run's 25 ms peak skin pressures against the 2-D run's: the largest relative
// difference over the skins whose 2-D peak is a pressure (not a suction) of at least 2 % of the
// largest 2-D peak.
ValidationOutcome compare_peak_loads(const Json& summary_3d, const Json& summary_2d);

// A run against a published dam-break experiment (ExperimentSpec's scaling).
struct ExperimentComparison {
  double front_error = 0.0;  // largest |X_run - X_exp| over the measured times, over X at the last
  std::size_t front_points = 0;  // measured times inside the run
  double peak = 0.0;             // the probe's largest P* in the window
  double peak_time = 0.0;        // its t*
  double peak_error = 0.0;       // |peak - median| / median
  bool peak_in_band = false;
};
// t, front_x: the run's front.csv; t, probe: its probes.csv column (seconds, m, Pa).
ExperimentComparison compare_with_experiment(const ExperimentSpec& experiment, double rho0,
                                             double gravity, const std::vector<double>& front_t,
                                             const std::vector<double>& front_x,
                                             const std::vector<double>& probe_t,
                                             const std::vector<double>& probe_p);

// A run's water heights against a published experiment's (GaugeExperimentSpec).
struct GaugeComparison {
  std::vector<std::pair<std::string, double>> rms;  // per gauge: RMS(h_run - h_exp) / length
  std::size_t times = 0;                            // measured times inside the run
  double run_mean = 0.0;                            // the probe's mean pressure (Pa)
  double mean_error = 0.0;                          // |run_mean - mean| / mean (0: none asked)
  double error = 0.0;                               // the worst of the above
};
// gauges: the run's gauges.csv columns by name (t first); probe: t and the mean probe's column.
// The run's heights are interpolated linearly to the measured times.
GaugeComparison compare_gauges(const GaugeExperimentSpec& experiment,
                               const std::vector<double>& run_t,
                               const std::vector<std::vector<double>>& run_heights,
                               const std::vector<double>& probe_t,
                               const std::vector<double>& probe_p);

// Period of an oscillation from the mean-crossings of x(t) (linear interpolation); NaN when
// fewer than three crossings.
double oscillation_period(const std::vector<double>& t, const std::vector<double>& x);

// Least-squares fit of x(t) = mean + e^(-gamma s) (a cos(omega s) + b sin(omega s)),
// s = t - t_start, over the samples at t >= t_start: omega and gamma by a pattern search on
// the residual, the three linear coefficients solved exactly at each trial. Start: omega from
// the mean-crossing period, gamma 0. NaN fields when there are too few samples or crossings.
struct DampedOscillation {
  double period = 0.0;     // 2 pi / omega
  double rate = 0.0;       // gamma, 1/s (amplitude e^(-gamma t))
  double amplitude = 0.0;  // sqrt(a^2 + b^2) at t_start
  double rms = 0.0;        // residual
};
DampedOscillation fit_damped_oscillation(const std::vector<double>& t, const std::vector<double>& x,
                                         double t_start);

// Order of accuracy from the errors e1, e2 against an exact reference at spacings h1 > h2:
// ln(e1 / e2) / ln(h1 / h2); NaN unless both errors are positive.
double order_from_errors(double e1, double e2, double h1, double h2);

// Observed order p of f(h) = f0 + C h^p from three solutions f1, f2, f3 at spacings
// h1 > h2 > h3, with no exact answer (Richardson): the root of
//   (f1 - f2) / (f2 - f3) = (h1^p - h2^p) / (h2^p - h3^p),
// which for a constant ratio r = h1 / h2 = h2 / h3 is p = ln((f1 - f2) / (f2 - f3)) / ln r. The
// right side rises strictly with p from 0 to infinity, so any other ratios have one root too.
// NaN when the sequence is not monotone (f1 - f2 and f2 - f3 of opposite sign, or either zero)
// or the spacings do not decrease.
double observed_order(double f1, double f2, double f3, double h1, double h2, double h3);

// The largest |value| over time of each column but t of a history (pressures.csv: the skins'
// mean pressures per sampling window) and the time of that row; none when it has no rows.
struct ColumnPeak {
  std::string name;
  double peak = 0.0;  // |value|
  double time = 0.0;
};
std::vector<ColumnPeak> column_peaks(const std::filesystem::path& csv);

// Lowest sloshing mode of a rectangular tank: omega^2 = g k tanh(k h), k = pi / L.
// One run of a validation case, for choosing a scheme per goal (metric).
struct SchemeResult {
  std::string metric, name;
  double error = 0.0, wall_seconds = 0.0;
};
// Per metric (in first-seen order), the case most accurate for a given run time: the budget is
// the median over the metric's cases of their longest run's wall time, and the case whose best
// error among its runs within the budget is smallest wins (with its error and wall time).
// Runs with a non-finite error are left out.
std::vector<SchemeResult> best_per_metric(const std::vector<SchemeResult>& results);

// Period of the lowest sloshing mode of a tank `length` wide filled to `depth`, from linear
// theory: omega^2 = g m tanh(m depth) with m^2 = k^2 - omega^2 / c0^2, k = pi / length (the
// compressible fluid's potential obeys phi_tt = c0^2 lap phi; the stratification term
// g phi_z / c0^2 changes omega by (g / (2 c0^2 m))^2, under 1e-4, and is left out). Sound
// speed 0: incompressible, omega^2 = g k tanh(k depth). At c0 = 15 m/s, depth 0.5 m and length
// 1 m the compressible period is 0.41 % longer.
double sloshing_period_reference(double gravity, double length, double depth,
                                 double sound_speed = 0.0);

// Start-up Poiseuille flow between no-slip plates y = 0 and y = d, from rest under a body force
// F along the plates (Morris, Fox & Zhu 1997):
//   u(y, t) = F / (2 nu) y (d - y)
//             - sum_n 4 F d^2 / (nu pi^3 (2n+1)^3) sin((2n+1) pi y / d) exp(-(2n+1)^2 pi^2 nu t /
//             d^2)
// The series is summed until its terms no longer change the sum.
double poiseuille_velocity(double y, double t, double force, double nu, double d);

struct PoiseuilleBin {
  double y = 0.0;          // mean height of the bin's particles
  double velocity = 0.0;   // mean SPH velocity along the plates
  double reference = 0.0;  // mean of the analytic velocity at the particles' heights
  std::size_t count = 0;
};
// Fluid binned across the channel [y0, y0 + d] (bins of equal height), each bin's mean velocity
// along x against the analytic start-up profile at time t.
std::vector<PoiseuilleBin> poiseuille_profile(const ParticleSet<2>& fluid, double y0, double d,
                                              int bins, double t, double force, double nu);
// Relative L2 error of the binned velocities: sqrt(sum (u - u_ref)^2 / sum u_ref^2).
double poiseuille_error(const std::vector<PoiseuilleBin>& bins);

// Taylor & Green (1937) vortex of side L (scene.hpp, TaylorGreenField): its kinetic energy decays
// as E(t) = E0 exp(-rate t), rate = 16 pi^2 nu / L^2.
double taylor_green_decay_rate(double nu, double length);

struct TaylorGreenDecay {
  // max_i |E_i / E_0 - exp(-rate (t_i - t_0))| / (1 - exp(-rate (t_n - t_0))): the largest error
  // of the energy ratio as a fraction of the energy the vortex loses over the history (for a
  // small loss, about the relative error of the decay rate). Sample 0 is the reference.
  double error = 0.0;
  double rms = 0.0;          // the same, root mean square over the samples after the first
  double fitted_rate = 0.0;  // least-squares slope of -ln E against t
};
// From a kinetic-energy history (at least two samples, times increasing, energies positive);
// NaN figures otherwise.
TaylorGreenDecay taylor_green_decay(const std::vector<double>& t,
                                    const std::vector<double>& kinetic, double rate);

template <int Dim>
std::size_t particles_outside(const TankGeometryOf<Dim>& geometry, const ParticleSet<Dim>& fluid);

Point2 centroid(const ParticleSet<2>& fluid);

}  // namespace sloshsph
