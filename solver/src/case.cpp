#include "sloshsph/case.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>
#include <type_traits>

#include "sloshsph/guard.hpp"

namespace sloshsph {
namespace {

constexpr double kStandardGravity = 9.80665;

struct SignalWithPeak {
  std::shared_ptr<const Signal> signal;
  double peak = 0.0;
};

SignalWithPeak parse_signal(ConfigNode node) {
  const std::string type = node.choice("type", "none", {"none", "decaying_sine", "sine", "step"});
  SignalWithPeak out;
  if (type == "none") {
    out.signal = std::make_shared<ZeroSignal>();
  } else if (type == "decaying_sine" || type == "sine") {
    const double amplitude = node.required_number("amplitude_g") * kStandardGravity;
    const double frequency = node.required_number("frequency", Range::positive());
    const double decay = type == "sine" ? std::numeric_limits<double>::infinity()
                                        : node.number("decay_time", 1.0, Range::positive());
    const double phase = node.number("phase", 0.0);
    const bool squared = node.boolean("squared", false);
    out.signal =
        std::make_shared<DecayingSinusoid>(amplitude, frequency, decay, phase, squared ? 2 : 1);
    out.peak = std::abs(amplitude);
  } else {
    const double amplitude = node.required_number("amplitude_g") * kStandardGravity;
    const double start = node.number("start", 0.0, Range::non_negative());
    const double ramp = node.number("ramp", 0.0, Range::non_negative());
    out.signal = std::make_shared<StepSignal>(amplitude, start, ramp);
    out.peak = std::abs(amplitude);
  }
  node.finish();
  return out;
}

// The comma-separated fields of a CSV line, spaces around each trimmed.
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    std::string field = line.substr(start, comma == std::string::npos ? comma : comma - start);
    const auto first = field.find_first_not_of(" \t\r"), last = field.find_last_not_of(" \t\r");
    fields.push_back(first == std::string::npos ? "" : field.substr(first, last - first + 1));
    if (comma == std::string::npos) return fields;
    start = comma + 1;
  }
}

}  // namespace

// CSV whose header names the columns t, a_span and a_normal (m/s^2), in any order, and nothing
// else: a file with other or swapped names is refused, not read in the wrong order.
AccelerationTable parse_acceleration_table(std::istream& in, const std::string& source,
                                           const std::string& json_path) {
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = csv_fields(line);
  const std::array<std::string, 3> names = {"t", "a_span", "a_normal"};
  std::array<std::size_t, 3> column{};
  for (std::size_t k = 0; k < names.size(); ++k) {
    const auto found = std::find(header.begin(), header.end(), names[k]);
    column[k] = static_cast<std::size_t>(found - header.begin());
    if (found == header.end() || std::count(header.begin(), header.end(), names[k]) != 1 ||
        header.size() != names.size()) {
      throw ConfigError(json_path, source +
                                       ": the header must name the columns t, a_span and a_normal "
                                       "(m/s^2), got \"" +
                                       line + "\"");
    }
  }
  AccelerationTable table;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> fields = csv_fields(line);
    std::array<double, 3> value{};
    bool ok = fields.size() == names.size();
    for (std::size_t k = 0; ok && k < names.size(); ++k) {
      const std::string& text = fields[column[k]];
      char* end = nullptr;
      value[k] = std::strtod(text.c_str(), &end);
      ok = !text.empty() && end == text.c_str() + text.size() && std::isfinite(value[k]);
    }
    if (!ok) {
      throw ConfigError(json_path, source + " row " + std::to_string(row) +
                                       ": expected three finite numbers, got \"" + line + "\"");
    }
    if (!table.t.empty() && value[0] <= table.t.back()) {
      throw ConfigError(json_path,
                        source + " row " + std::to_string(row) + ": times must increase");
    }
    table.t.push_back(value[0]), table.span.push_back(value[1]), table.normal.push_back(value[2]);
  }
  if (table.t.empty()) throw ConfigError(json_path, source + " has no rows");
  return table;
}

namespace {

// Linearly interpolated between rows.
void read_acceleration_table(const std::filesystem::path& file, const std::string& json_path,
                             PhaseSpec& phase) {
  std::ifstream in(file);
  if (!in) throw ConfigError(json_path, "cannot open acceleration table " + file.string());
  AccelerationTable table = parse_acceleration_table(in, file.string(), json_path);
  double peak = 0.0;
  for (std::size_t i = 0; i < table.t.size(); ++i) {
    peak = std::max(peak, std::hypot(table.span[i], table.normal[i]));
  }
  phase.span = std::make_shared<TableSignal>(table.t, std::move(table.span));
  phase.normal = std::make_shared<TableSignal>(std::move(table.t), std::move(table.normal));
  phase.peak_acceleration = peak;
}

PhaseSpec parse_phase(ConfigNode node, const std::filesystem::path& case_dir, int dimension) {
  PhaseSpec phase;
  phase.name = node.required_text("name");
  phase.duration = node.required_number("duration", Range::positive());
  phase.record = node.boolean("record", phase.name != "settle");
  phase.damping_time = node.number("damping_time", 0.0, Range::non_negative());
  if (node.has("sound_speed")) {
    // Resolved into phase.sound_speed once the case's sound-speed factor is known.
    ConfigNode sound = node.child("sound_speed");
    if (sound.has("c0") == sound.has("expected_max_speed")) {
      throw ConfigError(sound.path(), "give either c0 or expected_max_speed");
    }
    if (sound.has("c0")) phase.sound_speed = sound.number("c0", 0.0, Range::positive());
    if (sound.has("expected_max_speed")) {
      phase.expected_max_speed = sound.number("expected_max_speed", 0.0, Range::positive());
    }
    if (sound.has("changes")) {
      for (ConfigNode change : sound.children("changes")) {
        PhaseSpec::SoundSpeedChange c;
        c.at = change.required_number("at", Range::positive());
        const double earliest =
            phase.sound_speed_changes.empty() ? 0.0 : phase.sound_speed_changes.back().at;
        // One at or past the phase's end never happens: a shortened run keeps the case valid.
        if (c.at <= earliest) {
          throw ConfigError(change.path() + "/at",
                            "changes of c0 must come in order of time, each after " +
                                std::to_string(earliest) + " s");
        }
        if (change.has("c0") == change.has("expected_max_speed")) {
          throw ConfigError(change.path(), "give either c0 or expected_max_speed");
        }
        if (change.has("c0")) c.sound_speed = change.number("c0", 0.0, Range::positive());
        if (change.has("expected_max_speed")) {
          c.expected_max_speed = change.number("expected_max_speed", 0.0, Range::positive());
        }
        change.finish();
        phase.sound_speed_changes.push_back(c);
      }
    }
    sound.finish();
  }
  ConfigNode motion = node.child("tank_acceleration");
  if (motion.has("table")) {
    const std::string table = motion.text("table", "");
    read_acceleration_table(case_dir / table, motion.path() + "/table", phase);
  } else {
    const SignalWithPeak span = parse_signal(motion.child("span"));
    const SignalWithPeak normal = parse_signal(motion.child("normal"));
    phase.span = span.signal;
    phase.normal = normal.signal;
    phase.peak_acceleration = span.peak + normal.peak;
    if (motion.has("chord")) {
      if (dimension != 3)
        throw ConfigError(motion.path() + "/chord", "a chordwise acceleration needs dimension 3");
      const SignalWithPeak chord = parse_signal(motion.child("chord"));
      phase.chord = chord.signal;
      phase.peak_acceleration += chord.peak;
    }
  }
  motion.finish();
  node.finish();
  return phase;
}

}  // namespace

double PhaseSpec::sound_speed_at(double t) const {
  double c0 = sound_speed;
  for (const auto& change : sound_speed_changes) {
    if (phase_time_reached(t, change.at)) c0 = change.sound_speed;
  }
  return c0;
}

double PhaseSpec::next_stop_after(double t) const {
  for (const auto& change : sound_speed_changes) {
    if (!phase_time_reached(t, change.at) && change.at < duration) return change.at;
  }
  return duration;
}

namespace {

// geometry of a 3-D case: the wing box (geometry3d.hpp), every dimension a key with the
// 2-D wing tank's value where one applies.
// The 3-D `box`: a rectangular tank with solid blocks standing in it (the MARIN dam break).
TankGeometry3 parse_box_tank(ConfigNode node) {
  const double length = node.required_number("length", Range::positive());
  const double height = node.required_number("height", Range::positive());
  const double width = node.required_number("width", Range::positive());
  std::vector<SolidBlock> obstacles;
  if (node.has("obstacles")) {
    for (ConfigNode block : node.children("obstacles")) {
      const auto lower = block.required_numbers("lower", 3);
      const auto upper = block.required_numbers("upper", 3);
      SolidBlock o{Point3(lower[0], lower[1], lower[2]), Point3(upper[0], upper[1], upper[2])};
      if (!(o.upper.array() > o.lower.array()).all())
        throw ConfigError(block.path() + "/upper",
                          "expected upper > lower in all three coordinates");
      if ((o.lower.array() < 0.0).any() || o.upper.x() > length || o.upper.y() > height ||
          o.upper.z() > width)
        throw ConfigError(block.path(), "an obstacle must lie inside the tank");
      block.finish();
      obstacles.push_back(o);
    }
  }
  TankGeometry3 g = make_box_tank(length, height, width, std::move(obstacles));
  node.derived("volume", g.volume());
  node.finish();
  return g;
}

TankGeometry3 parse_wing_box(ConfigNode node, std::string& type, bool& spar_pressures) {
  type = node.choice("type", "wing_box", {"wing_box", "box"});
  if (type == "box") return parse_box_tank(node);
  WingBoxSpec box;
  box.span = node.number("span", box.span, Range::positive());
  box.root_height = node.number("root_height", box.root_height, Range::positive());
  box.tip_height = node.number("tip_height", box.tip_height, Range::positive());
  box.root_chord = node.number("root_chord", box.root_chord, Range::positive());
  box.tip_chord = node.number("tip_chord", box.tip_chord, Range::positive());
  box.rib_count = static_cast<int>(node.integer("rib_count", box.rib_count, Range::closed(0, 50)));
  box.slot_fraction = node.number("slot_fraction", box.slot_fraction, Range::closed(0.04, 0.08));
  box.slot_pitch = node.number("slot_pitch", box.slot_pitch, Range::positive());
  box.slot_width =
      node.number("slot_width", box.slot_width, Range{0.0, box.slot_pitch, false, false});
  box.ribs_with_holes = static_cast<int>(
      node.integer("ribs_with_holes", box.ribs_with_holes, Range::closed(0, box.rib_count)));
  box.holes_per_rib =
      static_cast<int>(node.integer("holes_per_rib", box.holes_per_rib, Range::closed(0, 20)));
  box.hole_height_fraction =
      node.number("hole_height_fraction", box.hole_height_fraction, Range::closed(0.0, 0.8));
  box.hole_width = node.number("hole_width", box.hole_width, Range::non_negative());
  box.periodic_chord = node.boolean("periodic_chord", false);
  box.extruded_openings = node.choice("rib_openings", "slots", {"slots", "extruded"}) == "extruded";
  if (box.periodic_chord && box.root_chord != box.tip_chord) {
    throw ConfigError(node.path() + "/tip_chord",
                      "a wing box periodic along its chord needs tip_chord = root_chord");
  }
  spar_pressures = node.boolean("spar_pressures", false);
  if (spar_pressures && box.periodic_chord)
    throw ConfigError(node.path() + "/spar_pressures",
                      "a box periodic along its chord has no spars");
  if (box.periodic_chord) node.derived("periodic_axis", "z");
  TankGeometry3 g;
  try {
    g = make_wing_box(box);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(node.path(), e.what());
  }
  node.derived("volume", g.volume());
  node.finish();
  return g;
}

TankGeometry parse_geometry(ConfigNode node, std::string& type) {
  type = node.choice("type", "box", {"box", "wing_tank", "channel", "periodic_box"});
  TankGeometry g;
  if (type == "periodic_box") {
    g = make_periodic_box(node.required_number("length", Range::positive()));
    node.derived("periodic_axis", "x and y");
  } else if (type == "channel") {
    ChannelSpec spec;
    spec.length = node.required_number("length", Range::positive());
    spec.height = node.required_number("height", Range::positive());
    g = make_channel(spec);
    node.derived("periodic_axis", "x");
  } else if (type == "box") {
    BoxTankSpec spec;
    spec.width = node.required_number("width", Range::positive());
    spec.height = node.required_number("height", Range::positive());
    g = make_box_tank(spec);
  } else {
    WingTankSpec spec;
    spec.length = node.number("length", spec.length, Range::positive());
    spec.root_height = node.number("root_height", spec.root_height, Range::positive());
    spec.tip_height = node.number("tip_height", spec.tip_height, Range::positive());
    spec.rib_count =
        static_cast<int>(node.integer("rib_count", spec.rib_count, Range::closed(0, 50)));
    spec.default_gap = node.number("gap_fraction", spec.default_gap, Range::closed(0.04, 0.08));
    spec.gap_fractions = node.numbers("rib_gap_fractions", {}, 0, Range::closed(0.04, 0.08));
    if (!spec.gap_fractions.empty() &&
        static_cast<int>(spec.gap_fractions.size()) != spec.rib_count) {
      throw ConfigError(
          node.path() + "/rib_gap_fractions",
          "expected one gap fraction per rib (" + std::to_string(spec.rib_count) + ")");
    }
    spec.ribs_with_holes = static_cast<int>(
        node.integer("ribs_with_holes", spec.ribs_with_holes, Range::closed(0, spec.rib_count)));
    spec.hole_fraction = node.number("hole_fraction", spec.hole_fraction, Range::closed(0.0, 0.5));
    g = make_wing_tank(spec);
  }
  node.finish();
  return g;
}

// validation.experiment, for the metric dam_break_experiment.
ExperimentSpec parse_experiment(ConfigNode& validation, const CaseSpec& spec) {
  ConfigNode node = validation.child("experiment");
  ExperimentSpec e;
  e.source = node.required_text("source");
  e.length_scale = node.required_number("length_scale", Range::positive());
  e.origin_x = node.number("origin_x", 0.0, Range::any());
  {
    ConfigNode front = node.child("front");
    e.front_t = front.required_numbers("t_star", 0, Range::non_negative());
    e.front_x = front.required_numbers("x_star", e.front_t.size(), Range::any());
    if (e.front_t.empty())
      throw ConfigError(front.path() + "/t_star", "expected at least one time");
    for (std::size_t k = 1; k < e.front_t.size(); ++k) {
      if (e.front_t[k] <= e.front_t[k - 1])
        throw ConfigError(front.path() + "/t_star", "expected increasing times");
    }
    front.finish();
  }
  {
    ConfigNode impact = node.child("impact");
    e.impact_probe = impact.required_text("probe");
    bool found = false;
    for (const auto& p : spec.output.probes) found = found || p.name == e.impact_probe;
    if (!found)
      throw ConfigError(impact.path() + "/probe",
                        "no output.probes point is named \"" + e.impact_probe + "\"");
    e.impact_median = impact.required_number("median", Range::positive());
    const auto band = impact.required_numbers("band", 2, Range::positive());
    e.impact_low = band[0];
    e.impact_high = band[1];
    if (!(e.impact_low <= e.impact_median && e.impact_median <= e.impact_high))
      throw ConfigError(impact.path() + "/band", "expected [low, high] around the median");
    e.impact_window = impact.required_numbers("window_t_star", 2, Range::non_negative());
    if (e.impact_window[1] <= e.impact_window[0])
      throw ConfigError(impact.path() + "/window_t_star", "expected [start, end], start < end");
    impact.finish();
  }
  node.finish();
  return e;
}

// validation.experiment, for the metric gauge_experiment.
GaugeExperimentSpec parse_gauge_experiment(ConfigNode& validation, const CaseSpec& spec) {
  ConfigNode node = validation.child("experiment");
  GaugeExperimentSpec e;
  e.source = node.required_text("source");
  e.length_scale = node.required_number("length_scale", Range::positive());
  e.t = node.required_numbers("t", 0, Range::non_negative());
  if (e.t.empty()) throw ConfigError(node.path() + "/t", "expected at least one time");
  for (std::size_t k = 1; k < e.t.size(); ++k) {
    if (e.t[k] <= e.t[k - 1]) throw ConfigError(node.path() + "/t", "expected increasing times");
  }
  for (ConfigNode gauge : node.children("gauges")) {
    const std::string name = gauge.required_text("name");
    bool found = false;
    for (const auto& g : spec.output.gauges) found = found || g.name == name;
    if (!found)
      throw ConfigError(gauge.path() + "/name", "no output.gauges gauge is named \"" + name + "\"");
    e.heights.emplace_back(name, gauge.required_numbers("height", e.t.size(), Range::any()));
    gauge.finish();
  }
  if (e.heights.empty())
    throw ConfigError(node.path() + "/gauges", "expected at least one measured gauge");
  if (node.has("probe_mean")) {
    ConfigNode mean = node.child("probe_mean");
    e.mean_probe = mean.required_text("probe");
    bool found = false;
    for (const auto& p : spec.output.probes) found = found || p.name == e.mean_probe;
    if (!found)
      throw ConfigError(mean.path() + "/probe",
                        "no output.probes point is named \"" + e.mean_probe + "\"");
    e.mean_window = mean.required_numbers("window", 2, Range::non_negative());
    if (e.mean_window[1] <= e.mean_window[0])
      throw ConfigError(mean.path() + "/window", "expected [start, end], start < end");
    e.mean_pressure = mean.required_number("mean", Range::positive());
    mean.finish();
  } else {
    node.raw("probe_mean");
  }
  node.finish();
  return e;
}

// validation.expect: "finish", or {"guard_stop": quantity, "phase": name, "after": t}.
ExpectedOutcome parse_expected_outcome(ConfigNode& validation, const CaseSpec& spec) {
  ExpectedOutcome expect;
  if (!validation.has("expect") || !validation.raw("expect").is_object()) {
    validation.choice("expect", "finish", {"finish"});
    return expect;
  }
  ConfigNode node = validation.child("expect");
  expect.guard_stop = node.choice(
      "guard_stop", "", std::vector<std::string>(guard_quantities.begin(), guard_quantities.end()));
  std::vector<std::string> names;
  for (const auto& phase : spec.phases) names.push_back(phase.name);
  expect.phase = node.choice("phase", "", names);
  const auto p =
      static_cast<std::size_t>(std::find(names.begin(), names.end(), expect.phase) - names.begin());
  expect.after = node.number("after", 0.0, Range::closed(0.0, spec.phases[p].duration));
  node.finish();
  if (spec.validation.suite != "stress")
    throw ConfigError(node.path(), "only stress cases may expect the guard to stop them");
  return expect;
}

// A periodic channel's (or box's) fluid lattice and wall lines must continue across each seam:
// the period holds a whole number of spacings, and enough of them that each particle meets
// every other at most once (the minimum image is unique: period >= twice the support). Both
// geometries give the period as geometry.length (the box's along x and y).
void check_periodic_resolution(const CaseSpec& spec) {
  const std::string what = spec.geometry_type == "periodic_box" ? "a periodic box's side"
                                                                : "a periodic channel's length";
  Point2 lower, upper;
  spec.geometry.bounds(lower, upper);
  for (int d = 0; d < 2; ++d) {
    if (!spec.geometry.periodic(d)) continue;
    const double length = upper[d] - lower[d];
    const double columns = length / spec.model.dx;
    if (std::abs(columns - std::round(columns)) > 1e-6 * columns) {
      throw ConfigError("/geometry/length", what +
                                                " must be a multiple of resolution.dx (length / "
                                                "dx = " +
                                                std::to_string(columns) + ")");
    }
    if (length < 2.0 * 1.5 * spec.model.support()) {  // support plus the largest skin (h)
      throw ConfigError("/geometry/length", what + " must be at least three supports (6 h = " +
                                                std::to_string(6.0 * spec.model.h) + " m)");
    }
  }
}

// fill.initial_velocity: {"type": "taylor_green", "amplitude": U}; only a doubly periodic box
// holds the vortex (its field is periodic with the box's side).
void parse_initial_velocity(ConfigNode node, CaseSpec& spec) {
  node.choice("type", "taylor_green", {"taylor_green"});
  if (spec.geometry_type != "periodic_box") {
    throw ConfigError(node.path() + "/type",
                      "a Taylor-Green vortex needs geometry.type \"periodic_box\" (got \"" +
                          spec.geometry_type + "\")");
  }
  if (!spec.fill.fraction || *spec.fill.fraction != 1.0) {
    throw ConfigError("/fill/fraction", "a Taylor-Green vortex fills the whole box: must be 1");
  }
  TaylorGreenField field;
  field.amplitude = node.required_number("amplitude", Range::positive());
  Point2 lower, upper;
  spec.geometry.bounds(lower, upper);
  field.lower = lower;
  field.length = upper.x() - lower.x();
  node.finish();
  spec.fill.taylor_green = field;
}

// A probe's or gauge's name heads its CSV column: unique, not "t", nothing that breaks a CSV.
template <class Named>
void check_column_name(ConfigNode& point, const std::string& name, const std::vector<Named>& taken,
                       const char* what) {
  if (name.empty() || name == "t" || name.find_first_of(",\"\n\r") != std::string::npos) {
    throw ConfigError(point.path() + "/name",
                      std::string("a ") + what +
                          "'s name heads its CSV column: not empty, not \"t\", "
                          "no commas, quotes or line breaks");
  }
  for (const auto& other : taken) {
    if (other.name == name)
      throw ConfigError(point.path() + "/name", std::string("a second ") + what + " named " + name);
  }
}

template <int Dim>
std::string point_text(const Vec<Dim>& p) {
  char where[96];
  if constexpr (Dim == 2) {
    std::snprintf(where, sizeof where, "(%g, %g)", p.x(), p.y());
  } else {
    std::snprintf(where, sizeof where, "(%g, %g, %g)", p.x(), p.y(), p.z());
  }
  return where;
}

// Pressure probes: named points inside the tank. A sensor is flush-mounted in a wall, so a probe
// may sit on a wall or up to dx/2 past it (its kernel then sees the fluid side only); farther out
// it would be inside the wall or outside the tank. A rib is a plate with fluid on both faces: a
// probe on its line would not say which face it measures.
template <int Dim>
void parse_probes(ConfigNode node, CaseSpec& spec) {
  spec.output.probes_every = node.number("every", 0.001, Range::positive());
  const double tolerance = 0.5 * spec.model.dx;
  const TankGeometryOf<Dim>& g = tank_geometry<Dim>(spec);
  for (ConfigNode point : node.children("points")) {
    ProbeSpec probe;
    probe.name = point.required_text("name");
    check_column_name(point, probe.name, spec.output.probes, "probe");
    Vec<Dim> x;
    x.x() = point.required_number("x");
    x.y() = point.required_number("y");
    if constexpr (Dim == 3) x.z() = point.required_number("z");
    // Along a periodic axis any coordinate names a point of the period.
    x = periodic_box<Dim>(spec).wrap(x);
    probe.position = Point2(x.x(), x.y());
    if constexpr (Dim == 3) probe.z = x.z();
    const double wall = g.distance_to_walls(x);
    const std::string where = point_text<Dim>(x);
    if (!g.inside(x) && wall > tolerance) {
      throw ConfigError(point.path(), std::string("probe ") + probe.name + " at " + where +
                                          " lies inside a wall or outside the tank (" +
                                          std::to_string(wall) +
                                          " m past the nearest wall; a probe may sit at most "
                                          "dx/2 = " +
                                          std::to_string(tolerance) + " m past it)");
    }
    if (g.distance_to_ribs(x) < 1e-3 * spec.model.dx) {
      throw ConfigError(point.path(), std::string("probe ") + probe.name + " at " + where +
                                          " lies on a rib: move it off the rib's line, to the "
                                          "face it measures");
    }
    point.derived("wall_distance", g.inside(x) ? wall : -wall);
    point.finish();
    spec.output.probes.push_back(probe);
  }
  if (spec.output.probes.empty())
    throw ConfigError(node.path() + "/points", "expected at least one probe");
  node.finish();
}

// Water-height gauges: named vertical lines at x (and z in 3-D) inside the tank's plan, off
// the ribs' lines and clear of obstacles.
template <int Dim>
void parse_gauges(ConfigNode node, CaseSpec& spec) {
  spec.output.gauges_every = node.number("every", 0.01, Range::positive());
  const TankGeometryOf<Dim>& g = tank_geometry<Dim>(spec);
  Vec<Dim> lower, upper;
  g.bounds(lower, upper);
  for (ConfigNode point : node.children("points")) {
    GaugeSpec gauge;
    gauge.name = point.required_text("name");
    check_column_name(point, gauge.name, spec.output.gauges, "gauge");
    gauge.x = point.required_number("x");
    if constexpr (Dim == 3) gauge.z = point.required_number("z");
    // The gauge's foot, half a spacing above the floor, must be in the fluid's room; along a
    // periodic axis any coordinate names a point of the period, as for the probes.
    Vec<Dim> foot = lower;
    foot.x() = gauge.x;
    foot.y() = lower.y() + 0.5 * spec.model.dx;
    if constexpr (Dim == 3) foot.z() = gauge.z;
    foot = periodic_box<Dim>(spec).wrap(foot);
    gauge.x = foot.x();
    if constexpr (Dim == 3) gauge.z = foot.z();
    if (!g.inside(foot)) {
      throw ConfigError(point.path(), "gauge " + gauge.name + " at " + point_text<Dim>(foot) +
                                          " does not stand on the tank's floor inside the tank");
    }
    if (g.distance_to_ribs(foot) < 1e-3 * spec.model.dx)
      throw ConfigError(point.path(), "gauge " + gauge.name + " lies on a rib");
    point.finish();
    spec.output.gauges.push_back(gauge);
  }
  if (spec.output.gauges.empty())
    throw ConfigError(node.path() + "/points", "expected at least one gauge");
  node.finish();
}

// A wing box periodic along its chord: as check_periodic_resolution, for z.
void check_chord_period(const CaseSpec& spec) {
  const double chord = spec.geometry3.box.root_chord;
  const double columns = chord / spec.model.dx;
  if (std::abs(columns - std::round(columns)) > 1e-6 * columns) {
    throw ConfigError("/geometry/root_chord",
                      "a chord-periodic wing box's chord must be a "
                      "multiple of resolution.dx (chord / dx = " +
                          std::to_string(columns) + ")");
  }
  if (chord < 2.0 * 1.5 * spec.model.support()) {
    throw ConfigError("/geometry/root_chord",
                      "a chord-periodic wing box's chord must be at least three supports (6 h = " +
                          std::to_string(6.0 * spec.model.h) + " m)");
  }
}

// fill of a 3-D case: a fraction of the box's volume under the settle's gravity; the 2-D
// lattice options (blocks, sloped or mode surfaces, compressed rows, initial velocity) are not
// available in 3-D and are refused by name.
void parse_fill_3d(ConfigNode fill, const Point2& up2, CaseSpec& spec) {
  spec.fill.dx = spec.model.dx;
  spec.fill.clearance =
      fill.number("wall_clearance_over_dx", 0.5, Range::closed(0.0, 5.0)) * spec.model.dx;
  for (const char* key :
       {"surface_slope", "surface_mode_amplitude", "lattice", "initial_velocity"}) {
    if (fill.has(key))
      throw ConfigError(fill.path() + "/" + key, "is not available in a 3-D case (dimension 3)");
  }
  if (fill.has("fraction") == fill.has("blocks"))
    throw ConfigError(fill.path(), "expected exactly one of \"fraction\" or \"blocks\"");
  const Point3 up(up2.x(), up2.y(), 0.0);
  Point3 lower, upper;
  spec.geometry3.bounds(lower, upper);
  auto corners = [](const Point3& a, const Point3& b) {
    std::array<Point3, 8> out;
    for (int k = 0; k < 8; ++k) out[k] = box_corner(a, b, k);
    return out;
  };
  double low = std::numeric_limits<double>::infinity();
  for (const Point3& p : corners(lower, upper)) low = std::min(low, up.dot(p));
  if (fill.has("fraction")) {
    if (!spec.geometry3.box.obstacles.empty())
      throw ConfigError(fill.path() + "/fraction",
                        "a tank with obstacles is filled by blocks (fill.blocks), not a fraction");
    spec.fill.fraction = fill.required_number("fraction", Range{0.0, 1.0, true, false});
    spec.fluid_height =
        std::min(fill_level(spec.geometry3, up, *spec.fill.fraction) - low, upper.y() - lower.y());
  } else {
    double top = -std::numeric_limits<double>::infinity(), bottom = -top;
    for (ConfigNode block : fill.children("blocks")) {
      const auto a = block.required_numbers("lower", 3);
      const auto b = block.required_numbers("upper", 3);
      const Block3 box{Point3(a[0], a[1], a[2]), Point3(b[0], b[1], b[2])};
      if (!(box.upper.array() > box.lower.array()).all())
        throw ConfigError(block.path() + "/upper",
                          "expected upper > lower in all three coordinates");
      block.finish();
      spec.fill.blocks3.push_back(box);
      for (const Point3& p : corners(box.lower, box.upper)) {
        top = std::max(top, up.dot(p));
        bottom = std::min(bottom, up.dot(p));
      }
    }
    if (spec.fill.blocks3.empty())
      throw ConfigError(fill.path() + "/blocks", "expected at least one block");
    spec.fluid_height = top - std::max(bottom, low);
  }
  fill.finish();
}

}  // namespace

template <>
PeriodicBox<2> periodic_box<2>(const CaseSpec& spec) {
  PeriodicBox<2> box;
  if (spec.dimension != 2) return box;
  Point2 lower, upper;
  spec.geometry.bounds(lower, upper);
  for (int d = 0; d < 2; ++d) {
    if (!spec.geometry.periodic(d)) continue;
    box.periodic[static_cast<std::size_t>(d)] = true;
    box.lower[d] = lower[d];
    box.length[d] = upper[d] - lower[d];
  }
  return box;
}

template <>
PeriodicBox<3> periodic_box<3>(const CaseSpec& spec) {
  PeriodicBox<3> box;
  if (spec.dimension != 3 || !spec.geometry3.box.periodic_chord) return box;
  box.periodic[2] = true;
  box.lower[2] = 0.0;
  box.length[2] = spec.geometry3.box.root_chord;
  return box;
}

OutputSectionHook pass_over_in_situ_output() {
  return [](ConfigNode& output) {
    for (const char* key : {"frames", "vtu", "plots"}) {
      if (output.has(key)) output.raw(key);
    }
  };
}

CaseSpec parse_case(const Json& document, const std::filesystem::path& case_dir,
                    const OutputSectionHook& output_hook) {
  CaseSpec spec;
  Json resolved = Json::object();
  ConfigNode root(document, resolved, "");
  spec.name = root.text("name", "case");
  spec.description = root.text("description", "");
  spec.dimension = static_cast<int>(root.integer("dimension", 2, Range::closed(2, 3)));

  {
    ConfigNode fluid = root.child("fluid");
    spec.model.rho0 = fluid.number("density", 817.0, Range::positive());
    spec.model.mu = fluid.number("viscosity", 2.2e-3, Range::non_negative());
    fluid.finish();
  }
  {
    ConfigNode gravity = root.child("gravity");
    spec.gravity = gravity.number("magnitude", kStandardGravity, Range::non_negative());
    spec.dihedral_deg = gravity.number("dihedral_deg", 0.0, Range::closed(-90.0, 90.0));
    const double angle = spec.dihedral_deg * std::numbers::pi / 180.0;
    // Outboard end (+x) raised by the dihedral: gravity gains an inboard (-x) component.
    spec.gravity_vector = Point2(-std::sin(angle), -std::cos(angle)) * spec.gravity;
    gravity.derived("vector", {spec.gravity_vector.x(), spec.gravity_vector.y()});
    gravity.finish();
  }
  if (spec.dimension == 3) {
    spec.geometry3 =
        parse_wing_box(root.child("geometry"), spec.geometry_type, spec.spar_pressures);
  } else {
    spec.geometry = parse_geometry(root.child("geometry"), spec.geometry_type);
  }
  // A doubly periodic box has no floor: under gravity its fluid would fall for ever.
  if (spec.geometry_type == "periodic_box" && spec.gravity > 0.0) {
    throw ConfigError("/gravity/magnitude",
                      "must be 0 in a periodic_box (it has no walls to hold the fluid up)");
  }

  ConfigNode resolution = root.child("resolution");
  spec.model.dx = resolution.required_number("dx", Range::positive());
  // At h = dx the support 2h holds 8 lattice neighbours (20 at the default 1.3); below it the
  // kernel sums lose their consistency, and at h <= dx / 2 a particle has no neighbour at all.
  const double h_over_dx = resolution.number("h_over_dx", 1.3, Range::closed(1.0, 3.0));
  spec.model.h = h_over_dx * spec.model.dx;
  const std::string kernel =
      resolution.choice("kernel", "cubic_spline", {"cubic_spline", "wendland_c2"});
  spec.model.kernel = kernel == "cubic_spline" ? KernelType::cubic_spline : KernelType::wendland_c2;
  resolution.derived("h", spec.model.h);
  resolution.finish();
  if (spec.geometry.periodic_x || spec.geometry.periodic_y) check_periodic_resolution(spec);
  if (spec.geometry3.box.periodic_chord) check_chord_period(spec);

  const Point2 up =
      spec.gravity > 0.0 ? Point2(-spec.gravity_vector / spec.gravity) : Point2(0.0, 1.0);
  if (spec.dimension == 3) {
    parse_fill_3d(root.child("fill"), up, spec);
  } else {
    ConfigNode fill = root.child("fill");
    spec.fill.dx = spec.model.dx;
    spec.fill.clearance =
        fill.number("wall_clearance_over_dx", 0.5, Range::closed(0.0, 5.0)) * spec.model.dx;
    spec.fill.surface_slope = fill.number("surface_slope", 0.0, Range::closed(-1.0, 1.0));
    spec.fill.surface_mode = fill.number("surface_mode_amplitude", 0.0, Range::any());
    if (spec.fill.surface_mode != 0.0 && (spec.fill.surface_slope != 0.0 || !fill.has("fraction")))
      throw ConfigError(fill.path() + "/surface_mode_amplitude",
                        "a mode surface needs a fill fraction and no surface_slope");
    spec.fill.compressed_lattice =
        fill.choice("lattice", "uniform", {"uniform", "compressed"}) == "compressed";
    const bool has_fraction = fill.has("fraction");
    const bool has_blocks = fill.has("blocks");
    if (has_fraction == has_blocks) {
      throw ConfigError(fill.path(), "expected exactly one of \"fraction\" or \"blocks\"");
    }
    double low = std::numeric_limits<double>::infinity();
    for (const auto& p : spec.geometry.outline) low = std::min(low, up.dot(p));
    if (has_fraction) {
      spec.fill.fraction = fill.number("fraction", 0.5, Range{0.0, 1.0, true, false});
      // A tilted fill can span more height along `up` than any compartment holds.
      Point2 lower, upper;
      spec.geometry.bounds(lower, upper);
      spec.fluid_height =
          std::min(fill_level(spec.geometry, up, *spec.fill.fraction) - low, upper.y() - lower.y());
    } else {
      double top = -std::numeric_limits<double>::infinity(), bottom = -top;
      for (ConfigNode block : fill.children("blocks")) {
        const auto lower = block.required_numbers("lower", 2);
        const auto upper = block.required_numbers("upper", 2);
        if (upper[0] <= lower[0] || upper[1] <= lower[1]) {
          throw ConfigError(block.path() + "/upper", "expected upper > lower in both coordinates");
        }
        block.finish();
        Block b{Point2(lower[0], lower[1]), Point2(upper[0], upper[1])};
        spec.fill.blocks.push_back(b);
        for (const Point2& corner : {b.lower, b.upper, Point2(b.lower.x(), b.upper.y()),
                                     Point2(b.upper.x(), b.lower.y())}) {
          top = std::max(top, up.dot(corner));
          bottom = std::min(bottom, up.dot(corner));
        }
      }
      if (spec.fill.blocks.empty())
        throw ConfigError(fill.path() + "/blocks", "expected at least one block");
      spec.fluid_height = top - std::max(bottom, low);
    }
    if (fill.has("initial_velocity")) parse_initial_velocity(fill.child("initial_velocity"), spec);
    fill.finish();
  }

  for (ConfigNode phase : root.children("phases"))
    spec.phases.push_back(parse_phase(phase, case_dir, spec.dimension));
  if (spec.phases.empty()) throw ConfigError("/phases", "expected at least one phase");
  double peak_acceleration = 0.0;
  for (const auto& p : spec.phases)
    peak_acceleration = std::max(peak_acceleration, p.peak_acceleration);
  const double peak_body_force = spec.gravity + peak_acceleration;

  {
    ConfigNode sound = root.child("sound_speed");
    // Speeds in a slosh scale with the free-fall speed over the fluid depth under the
    // strongest body force the case applies.
    // A vortex that starts the fluid moving: at least its amplitude.
    const double default_speed =
        std::max(std::sqrt(2.0 * peak_body_force * std::max(spec.fluid_height, spec.model.dx)),
                 spec.fill.taylor_green ? spec.fill.taylor_green->amplitude : 0.0);
    if (default_speed <= 0.0 && !sound.has("expected_max_speed") && !sound.has("c0")) {
      throw ConfigError(sound.path(),
                        "no gravity and no tank acceleration: give expected_max_speed or c0");
    }
    spec.expected_max_speed = sound.number("expected_max_speed", default_speed, Range::positive());
    const double factor = sound.number("factor", 10.0, Range::closed(1.0, 1000.0));
    spec.model.c0 = sound.number("c0", factor * spec.expected_max_speed, Range::positive());
    sound.derived("resolved_c0", spec.model.c0);
    sound.derived("p0", spec.model.rho0 * spec.model.c0 * spec.model.c0 / 7.0);
    // Stagnation estimate: rho v^2 / 2 = c0^2 drho, so drho / rho = (v / c0)^2 / 2.
    sound.derived("expected_compression",
                  0.5 * std::pow(spec.expected_max_speed / spec.model.c0, 2));
    sound.finish();
    Json& resolved_phases = resolved["phases"];
    for (std::size_t p = 0; p < spec.phases.size(); ++p) {
      PhaseSpec& phase = spec.phases[p];
      if (phase.expected_max_speed > 0.0) phase.sound_speed = factor * phase.expected_max_speed;
      if (phase.sound_speed <= 0.0) phase.sound_speed = spec.model.c0;
      const bool resolvable = resolved_phases.is_array() && p < resolved_phases.size();
      if (resolvable) resolved_phases[p]["sound_speed"]["resolved_c0"] = phase.sound_speed;
      for (std::size_t k = 0; k < phase.sound_speed_changes.size(); ++k) {
        auto& change = phase.sound_speed_changes[k];
        if (change.expected_max_speed > 0.0)
          change.sound_speed = factor * change.expected_max_speed;
        if (resolvable) {
          resolved_phases[p]["sound_speed"]["changes"][k]["resolved_c0"] = change.sound_speed;
        }
      }
    }
  }
  {
    ConfigNode physics = root.child("physics");
    const std::string dissipation =
        physics.choice("dissipation", "artificial_viscosity", {"artificial_viscosity", "riemann"});
    spec.model.riemann = dissipation == "riemann";
    if (spec.model.riemann) {
      // The Riemann solver replaces Monaghan's alpha: a case may not ask for both.
      if (physics.number("artificial_viscosity", 0.0, Range::closed(0.0, 2.0)) != 0.0)
        throw ConfigError(physics.path() + "/artificial_viscosity",
                          "must be 0 (or left out) with dissipation \"riemann\"");
      spec.model.alpha = 0.0;
      spec.model.riemann_limiter = physics.number("riemann_limiter", 3.0, Range::positive());
    } else {
      spec.model.alpha = physics.number("artificial_viscosity", 0.02, Range::closed(0.0, 2.0));
    }
    if (!physics.boolean("laminar_viscosity", true)) spec.model.mu = 0.0;
    ConfigNode diffusion = physics.child("density_diffusion");
    spec.model.density_diffusion = diffusion.boolean("enabled", false);
    spec.model.delta = diffusion.number("delta", 0.1, Range::closed(0.0, 1.0));
    spec.model.hydrostatic_correction = diffusion.boolean("hydrostatic_correction", true);
    spec.model.diffusion_form =
        diffusion.choice("formulation", "antuono", {"antuono", "molteni_colagrossi"}) == "antuono"
            ? DiffusionForm::antuono
            : DiffusionForm::molteni_colagrossi;
    diffusion.finish();
    // A correction's switch and the smallest-eigenvalue thresholds of its blend (none_below <
    // full_above <= 1).
    auto read_correction = [&](ConfigNode& node, double full_default, double none_default,
                               bool& enabled, double& full_above, double& none_below) {
      enabled = node.boolean("enabled", false);
      full_above = node.number("full_above", full_default, Range{0.0, 1.0, true, false});
      none_below = node.number("none_below", none_default, Range{0.0, full_above, false, true});
    };
    {
      ConfigNode node = physics.child("kernel_correction");
      read_correction(node, 0.75, 0.5, spec.model.kernel_correction,
                      spec.model.correction_full_above, spec.model.correction_none_below);
      spec.model.correction_form = node.choice("form", "mean", {"mean", "reverse"}) == "reverse"
                                       ? CorrectionForm::reverse
                                       : CorrectionForm::mean;
      const std::string continuity =
          node.choice("continuity", "plain", {"plain", "consistent", "conjugate"});
      spec.model.continuity_correction =
          continuity == "consistent"  ? ContinuityCorrection::consistent
          : continuity == "conjugate" ? ContinuityCorrection::conjugate
                                      : ContinuityCorrection::none;
      if (spec.model.continuity_correction != ContinuityCorrection::none &&
          !spec.model.kernel_correction)
        throw ConfigError(node.path() + "/continuity",
                          "corrects the continuity equation by the kernel correction's matrices: "
                          "needs \"enabled\": true");
      node.finish();
    }
    {
      ConfigNode node = physics.child("viscous_correction");
      read_correction(node, 0.95, 0.85, spec.model.viscous_correction,
                      spec.model.viscous_correction_full_above,
                      spec.model.viscous_correction_none_below);
      node.finish();
    }
    ConfigNode shifting = physics.child("shifting");
    spec.model.shifting = shifting.boolean("enabled", false);
    spec.model.shifting_coefficient =
        shifting.number("coefficient", 2.0, Range{0.0, 50.0, true, false});
    spec.model.shifting_max_over_dx =
        shifting.number("max_over_dx", 0.05, Range{0.0, 0.5, true, false});
    spec.model.shifting_corrects_velocity = shifting.boolean("correct_velocity", false);
    shifting.finish();
    physics.finish();
  }
  {
    ConfigNode walls = root.child("walls");
    const std::string wall_model =
        walls.choice("model", "lennard_jones", {"lennard_jones", "adami"});
    spec.model.wall_model = wall_model == "adami" ? WallModel::adami : WallModel::lennard_jones;
    // Adami dummies sit on the fill's lattice: the fluid fills every lattice point inside.
    spec.fill.outline_clearance = spec.model.wall_model != WallModel::adami;
    if (spec.model.wall_model != WallModel::adami && !spec.geometry3.box.obstacles.empty())
      throw ConfigError(walls.path() + "/model",
                        "obstacles are walls of Adami dummy particles: needs \"adami\"");
    // Wall particles closer than r0 make the repulsive potential smooth along the wall, so fluid
    // sliding along it is not kicked by the bumps between wall particles.
    spec.wall_spacing =
        walls.number("spacing_over_dx", 0.25, Range::closed(0.05, 2.0)) * spec.model.dx;
    spec.model.wall_r0 = walls.number("r0_over_dx", 0.5, Range::closed(0.05, 2.0)) * spec.model.dx;
    // Monaghan (1994): D of the order of the largest squared speed; 5 g H for a dam break.
    const double strength_factor = walls.number("strength_factor", 5.0, Range::positive());
    // Free-slip (the tank's skins) unless asked; a Poiseuille channel needs no-slip plates.
    spec.model.no_slip = walls.boolean("no_slip", false);
    spec.model.wall_riemann = walls.boolean("riemann", false);
    if (spec.model.wall_riemann && spec.model.wall_model != WallModel::adami)
      throw ConfigError(walls.path() + "/riemann",
                        "the wall Riemann term acts on Adami dummies: needs walls.model \"adami\"");
    if (spec.model.wall_riemann && !spec.model.riemann)
      throw ConfigError(walls.path() + "/riemann", "needs physics.dissipation \"riemann\"");
    spec.model.wall_strength =
        strength_factor * peak_body_force * std::max(spec.fluid_height, spec.model.dx);
    walls.derived("spacing", spec.wall_spacing);
    walls.derived("r0", spec.model.wall_r0);
    walls.derived("strength_D", spec.model.wall_strength);
    walls.finish();
  }
  {
    ConfigNode time = root.child("time");
    spec.time.cfl = time.number("cfl", spec.time.cfl, Range{0.0, 1.0, true, false});
    spec.time.force_factor =
        time.number("force_factor", spec.time.force_factor, Range{0.0, 1.0, true, false});
    spec.time.viscous_factor =
        time.number("viscous_factor", spec.time.viscous_factor, Range{0.0, 1.0, true, false});
    spec.time.max_dt = time.number("max_dt", 1e-3, Range::positive());
    spec.time.reorder_every = static_cast<int>(
        time.integer("reorder_every", spec.time.reorder_every, Range::closed(0, 1e6)));
    // Verlet skin of the neighbour candidates (0: searched every step); cost only, not results.
    spec.time.neighbour_skin_over_h = time.number(
        "neighbour_skin_over_h", spec.time.neighbour_skin_over_h, Range::closed(0.0, 1.0));
    // Grow the skin (to 1 h) where the candidates last under 6 steps; cost only, not results.
    spec.time.adaptive_skin = time.boolean("adaptive_skin", spec.time.adaptive_skin);
    time.derived("cfl_dt_at_rest", spec.time.cfl * spec.model.h / spec.model.c0);
    time.finish();
  }
  {
    ConfigNode guard = root.child("guard");
    // Far past the weakly-compressible regime (slams reach about v / c0): beyond this the run
    // no longer means anything. Compression over 1 % is reported, not fatal.
    spec.max_density_deviation = guard.number("max_density_deviation", 0.10, Range::positive());
    spec.max_density_deficit = guard.number("max_density_deficit", 0.30, Range::positive());
    spec.domain_margin =
        guard.number("domain_margin_over_h", 4.0, Range::non_negative()) * spec.model.h;
    guard.finish();
  }
  {
    ConfigNode output = root.child("output");
    spec.output.log_interval = output.number("log_interval", 10.0, Range::positive());
    auto period = [&](const std::string& key, double fallback) {
      if (!output.has(key)) {
        output.raw(key);
        return 0.0;
      }
      ConfigNode node = output.child(key);
      const double every = node.number("every", fallback, Range::positive());
      node.finish();
      return every;
    };
    spec.output.pressures_every = period("pressures", 0.025);
    spec.output.cog_every = period("cog", 0.025);
    spec.output.front_every = period("front", 0.01);
    spec.output.energy_every = period("energy", 0.01);
    spec.output.extremes_every = period("extremes", 0.025);
    if (output.has("profile")) {
      ConfigNode profile = output.child("profile");
      spec.output.profile_bins =
          static_cast<int>(profile.integer("bins", 20, Range::closed(2, 10000)));
      profile.finish();
    } else {
      output.raw("profile");
    }
    if (output.has("analytic_check")) {
      ConfigNode check = output.child("analytic_check");
      spec.output.analytic_compartment = check.text("compartment", "C01");
      const auto& names = compartment_names(spec);
      if (std::find(names.begin(), names.end(), spec.output.analytic_compartment) == names.end()) {
        throw ConfigError(check.path() + "/compartment",
                          "no such compartment: " + spec.output.analytic_compartment);
      }
      if (spec.output.pressures_every <= 0.0) {
        throw ConfigError(check.path(),
                          "needs output.pressures (the check compares skin pressures)");
      }
      check.finish();
    } else {
      output.raw("analytic_check");
    }
    // An optional section read by its parser for the case's dimension.
    auto by_dimension = [&](const char* key, auto read) {
      if (!output.has(key)) {
        output.raw(key);
      } else if (spec.dimension == 3) {
        read(std::integral_constant<int, 3>{}, output.child(key));
      } else {
        read(std::integral_constant<int, 2>{}, output.child(key));
      }
    };
    by_dimension("probes", [&](auto dim, ConfigNode node) {
      parse_probes<decltype(dim)::value>(std::move(node), spec);
    });
    by_dimension("gauges", [&](auto dim, ConfigNode node) {
      parse_gauges<decltype(dim)::value>(std::move(node), spec);
    });
    {
      ConfigNode checkpoint = output.child("checkpoint");
      spec.output.checkpoints = checkpoint.boolean("enabled", true);
      spec.output.checkpoint_every = checkpoint.number("every", 0.0, Range::non_negative());
      checkpoint.finish();
    }
    if (output_hook) output_hook(output);
    output.finish();
  }
  if (root.has("validation")) {
    ConfigNode v = root.child("validation");
    spec.validation.suite = v.choice("suite", "validation", {"validation", "stress"});
    spec.validation.metric =
        v.choice("metric", "stability",
                 {"hydrostatic_profile", "full_compartment", "sloshing_period", "sloshing_damping",
                  "free_fall", "poiseuille", "taylor_green", "still_water", "stability",
                  "dam_break_experiment", "gauge_experiment", "two_d_consistency"});
    if (spec.dimension == 3 && spec.validation.metric != "hydrostatic_profile" &&
        spec.validation.metric != "full_compartment" && spec.validation.metric != "stability" &&
        spec.validation.metric != "two_d_consistency" &&
        spec.validation.metric != "gauge_experiment") {
      throw ConfigError(v.path() + "/metric",
                        "a 3-D case can be validated by hydrostatic_profile, full_compartment, "
                        "gauge_experiment, two_d_consistency or stability (got \"" +
                            spec.validation.metric + "\")");
    }
    if (spec.validation.metric == "two_d_consistency" &&
        (spec.dimension != 3 || !spec.geometry3.box.periodic_chord ||
         !spec.geometry3.box.extruded_openings || spec.output.pressures_every <= 0.0)) {
      throw ConfigError(v.path() + "/metric",
                        "\"two_d_consistency\" needs a 3-D wing box with periodic_chord, "
                        "rib_openings \"extruded\" and output.pressures");
    }
    if (spec.validation.metric == "taylor_green") {
      // The decay is read from energy.csv, of the vortex the fill starts.
      if (!spec.fill.taylor_green) {
        throw ConfigError(v.path() + "/metric",
                          "\"taylor_green\" needs fill.initial_velocity of type taylor_green");
      }
      if (spec.output.energy_every <= 0.0)
        throw ConfigError(v.path() + "/metric", "\"taylor_green\" needs output.energy");
    }
    spec.validation.resolutions = v.numbers("resolutions", {spec.model.dx}, 0, Range::positive());
    if (spec.validation.resolutions.empty())
      throw ConfigError(v.path() + "/resolutions", "expected at least one dx");
    spec.validation.bound = v.number("bound", 0.05, Range::positive());
    spec.validation.min_order = v.number("min_order", 0.0, Range::non_negative());
    spec.validation.quick_duration = v.number("quick_duration", 0.0, Range::non_negative());
    spec.validation.expect = parse_expected_outcome(v, spec);
    if (v.has("known_failure")) {
      ConfigNode known = v.child("known_failure");
      spec.validation.known_failure = known.required_text("reason");
      const Json& ranges = known.raw("error_ranges");
      const std::string where = known.path() + "/error_ranges";
      if (!ranges.is_array() || ranges.size() != spec.validation.resolutions.size())
        throw ConfigError(where, "expected one [low, high] per resolution");
      for (const Json& r : ranges) {
        if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number() ||
            !(r[0].get<double>() >= 0.0 && r[0].get<double>() < r[1].get<double>()))
          throw ConfigError(where, "expected [low, high] with 0 <= low < high");
        spec.validation.failure_errors.push_back({r[0].get<double>(), r[1].get<double>()});
      }
      known.finish();
    }
    if (spec.validation.metric == "dam_break_experiment") {
      spec.validation.experiment = parse_experiment(v, spec);
    } else if (spec.validation.metric == "gauge_experiment") {
      spec.validation.gauge_experiment = parse_gauge_experiment(v, spec);
    }
    v.finish();
  } else {
    root.raw("validation");
  }
  root.finish();

  Json derived = Json::object();
  derived["fluid_height"] = spec.fluid_height;
  derived["peak_body_force"] = peak_body_force;
  if (spec.dimension == 3) {
    derived["compartments"] = spec.geometry3.compartment_count();
    derived["tank_volume"] = spec.geometry3.volume();
  } else {
    derived["compartments"] = spec.geometry.compartment_count();
    derived["tank_area"] = spec.geometry.area();
  }
  resolved["derived"] = derived;
  spec.resolved = std::move(resolved);
  return spec;
}

}  // namespace sloshsph
