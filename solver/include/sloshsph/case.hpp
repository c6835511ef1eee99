#pragma once
// A case file, validated and resolved: every parameter with its default filled in and every
// derived value (dx, h, c0, wall strength, particle counts) computed, ready to build a run.
#include <array>
#include <filesystem>
#include <functional>
#include <istream>
#include <memory>
#include <string>
#include <vector>

#include "sloshsph/body_force.hpp"
#include "sloshsph/config.hpp"
#include "sloshsph/geometry.hpp"
#include "sloshsph/geometry3d.hpp"
#include "sloshsph/integrator.hpp"
#include "sloshsph/model.hpp"
#include "sloshsph/periodic.hpp"
#include "sloshsph/scene.hpp"

namespace sloshsph {

struct PhaseSpec {
  std::string name;
  double duration = 0.0;
  // Tank acceleration along the span (x, positive outboard) and normal (y, positive up) axes.
  std::shared_ptr<const Signal> span;
  std::shared_ptr<const Signal> normal;
  // Chordwise (z, 3-D only; positive aft): null when the case gives none.
  std::shared_ptr<const Signal> chord;
  double peak_acceleration = 0.0;  // largest |tank acceleration| the signals reach (m/s^2)
  bool record = true;              // whether analyzers write this phase's histories
  double damping_time = 0.0;       // settling aid: velocity decay time constant (0: none)
  // Sound speed c0 of this phase (m/s); 0: the case's. A gust that slams the roof needs a c0
  // ten times its jet speed, a quiet settle only ten times its slow flows: settling at the
  // lower c0 takes far fewer steps. Pressure is continuous across the change.
  double sound_speed = 0.0;
  double expected_max_speed = 0.0;  // as given: sound_speed = factor x this (0: not given)
  // Later changes of c0 within the phase, at increasing phase times: a gust whose slams are
  // over can run its calm tail at a far lower c0 (and far fewer steps). Pressure is continuous
  // across each change, as across phases.
  struct SoundSpeedChange {
    double at = 0.0;  // phase time (s)
    double sound_speed = 0.0;
    double expected_max_speed = 0.0;  // as given (0: c0 given directly)
  };
  std::vector<SoundSpeedChange> sound_speed_changes;

  // The c0 in force at phase time t: a change applies from its time on.
  double sound_speed_at(double t) const;
  // The first change after phase time t, or the phase's end: where a step must land.
  double next_stop_after(double t) const;
};

// Whether phase time t has reached `mark` (the same tolerance for phase ends and c0 changes).
inline bool phase_time_reached(double t, double mark) {
  return t >= mark * (1.0 - 1e-12);
}

// A pressure probe: a named point where the fluid pressure is interpolated (probes.csv).
struct ProbeSpec {
  std::string name;
  Point2 position = Point2::Zero();
  double z = 0.0;  // 3-D cases: along the chord (the tank's width)
  template <int Dim>
  Vec<Dim> at() const {
    if constexpr (Dim == 2) {
      return position;
    } else {
      return Vec<3>(position.x(), position.y(), z);
    }
  }
};

// A water-height gauge: a named vertical line at x (and z in 3-D), read in gauges.csv.
struct GaugeSpec {
  std::string name;
  double x = 0.0, z = 0.0;
};

struct OutputSpec {
  double log_interval = 10.0;    // seconds of wall time between log lines when not a terminal
  double pressures_every = 0.0;  // 0: not written
  double cog_every = 0.0;
  double front_every = 0.0;
  double energy_every = 0.0;
  double extremes_every = 0.0;
  int profile_bins = 0;              // hydrostatic pressure profile at the end; 0: not written
  std::string analytic_compartment;  // e.g. "C01": full-compartment check; empty: none
  bool checkpoints = true;           // phase-end and on-interrupt checkpoints (run command)
  double checkpoint_every = 0.0;     // simulated seconds between periodic checkpoints; 0: none
  double probes_every = 0.0;         // seconds between probe samples
  std::vector<ProbeSpec> probes;     // empty: no probes
  double gauges_every = 0.0;         // seconds between gauge samples
  std::vector<GaugeSpec> gauges;     // empty: no water-height gauges
};

// How a quick validation run must end: finished, or stopped by the guard for a given quantity
// in a given phase, not before phase time `after` (a stress case that blows up as measured).
struct ExpectedOutcome {
  std::string guard_stop;  // empty: the run finishes; else a GuardQuantity name
  std::string phase;       // phase the guard stops it in
  double after = 0.0;      // earliest phase time of the stop (s)
  bool finishes() const { return guard_stop.empty(); }
};

// A published experiment a validation case is compared with (metric dam_break_experiment):
// its surge front and the first impact peak at one pressure probe, in the experiment's own
// scaling t* = t sqrt(g / H), X = (x - origin_x) / H, P* = p / (rho0 g H).
struct ExperimentSpec {
  std::string source;           // citation, and where the numbers were read
  double length_scale = 1.0;    // H (m)
  double origin_x = 0.0;        // x of the gate (m)
  std::vector<double> front_t;  // t* of the measured front positions
  std::vector<double> front_x;  // X at those times
  std::string impact_probe;     // an output.probes name
  double impact_median = 0.0;   // P* of the first peak, median over the repeats
  double impact_low = 0.0;      // and its band (e.g. 2.5 % and 97.5 % of the repeats)
  double impact_high = 0.0;
  std::vector<double> impact_window;  // t* interval searched for the first peak
};

// A published experiment's water-height histories (metric gauge_experiment, e.g. the MARIN dam
// break of Kleefsman et al. 2005): each named output.gauges gauge's measured height at times t,
// and optionally one probe's mean pressure over a window (the quasi-steady load after impact).
struct GaugeExperimentSpec {
  std::string source;         // citation, and where the numbers were read
  double length_scale = 1.0;  // heights' scale (m), e.g. the initial column height
  std::vector<double> t;      // s
  std::vector<std::pair<std::string, std::vector<double>>> heights;  // gauge name, m at t
  std::string mean_probe;  // an output.probes name; empty: no pressure compared
  std::vector<double> mean_window;
  double mean_pressure = 0.0;  // Pa, the experiment's mean over mean_window
};

// How `sloshsph validate` uses a case: which error metric against which analytic reference,
// at which resolutions, and the bound and outcome its quick (coarsest) run must meet.
struct ValidationSpec {
  std::string suite;                // "validation" or "stress"; empty: not a validation case
  std::string metric;               // see validation.hpp
  std::vector<double> resolutions;  // dx values, coarsest first
  double bound = 0.0;               // largest acceptable error at any resolution
  double min_order = 0.0;       // smallest acceptable observed order of the finest pair (0: none)
  double quick_duration = 0.0;  // quick runs stop each phase at this time (0: full length)
  ExpectedOutcome expect;       // of the quick run
  ExperimentSpec experiment;    // metric dam_break_experiment only
  GaugeExperimentSpec gauge_experiment;  // metric gauge_experiment only
  // A known physics failure: the measured error range at each resolution (empty: none). Its
  // runs must finish with the error inside the range; a fix or a worsening both fail.
  std::string known_failure;                          // why it fails, in words
  std::vector<std::array<double, 2>> failure_errors;  // per resolution, [low, high]
};

struct CaseSpec {
  std::string name;
  std::string description;
  int dimension = 2;
  std::string geometry_type;
  TankGeometry geometry;    // dimension 2
  TankGeometry3 geometry3;  // dimension 3 (geometry.type "wing_box")
  // 3-D: the front and rear spars' pressures are written too (pressures.csv), when asked.
  bool spar_pressures = false;
  FillSpec fill;
  double gravity = 9.81;
  double dihedral_deg = 0.0;
  Point2 gravity_vector = Point2(0.0, -9.81);
  double wall_spacing = 0.005;
  double fluid_height = 0.0;
  double expected_max_speed = 0.0;
  ModelParameters model;
  TimeStepControl time;
  double max_density_deviation = 0.10;
  double max_density_deficit = 0.30;
  double domain_margin = 0.0;
  std::vector<PhaseSpec> phases;
  OutputSpec output;
  ValidationSpec validation;
  Json resolved;  // the case as run: defaults and derived values filled in
};

// The tank geometry of a case of dimension Dim.
template <int Dim>
struct TankTraits;
template <>
struct TankTraits<2> {
  using Geometry = TankGeometry;
};
template <>
struct TankTraits<3> {
  using Geometry = TankGeometry3;
};
template <int Dim>
using TankGeometryOf = typename TankTraits<Dim>::Geometry;

template <int Dim>
const TankGeometryOf<Dim>& tank_geometry(const CaseSpec& spec) {
  if constexpr (Dim == 2) {
    return spec.geometry;
  } else {
    return spec.geometry3;
  }
}

// The case's compartment names, whatever its dimension.
inline const std::vector<std::string>& compartment_names(const CaseSpec& spec) {
  return spec.dimension == 3 ? spec.geometry3.compartment_names : spec.geometry.compartment_names;
}

// Gravity in the tank frame: the 2-D vector, in the x-y plane in 3-D (the dihedral tilts it
// about the chord axis).
template <int Dim>
Vec<Dim> gravity_of(const CaseSpec& spec) {
  Vec<Dim> g = Vec<Dim>::Zero();
  g[0] = spec.gravity_vector.x();
  g[1] = spec.gravity_vector.y();
  return g;
}

// A tank-acceleration table as read from its CSV (times increasing, values finite).
struct AccelerationTable {
  std::vector<double> t, span, normal;
};

// Reads the CSV of a phase's tank_acceleration.table; throws ConfigError at json_path naming
// `source` (the file) and the row at fault.
AccelerationTable parse_acceleration_table(std::istream& in, const std::string& source,
                                           const std::string& json_path);

// Hook for sections other libraries own (viz's output.frames etc.), called on the "output"
// node before unknown keys are rejected.
using OutputSectionHook = std::function<void(ConfigNode& output)>;

// For consumers that write no in-situ output (the benchmark, solver-only tests): accepts the
// output keys the visualisation layer owns (frames, vtu, plots) as given, unvalidated, so that
// the same case files serve them. The command line's run and sweep validate them instead.
OutputSectionHook pass_over_in_situ_output();

// The case's periodic axes: x for a channel, x and y for a periodic box, z for a wing box
// periodic along its chord, none otherwise.
template <int Dim = 2>
PeriodicBox<Dim> periodic_box(const CaseSpec& spec);
template <>
PeriodicBox<2> periodic_box<2>(const CaseSpec& spec);
template <>
PeriodicBox<3> periodic_box<3>(const CaseSpec& spec);

// Validates and resolves; throws ConfigError naming the JSON path of the first problem.
// case_dir resolves relative file names (acceleration tables).
CaseSpec parse_case(const Json& document, const std::filesystem::path& case_dir,
                    const OutputSectionHook& output_hook = {});

}  // namespace sloshsph
