#include "sloshsph/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <variant>

namespace sloshsph {
namespace {

// The samplers' clock: true once `time` reaches `next`, which then moves past `time` by whole
// periods (a long step may skip a sample; it never repeats one).
bool sample_due(double time, double every, double& next) {
  if (time < next - 1e-9 * every) return false;
  next += every * std::max(1.0, std::floor((time - next) / every + 1.0));
  return true;
}

// Doubles go through JSON exactly: nlohmann writes the shortest text that reads back as the
// same double.
std::vector<double> doubles(const Json& saved, const char* key) {
  return saved.at(key).get<std::vector<double>>();
}

}  // namespace

// ---------------------------------------------------------------- CSV histories

CsvHistory::CsvHistory(std::filesystem::path file, std::string header)
    : file_(std::move(file)), header_(std::move(header)) {
  row_.precision(9);
}

void CsvHistory::open_fresh() {
  file_.create();
  file_.append(header_ + '\n');
}

void CsvHistory::ensure_open() {
  if (!file_.is_open()) open_fresh();
}

std::ostream& CsvHistory::row() {
  ensure_open();
  return row_;
}

void CsvHistory::end_row() {
  row_ << '\n';
  const std::string text = row_.str();
  row_.str(std::string());
  // Rows reach the file as they are written: users follow the histories while the run goes on,
  // and validation reads them while the run object is still alive.
  file_.append(text);
}

void CsvHistory::resume(std::uint64_t bytes) {
  file_.close();
  if (bytes == 0 || !std::filesystem::exists(file_.path())) {
    open_fresh();
    return;
  }
  file_.reopen_at(bytes);
}

bool SampleClock::due(double time) {
  return recording_ && sample_due(time, every_, next_);
}

bool SampleClock::would_be_due(double time) const {
  double next = next_;
  return recording_ && sample_due(time, every_, next);
}

void SampleClock::save(Json& saved) const {
  saved["recording"] = recording_;
  saved["next"] = next_;
}

void SampleClock::restore(const Json& saved) {
  recording_ = saved.value("recording", true);
  next_ = saved.at("next").get<double>();
}

void PeriodicHistory::save(Json& saved) const {
  clock_.save(saved);
  saved[bytes_key_] = csv_.bytes();
}

void PeriodicHistory::restore(const Json& saved) {
  clock_.restore(saved);
  csv_.resume(saved.at(bytes_key_).get<std::uint64_t>());
}

template <int Dim>
BasicCompartmentTally<Dim> tally_compartments(const TankGeometryOf<Dim>& geometry,
                                              const ParticleSet<Dim>& fluid) {
  BasicCompartmentTally<Dim> t;
  const std::size_t n = geometry.compartment_count();
  t.mass.assign(n, 0.0);
  t.moment.assign(n, Vec<Dim>::Zero());
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    const double m = fluid.mass[i];
    t.total_mass += m;
    t.total_moment += m * fluid.position[i];
    const int c = geometry.compartment_of(fluid.position[i]);
    if (c < 0) continue;
    t.mass[static_cast<std::size_t>(c)] += m;
    t.moment[static_cast<std::size_t>(c)] += m * fluid.position[i];
  }
  return t;
}

template BasicCompartmentTally<2> tally_compartments<2>(const TankGeometry&, const ParticleSet<2>&);
template BasicCompartmentTally<3> tally_compartments<3>(const TankGeometry3&,
                                                        const ParticleSet<3>&);

double compartment_fill(const TankGeometry& geometry, std::size_t c, double mass, double rho0) {
  return mass / rho0 / std::abs(polygon_area(geometry.compartment_outline(c)));
}

double compartment_fill(const TankGeometry3& geometry, std::size_t c, double mass, double rho0) {
  return mass / rho0 / geometry.compartment_volume(c);
}

std::vector<double> lattice_full_masses(const TankGeometry& geometry, const FillSpec& fill,
                                        double rho0) {
  FillSpec full = fill;
  full.fraction = 1.0;
  full.blocks.clear();
  full.surface_slope = 0.0;
  ParticleSet<2> fluid;
  // Masses do not depend on the densities, so neither gravity nor c0 matters here.
  place_fluid(geometry, full, Point2(0.0, 1.0), 0.0, TaitEos{rho0, 1.0}, fluid);
  return tally_compartments<2>(geometry, fluid).mass;
}

std::vector<double> lattice_full_masses(const TankGeometry3& geometry, const FillSpec& fill,
                                        double rho0) {
  FillSpec full = fill;
  full.fraction = 1.0;
  ParticleSet<3> fluid;
  place_fluid(geometry, full, Point3(0.0, 1.0, 0.0), 0.0, TaitEos{rho0, 1.0}, fluid);
  return tally_compartments<3>(geometry, fluid).mass;
}

namespace {
// What the full-compartment check m_c a_n / w (2-D) or m_c a_n / A (3-D) divides by.
double analytic_base(const TankGeometry& geometry, std::size_t c) {
  return geometry.compartment_width(c);
}
double analytic_base(const TankGeometry3& geometry, std::size_t c) {
  return geometry.compartment_skin_area(c);
}
// Axis names of the CoG columns.
constexpr const char* axis_names[] = {"x", "y", "z"};
}  // namespace

// ---------------------------------------------------------------- skin pressures

template <int Dim>
SkinPressureSampler<Dim>::SkinPressureSampler(const TankGeometryOf<Dim>& geometry,
                                              std::vector<SkinSegment> segments, double every,
                                              const std::filesystem::path& directory,
                                              const std::string& analytic_compartment, double rho0,
                                              double full_mass)
    : geometry_(geometry),
      segments_(std::move(segments)),
      every_(every),
      csv_(directory / "pressures.csv",
           [&] {
             std::string header = "t";
             for (const auto& s : segments_) header += "," + s.name;
             return header;
           }()),
      rho0_(rho0),
      full_mass_(full_mass) {
  for (std::size_t c = 0; c < geometry.compartment_count(); ++c) {
    if (geometry.compartment_names[c] == analytic_compartment)
      check_compartment_ = static_cast<int>(c);
  }
  if (check_compartment_ >= 0)
    check_csv_.emplace(directory / "analytic_check.csv", "t,computed,analytic,fill");
  force_time_.assign(segments_.size(), 0.0);
  peak_.assign(segments_.size(), 0.0);
  peak_time_.assign(segments_.size(), 0.0);
}

template <int Dim>
void SkinPressureSampler<Dim>::begin_phase(const PhaseSpec& phase,
                                           const SimulationState<Dim>& state) {
  csv_.ensure_open();
  if (check_csv_) check_csv_->ensure_open();
  recording_ = phase.record;
  phase_ = phase.name;
  window_start_ = state.time;
  window_time_ = 0.0;
  std::fill(force_time_.begin(), force_time_.end(), 0.0);
  body_normal_time_ = 0.0;
}

template <int Dim>
void SkinPressureSampler<Dim>::after_step(const SimulationState<Dim>& state,
                                          const Vec<Dim>& body_force) {
  if (!recording_) return;
  const double dt = state.dt;
  // Lennard-Jones wall particles and dummy boundary particles alike carry the force the fluid
  // exerts on them; only one of the two sets has skin segments in a given case.
  for (const ParticleSet<Dim>* walls : {&state.walls, &state.boundary}) {
    for (std::size_t w = 0; w < walls->size(); ++w) {
      const int s = walls->segment[w];
      if (s < 0) continue;
      // The fluid pushes the wall outwards: against the inward normal.
      force_time_[static_cast<std::size_t>(s)] -= dt * walls->wall_force[w].dot(walls->normal[w]);
    }
  }
  body_normal_time_ += dt * body_force.y();
  window_time_ += dt;
  if (state.time - window_start_ >= every_ * (1.0 - 1e-9)) write_row(state);
}

template <int Dim>
void SkinPressureSampler<Dim>::write_row(const SimulationState<Dim>& state) {
  const double t = state.time;
  std::ostream& csv = csv_.row();
  csv << t;
  std::vector<double> pressure(segments_.size(), 0.0);
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    pressure[s] =
        segments_[s].length > 0.0 ? force_time_[s] / (window_time_ * segments_[s].length) : 0.0;
    csv << ',' << pressure[s];
    if (std::abs(pressure[s]) > std::abs(peak_[s])) {
      peak_[s] = pressure[s];
      peak_time_[s] = t;
    }
  }
  csv_.end_row();
  if (check_csv_) {
    const std::size_t c = static_cast<std::size_t>(check_compartment_);
    const double computed = pressure[2 * c + 1] - pressure[2 * c];
    const double mass = tally_compartments<Dim>(geometry_, state.fluid).mass[c];
    const double normal_acceleration = -body_normal_time_ / window_time_;
    const double analytic = mass * normal_acceleration / analytic_base(geometry_, c);
    const double fill = compartment_fill(geometry_, c, mass, rho0_);
    min_fill_ = std::min(min_fill_, fill);
    min_share_ = std::min(min_share_, full_mass_ > 0.0 ? mass / full_mass_ : 0.0);
    check_csv_->row() << t << ',' << computed << ',' << analytic << ',' << fill;
    check_csv_->end_row();
    error2_ += (computed - analytic) * (computed - analytic);
    reference2_ += analytic * analytic;
  }
  ++rows_;
  window_start_ = t;
  window_time_ = 0.0;
  std::fill(force_time_.begin(), force_time_.end(), 0.0);
  body_normal_time_ = 0.0;
}

template <int Dim>
double SkinPressureSampler<Dim>::analytic_relative_l2() const {
  return reference2_ > 0.0 ? std::sqrt(error2_ / reference2_)
                           : std::numeric_limits<double>::quiet_NaN();
}

template <int Dim>
void SkinPressureSampler<Dim>::summarise(Json& summary) const {
  Json peaks = Json::object();
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    peaks[segments_[s].name] = {{"peak_pressure_pa", peak_[s]}, {"time_s", peak_time_[s]}};
  }
  summary["peak_skin_pressure"] = peaks;
  summary["pressure_samples"] = rows_;
  if (check_compartment_ >= 0) {
    summary["analytic_check"] = {
        {"compartment", geometry_.compartment_names[static_cast<std::size_t>(check_compartment_)]},
        {"relative_l2_error", analytic_relative_l2()}};
    // m_c a_n / w holds for a full compartment only: flagged, not refused, as the fill is known
    // only once the fluid is placed and changes as fuel crosses the ribs.
    if (std::isfinite(min_fill_)) {
      Json& check = summary["analytic_check"];
      check["compartment_fill"] = min_fill_;
      check["lattice_full_fill"] = compartment_fill(
          geometry_, static_cast<std::size_t>(check_compartment_), full_mass_, rho0_);
      check["compartment_full"] = min_share_ >= full_compartment_share;
    }
  }
}

template <int Dim>
Json SkinPressureSampler<Dim>::save_state() const {
  return {{"recording", recording_},
          {"phase", phase_},
          {"window_start", window_start_},
          {"window_time", window_time_},
          {"force_time", force_time_},
          {"body_normal_time", body_normal_time_},
          {"peak", peak_},
          {"peak_time", peak_time_},
          {"error2", error2_},
          {"reference2", reference2_},
          {"min_fill", std::isfinite(min_fill_) ? Json(min_fill_) : Json()},
          {"min_full_share", std::isfinite(min_share_) ? Json(min_share_) : Json()},
          {"rows", rows_},
          {"csv_bytes", csv_.bytes()},
          {"check_csv_bytes", check_csv_ ? check_csv_->bytes() : 0}};
}

template <int Dim>
void SkinPressureSampler<Dim>::restore_state(const Json& saved) {
  const auto force_time = doubles(saved, "force_time");
  if (force_time.size() != segments_.size()) {
    throw std::runtime_error("checkpointed skin pressures have " +
                             std::to_string(force_time.size()) + " segments, the tank has " +
                             std::to_string(segments_.size()));
  }
  recording_ = saved.at("recording").get<bool>();
  phase_ = saved.at("phase").get<std::string>();
  window_start_ = saved.at("window_start").get<double>();
  window_time_ = saved.at("window_time").get<double>();
  force_time_ = force_time;
  body_normal_time_ = saved.at("body_normal_time").get<double>();
  peak_ = doubles(saved, "peak");
  peak_time_ = doubles(saved, "peak_time");
  error2_ = saved.at("error2").get<double>();
  reference2_ = saved.at("reference2").get<double>();
  // Absent from older checkpoints; null before the first checked sample.
  auto smallest = [&](const char* key) {
    const Json v = saved.value(key, Json());
    return v.is_number() ? v.get<double>() : std::numeric_limits<double>::infinity();
  };
  min_fill_ = smallest("min_fill");
  min_share_ = smallest("min_full_share");
  rows_ = saved.at("rows").get<std::size_t>();
  csv_.resume(saved.at("csv_bytes").get<std::uint64_t>());
  if (check_csv_) check_csv_->resume(saved.at("check_csv_bytes").get<std::uint64_t>());
}

// ---------------------------------------------------------------- centre of gravity

template <int Dim>
CentreOfGravitySampler<Dim>::CentreOfGravitySampler(const TankGeometryOf<Dim>& geometry,
                                                    double rho0, double every,
                                                    const std::filesystem::path& directory)
    : geometry_(geometry),
      rho0_(rho0),
      cog_csv_(
          directory / "cog.csv",
          [&] {
            std::string header = "t";
            for (int d = 0; d < Dim; ++d) header += std::string(",") + axis_names[d];
            for (const auto& name : geometry.compartment_names) {
              for (int d = 0; d < Dim; ++d) header += "," + name + "_" + axis_names[d];
            }
            return header;
          }(),
          every, "cog_csv_bytes"),
      compartments_csv_(directory / "compartments.csv", [&] {
        std::string header = "t";
        for (const auto& name : geometry.compartment_names)
          header += "," + name + "_mass," + name + "_fill";
        return header;
      }()) {}

template <int Dim>
Json CentreOfGravitySampler<Dim>::save_state() const {
  Json saved = {{"compartments_csv_bytes", compartments_csv_.bytes()}};
  cog_csv_.save(saved);
  return saved;
}

template <int Dim>
void CentreOfGravitySampler<Dim>::restore_state(const Json& saved) {
  cog_csv_.restore(saved);
  compartments_csv_.resume(saved.at("compartments_csv_bytes").get<std::uint64_t>());
}

template <int Dim>
void CentreOfGravitySampler<Dim>::begin_phase(const PhaseSpec& phase,
                                              const SimulationState<Dim>& state) {
  cog_csv_.begin_phase(phase.record, state.time);
  compartments_csv_.ensure_open();
}

template <int Dim>
void CentreOfGravitySampler<Dim>::after_step(const SimulationState<Dim>& state, const Vec<Dim>&) {
  if (!cog_csv_.due(state.time)) return;
  const BasicCompartmentTally<Dim> t = tally_compartments<Dim>(geometry_, state.fluid);
  const Vec<Dim> cog = t.total_moment / t.total_mass;
  std::ostream& cog_csv = cog_csv_.row();
  std::ostream& compartments_csv = compartments_csv_.row();
  cog_csv << state.time;
  for (int d = 0; d < Dim; ++d) cog_csv << ',' << cog[d];
  compartments_csv << state.time;
  for (std::size_t c = 0; c < t.mass.size(); ++c) {
    const Vec<Dim> local = t.mass[c] > 0.0
                               ? Vec<Dim>(t.moment[c] / t.mass[c])
                               : Vec<Dim>::Constant(std::numeric_limits<double>::quiet_NaN());
    for (int d = 0; d < Dim; ++d) cog_csv << ',' << local[d];
    compartments_csv << ',' << t.mass[c] << ',' << compartment_fill(geometry_, c, t.mass[c], rho0_);
  }
  cog_csv_.end_row();
  compartments_csv_.end_row();
}

// ---------------------------------------------------------------- surge front

template <int Dim>
double surge_front(const ParticleSet<Dim>& fluid, double dx) {
  // Sort-free: candidates from the right; accept the first with a close neighbour.
  std::vector<std::size_t> order(fluid.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return fluid.position[a].x() > fluid.position[b].x() ||
           (fluid.position[a].x() == fluid.position[b].x() && fluid.id[a] < fluid.id[b]);
  });
  const double reach2 = 4.0 * dx * dx;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Vec<Dim>& p = fluid.position[order[k]];
    for (std::size_t j = k + 1; j < order.size(); ++j) {
      const Vec<Dim>& q = fluid.position[order[j]];
      if (p.x() - q.x() > 2.0 * dx) break;
      if ((p - q).squaredNorm() < reach2) return p.x();
    }
  }
  return order.empty() ? 0.0 : fluid.position[order.front()].x();
}

template <int Dim>
SurgeFrontTracker<Dim>::SurgeFrontTracker(double dx, double every,
                                          const std::filesystem::path& directory)
    : dx_(dx), csv_(directory / "front.csv", "t,front_x,column_height", every) {}

template <int Dim>
Json SurgeFrontTracker<Dim>::save_state() const {
  Json saved = Json::object();
  csv_.save(saved);
  return saved;
}

template <int Dim>
void SurgeFrontTracker<Dim>::restore_state(const Json& saved) {
  csv_.restore(saved);
}

template <int Dim>
void SurgeFrontTracker<Dim>::begin_phase(const PhaseSpec& phase,
                                         const SimulationState<Dim>& state) {
  csv_.begin_phase(phase.record, state.time);
}

template <int Dim>
void SurgeFrontTracker<Dim>::after_step(const SimulationState<Dim>& state, const Vec<Dim>&) {
  if (!csv_.due(state.time)) return;
  const auto& f = state.fluid;
  double xmin = std::numeric_limits<double>::infinity();
  for (const auto& p : f.position) xmin = std::min(xmin, p.x());
  double column = 0.0;
  for (const auto& p : f.position) {
    if (p.x() <= xmin + 2.0 * dx_) column = std::max(column, p.y() + 0.5 * dx_);
  }
  csv_.row() << state.time << ',' << surge_front(f, dx_) + 0.5 * dx_ << ',' << column;
  csv_.end_row();
}

// ---------------------------------------------------------------- energy

template <int Dim>
Energy fluid_energy(const ParticleSet<Dim>& fluid, const Vec<Dim>& gravity) {
  Energy e;
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    e.kinetic += 0.5 * fluid.mass[i] * fluid.velocity[i].squaredNorm();
    e.potential -= fluid.mass[i] * gravity.dot(fluid.position[i]);
  }
  return e;
}

template <int Dim>
EnergyTracker<Dim>::EnergyTracker(const Vec<Dim>& gravity, double every,
                                  const std::filesystem::path& directory)
    : gravity_(gravity), csv_(directory / "energy.csv", "phase,t,kinetic,potential", every) {}

template <int Dim>
Json EnergyTracker<Dim>::save_state() const {
  Json saved = {{"phase", phase_},
                {"max_kinetic", max_kinetic_},
                {"last_kinetic", last_kinetic_},
                {"first_total", first_total_},
                {"last_total", last_total_},
                {"have_first", have_first_}};
  csv_.save(saved);
  return saved;
}

template <int Dim>
void EnergyTracker<Dim>::restore_state(const Json& saved) {
  phase_ = saved.at("phase").get<std::string>();
  max_kinetic_ = saved.at("max_kinetic").get<double>();
  last_kinetic_ = saved.at("last_kinetic").get<double>();
  first_total_ = saved.at("first_total").get<double>();
  last_total_ = saved.at("last_total").get<double>();
  have_first_ = saved.at("have_first").get<bool>();
  csv_.restore(saved);
}

template <int Dim>
void EnergyTracker<Dim>::begin_phase(const PhaseSpec& phase, const SimulationState<Dim>& state) {
  csv_.begin_phase(true, state.time);  // every phase
  phase_ = phase.name;
}

template <int Dim>
void EnergyTracker<Dim>::after_step(const SimulationState<Dim>& state, const Vec<Dim>&) {
  if (!csv_.due(state.time)) return;
  const Energy e = fluid_energy<Dim>(state.fluid, gravity_);
  csv_.row() << phase_ << ',' << state.time << ',' << e.kinetic << ',' << e.potential;
  csv_.end_row();
  max_kinetic_ = std::max(max_kinetic_, e.kinetic);
  last_kinetic_ = e.kinetic;
  if (!have_first_) first_total_ = e.kinetic + e.potential, have_first_ = true;
  last_total_ = e.kinetic + e.potential;
}

template <int Dim>
void EnergyTracker<Dim>::summarise(Json& summary) const {
  summary["energy"] = {{"max_kinetic_j", max_kinetic_},
                       {"final_kinetic_j", last_kinetic_},
                       {"total_change_j", last_total_ - first_total_}};
}

// ---------------------------------------------------------------- extremes

namespace {
Json peak_json(const ExtremePeak& p) {
  return {{"speed", p.speed},
          {"speed_time", p.speed_time},
          {"compression", p.compression},
          {"compression_time", p.compression_time},
          {"sound_speed", p.sound_speed},
          {"from", p.from}};
}
ExtremePeak peak_from(const Json& j) {
  return {j.at("speed").get<double>(),       j.at("speed_time").get<double>(),
          j.at("compression").get<double>(), j.at("compression_time").get<double>(),
          j.at("sound_speed").get<double>(), j.at("from").get<double>()};
}
template <int Dim>
void raise_peak(ExtremePeak& p, const SimulationState<Dim>& state) {
  // The c0 the speed is measured against is the one in force then (a phase may change it).
  if (state.step_speed > p.speed) {
    p.speed = state.step_speed, p.speed_time = state.time, p.sound_speed = state.sound_speed;
  }
  if (state.step_compression > p.compression) {
    p.compression = state.step_compression, p.compression_time = state.time;
  }
}
}  // namespace

template <int Dim>
ExtremesTracker<Dim>::ExtremesTracker(double every, const std::filesystem::path& directory)
    : every_(every),
      csv_(directory / "extremes.csv", "phase,t,max_speed,max_speed_over_c0,max_compression,min_dt",
           every) {}

template <int Dim>
void ExtremesTracker<Dim>::begin_phase(const PhaseSpec& phase, const SimulationState<Dim>& state) {
  csv_.begin_phase(true, state.time + every_);  // every phase, each window's end
  phase_ = phase.name;
  window_ = Peak{};
  window_.sound_speed = state.sound_speed;
  window_min_dt_ = 0.0;
  Peak phase_peak = window_;
  phase_peak.from = state.time;
  phases_.push_back({phase.name, phase_peak});
}

template <int Dim>
void ExtremesTracker<Dim>::after_step(const SimulationState<Dim>& state, const Vec<Dim>&) {
  if (phases_.empty()) return;
  raise_peak(window_, state);
  raise_peak(phases_.back().second, state);
  window_min_dt_ = window_min_dt_ > 0.0 ? std::min(window_min_dt_, state.dt) : state.dt;
  if (!csv_.due(state.time)) return;
  const double c0 = window_.sound_speed;
  csv_.row() << phase_ << ',' << state.time << ',' << window_.speed << ','
             << (c0 > 0.0 ? window_.speed / c0 : 0.0) << ',' << window_.compression << ','
             << window_min_dt_;
  csv_.end_row();
  window_ = Peak{};
  window_.sound_speed = state.sound_speed;
  window_min_dt_ = 0.0;
}

template <int Dim>
void ExtremesTracker<Dim>::summarise(Json& summary) const {
  // Into the report of the finished phase of the same name (in order: a tracker added on a
  // restart knows only the phases since), and the phase in progress apart.
  Json& reports = summary["phases"];
  std::size_t next_report = 0;
  for (const auto& [name, peak] : phases_) {
    Json extremes = {
        {"max_speed", peak.speed},
        {"max_speed_time", peak.speed_time},
        {"max_speed_over_c0", peak.sound_speed > 0.0 ? peak.speed / peak.sound_speed : 0.0},
        {"max_compression", peak.compression},
        {"max_compression_time", peak.compression_time}};
    if (peak.from > 0.0) extremes["tracked_from_time"] = peak.from;
    while (reports.is_array() && next_report < reports.size() &&
           reports[next_report].value("name", std::string()) != name) {
      ++next_report;
    }
    if (reports.is_array() && next_report < reports.size()) {
      reports[next_report++]["extremes"] = extremes;
    } else {
      summary["phase_in_progress_extremes"] = extremes;
    }
  }
}

template <int Dim>
Json ExtremesTracker<Dim>::save_state() const {
  Json phases = Json::array();
  for (const auto& [name, peak] : phases_)
    phases.push_back({{"name", name}, {"peak", peak_json(peak)}});
  Json saved = {{"phase", phase_},
                {"window", peak_json(window_)},
                {"window_min_dt", window_min_dt_},
                {"phases", phases}};
  csv_.save(saved);
  return saved;
}

template <int Dim>
void ExtremesTracker<Dim>::restore_state(const Json& saved) {
  phase_ = saved.at("phase").get<std::string>();
  window_ = peak_from(saved.at("window"));
  window_min_dt_ = saved.at("window_min_dt").get<double>();
  phases_.clear();
  for (const auto& p : saved.at("phases"))
    phases_.push_back({p.at("name").get<std::string>(), peak_from(p.at("peak"))});
  csv_.restore(saved);
}

// ---------------------------------------------------------------- kernel samples at points

namespace {
// Midpoint rule on a grid over the support's square (cube): the kernel's share inside the tank
// and in view of the point, over its share on the whole grid (so that an open support gives 1).
template <int Dim>
double visible_kernel_share(const TankGeometryOf<Dim>& geometry, const PeriodicBox<Dim>& box,
                            const Kernel<Dim>& kernel, double support, const Vec<Dim>& point) {
  constexpr int n = Dim == 2 ? 64 : 16;
  const double step = 2.0 * support / n;
  double seen = 0.0, all = 0.0;
  std::visit(
      [&](const auto& w) {
        const int cells = Dim == 2 ? n * n : n * n * n;
        for (int c = 0; c < cells; ++c) {
          Vec<Dim> offset;
          for (int d = 0, rest = c; d < Dim; ++d, rest /= n)
            offset[d] = -support + (rest % n + 0.5) * step;
          const double weight = w.value(offset.norm());
          if (weight <= 0.0) continue;
          all += weight;
          const Vec<Dim> q = point + offset;
          if (geometry.inside(box.wrap(q)) && !geometry.rib_between(point, q)) seen += weight;
        }
      },
      kernel);
  return all > 0.0 ? seen / all : 0.0;
}
}  // namespace

template <int Dim>
KernelSampler<Dim>::KernelSampler(const TankGeometryOf<Dim>& geometry, const ModelParameters& model,
                                  const PeriodicBox<Dim>& box, std::vector<Vec<Dim>> points)
    : geometry_(geometry),
      kernel_(make_kernel<Dim>(model.kernel, model.h)),
      support_(model.support()),
      box_(box),
      points_(std::move(points)) {
  cells_.set_periodic(box_);
  for (const auto& x : points_) {
    share_.push_back(visible_kernel_share<Dim>(geometry_, box_, kernel_, support_, x));
    near_rib_.push_back(geometry_.distance_to_ribs(x) < support_);
  }
}

template <int Dim>
void KernelSampler<Dim>::index(const ParticleSet<Dim>& fluid) {
  if (fluid.size() > 0) cells_.build(fluid.position, support_);
}

template <int Dim>
ProbeReading KernelSampler<Dim>::read(const ParticleSet<Dim>& fluid, std::size_t k) const {
  ProbeReading reading;
  if (fluid.size() == 0) return reading;
  const double support2 = support_ * support_;
  const Vec<Dim>& x = points_[k];
  double sum_w = 0.0, sum_pw = 0.0;
  std::visit(
      [&](const auto& kernel) {
        cells_.for_each_candidate(x, [&](Index b) {
          const Vec<Dim> r = box_.displacement(fluid.position[b], x);
          const double r2 = r.squaredNorm();
          if (r2 >= support2) return;
          if (near_rib_[k] && geometry_.rib_between(x, Vec<Dim>(x + r))) return;
          const double w = kernel.value(std::sqrt(r2)) * fluid.mass[b] / fluid.density[b];
          sum_w += w;
          sum_pw += w * fluid.pressure[b];
        });
      },
      kernel_);
  reading.kernel_sum = sum_w;
  reading.wet_fraction = share_[k] > 0.0 ? sum_w / share_[k] : 0.0;
  reading.wet = reading.wet_fraction >= wet_threshold;
  reading.pressure = reading.wet ? sum_pw / sum_w : 0.0;
  return reading;
}

// ---------------------------------------------------------------- pressure probes

namespace {
template <int Dim>
std::vector<Vec<Dim>> probe_points(const std::vector<ProbeSpec>& probes) {
  std::vector<Vec<Dim>> out;
  for (const auto& p : probes) out.push_back(p.template at<Dim>());
  return out;
}

template <class Named>
std::string csv_header(const std::vector<Named>& columns) {
  std::string header = "t";
  for (const auto& c : columns) header += "," + c.name;
  return header;
}

template <class Named>
std::vector<std::string> names_of(const std::vector<Named>& columns) {
  std::vector<std::string> names;
  for (const auto& c : columns) names.push_back(c.name);
  return names;
}
}  // namespace

template <int Dim>
BasicPressureProbes<Dim>::BasicPressureProbes(const TankGeometryOf<Dim>& geometry,
                                              const ModelParameters& model,
                                              const PeriodicBox<Dim>& box,
                                              std::vector<ProbeSpec> probes, double every,
                                              const std::filesystem::path& directory)
    : probes_(std::move(probes)),
      sampler_(geometry, model, box, probe_points<Dim>(probes_)),
      csv_(directory / "probes.csv", csv_header(probes_), every) {
  wet_samples_.assign(probes_.size(), 0);
  peak_.assign(probes_.size(), 0.0);
  peak_time_.assign(probes_.size(), 0.0);
}

template <int Dim>
std::vector<ProbeReading> BasicPressureProbes<Dim>::read(const ParticleSet<Dim>& fluid) {
  std::vector<ProbeReading> out(probes_.size());
  sampler_.index(fluid);
  for (std::size_t k = 0; k < probes_.size(); ++k) out[k] = sampler_.read(fluid, k);
  return out;
}

template <int Dim>
void BasicPressureProbes<Dim>::begin_phase(const PhaseSpec& phase,
                                           const SimulationState<Dim>& state) {
  csv_.begin_phase(phase.record, state.time);
}

template <int Dim>
void BasicPressureProbes<Dim>::after_step(const SimulationState<Dim>& state, const Vec<Dim>&) {
  if (!csv_.due(state.time)) return;
  const std::vector<ProbeReading> readings = read(state.fluid);
  std::ostream& csv = csv_.row();
  csv << state.time;
  for (std::size_t k = 0; k < readings.size(); ++k) {
    const double p = readings[k].pressure;
    csv << ',' << p;
    if (readings[k].wet) ++wet_samples_[k];
    if (std::abs(p) > std::abs(peak_[k])) peak_[k] = p, peak_time_[k] = state.time;
  }
  csv_.end_row();
  ++samples_;
}

template <int Dim>
void BasicPressureProbes<Dim>::summarise(Json& summary) const {
  Json probes = Json::object();
  for (std::size_t k = 0; k < probes_.size(); ++k) {
    probes[probes_[k].name] = {{"peak_pressure_pa", peak_[k]},
                               {"time_s", peak_time_[k]},
                               {"wet_samples", wet_samples_[k]}};
  }
  summary["probes"] = probes;
  summary["probe_samples"] = samples_;
}

template <int Dim>
Json BasicPressureProbes<Dim>::save_state() const {
  Json saved = {{"names", names_of(probes_)},
                {"samples", samples_},
                {"wet_samples", wet_samples_},
                {"peak", peak_},
                {"peak_time", peak_time_}};
  csv_.save(saved);
  return saved;
}

namespace {
// Other columns than the checkpoint's (e.g. probes added for the gust after a settle): their
// history starts here, in a fresh file. Returns whether the saved state applies.
bool restore_same_columns(const Json& saved, const std::vector<std::string>& names,
                          PeriodicHistory& csv) {
  if (saved.at("names").get<std::vector<std::string>>() == names) return true;
  Json fresh = saved;
  fresh["csv_bytes"] = 0;
  csv.restore(fresh);
  return false;
}
}  // namespace

template <int Dim>
void BasicPressureProbes<Dim>::restore_state(const Json& saved) {
  if (!restore_same_columns(saved, names_of(probes_), csv_)) return;
  samples_ = saved.at("samples").get<std::uint64_t>();
  wet_samples_ = saved.at("wet_samples").get<std::vector<std::uint64_t>>();
  peak_ = doubles(saved, "peak");
  peak_time_ = doubles(saved, "peak_time");
  csv_.restore(saved);
}

// ---------------------------------------------------------------- water-height gauges

namespace {
template <int Dim>
std::vector<Vec<Dim>> gauge_points(const TankGeometryOf<Dim>& geometry,
                                   const std::vector<GaugeSpec>& gauges, double step,
                                   std::size_t per_gauge) {
  Vec<Dim> lower, upper;
  geometry.bounds(lower, upper);
  std::vector<Vec<Dim>> out;
  for (const GaugeSpec& g : gauges) {
    for (std::size_t k = 0; k < per_gauge; ++k) {
      Vec<Dim> p = Vec<Dim>::Zero();
      p.x() = g.x;
      p.y() = lower.y() + (static_cast<double>(k) + 0.5) * step;
      if constexpr (Dim == 3) p.z() = g.z;
      out.push_back(p);
    }
  }
  return out;
}

template <int Dim>
std::size_t gauge_point_count(const TankGeometryOf<Dim>& geometry, double step) {
  Vec<Dim> lower, upper;
  geometry.bounds(lower, upper);
  return static_cast<std::size_t>(std::ceil((upper.y() - lower.y()) / step));
}
}  // namespace

template <int Dim>
HeightGauges<Dim>::HeightGauges(const TankGeometryOf<Dim>& geometry, const ModelParameters& model,
                                const PeriodicBox<Dim>& box, std::vector<GaugeSpec> gauges,
                                double every, const std::filesystem::path& directory)
    : gauges_(std::move(gauges)),
      step_(0.5 * model.dx),
      points_per_gauge_(gauge_point_count<Dim>(geometry, step_)),
      sampler_(geometry, model, box,
               gauge_points<Dim>(geometry, gauges_, step_, points_per_gauge_)),
      csv_(directory / "gauges.csv", csv_header(gauges_), every) {
  peak_.assign(gauges_.size(), 0.0);
  peak_time_.assign(gauges_.size(), 0.0);
}

template <int Dim>
std::vector<double> HeightGauges<Dim>::read(const ParticleSet<Dim>& fluid) {
  sampler_.index(fluid);
  std::vector<double> heights(gauges_.size(), 0.0);
  for (std::size_t g = 0; g < gauges_.size(); ++g) {
    // Up from the floor to the first dry sample; between it and the last wet one the wet
    // fraction is taken as linear.
    double below_y = 0.0, below_f = 0.0;
    for (std::size_t k = 0; k < points_per_gauge_; ++k) {
      const double y = (static_cast<double>(k) + 0.5) * step_;
      const double f = sampler_.read(fluid, g * points_per_gauge_ + k).wet_fraction;
      if (f < KernelSampler<Dim>::wet_threshold) {
        if (k > 0)
          heights[g] = below_y + (y - below_y) * (below_f - KernelSampler<Dim>::wet_threshold) /
                                     (below_f - f);
        break;
      }
      below_y = y, below_f = f;
      if (k + 1 == points_per_gauge_) heights[g] = y + 0.5 * step_;  // wet to the roof
    }
  }
  return heights;
}

template <int Dim>
void HeightGauges<Dim>::begin_phase(const PhaseSpec& phase, const SimulationState<Dim>& state) {
  csv_.begin_phase(phase.record, state.time);
}

template <int Dim>
void HeightGauges<Dim>::after_step(const SimulationState<Dim>& state, const Vec<Dim>&) {
  if (!csv_.due(state.time)) return;
  const std::vector<double> heights = read(state.fluid);
  std::ostream& csv = csv_.row();
  csv << state.time;
  for (std::size_t g = 0; g < heights.size(); ++g) {
    csv << ',' << heights[g];
    if (heights[g] > peak_[g]) peak_[g] = heights[g], peak_time_[g] = state.time;
  }
  csv_.end_row();
}

template <int Dim>
void HeightGauges<Dim>::summarise(Json& summary) const {
  Json gauges = Json::object();
  for (std::size_t g = 0; g < gauges_.size(); ++g)
    gauges[gauges_[g].name] = {{"peak_height_m", peak_[g]}, {"time_s", peak_time_[g]}};
  summary["gauges"] = gauges;
}

template <int Dim>
Json HeightGauges<Dim>::save_state() const {
  Json saved = {{"names", names_of(gauges_)}, {"peak", peak_}, {"peak_time", peak_time_}};
  csv_.save(saved);
  return saved;
}

template <int Dim>
void HeightGauges<Dim>::restore_state(const Json& saved) {
  if (!restore_same_columns(saved, names_of(gauges_), csv_)) return;
  peak_ = doubles(saved, "peak");
  peak_time_ = doubles(saved, "peak_time");
  csv_.restore(saved);
}

template class SurgeFrontTracker<2>;
template class SurgeFrontTracker<3>;
template double surge_front<2>(const ParticleSet<2>&, double);
template double surge_front<3>(const ParticleSet<3>&, double);
template class KernelSampler<2>;
template class KernelSampler<3>;
template class BasicPressureProbes<2>;
template class BasicPressureProbes<3>;
template class HeightGauges<2>;
template class HeightGauges<3>;

// ---------------------------------------------------------------- hydrostatic profile

double tait_hydrostatic_pressure(double rho0, double sound_speed, double gravity, double depth) {
  if (!(sound_speed > 0.0)) return rho0 * gravity * depth;
  // dP/dd = g rho(P), rho = rho0 (1 + P / P0)^(1/7): (1 + P/P0)^(6/7) = 1 + 6 rho0 g d / (7 P0).
  const double p0 = rho0 * sound_speed * sound_speed / 7.0;
  return p0 * (std::pow(1.0 + 6.0 * rho0 * gravity * depth / (7.0 * p0), 7.0 / 6.0) - 1.0);
}

template <int Dim>
std::vector<ProfileBin> pressure_profile(const TankGeometryOf<Dim>& geometry,
                                         const ParticleSet<Dim>& fluid, double rho0, double gravity,
                                         double h, int bins, double sound_speed) {
  double surface = -std::numeric_limits<double>::infinity(), bottom = -surface;
  for (const auto& p : fluid.position) {
    surface = std::max(surface, p.y());
    bottom = std::min(bottom, p.y());
  }
  // Mean spacing of the top row is about the lattice's dx (masses are rho0 dx^Dim); the free
  // surface lies half of it above.
  std::vector<ProfileBin> out(static_cast<std::size_t>(bins));
  if (fluid.size() == 0) return out;
  const double dx_estimate = std::pow(fluid.mass[0] / rho0, 1.0 / Dim);
  // The still level from the top row's mean height, not its highest particle: after
  // hydrostatic_kc's settle the highest stands about 0.06 mm above the row's mean at dx = 5 and
  // 10 mm alike (a ripple, not a fraction of dx), which put a resolution-independent -0.13 %
  // into the top bin.
  double top_row = 0.0;
  std::size_t in_top_row = 0;
  for (const auto& p : fluid.position) {
    if (p.y() > surface - 0.5 * dx_estimate) top_row += p.y(), ++in_top_row;
  }
  surface = top_row / static_cast<double>(in_top_row) + 0.5 * dx_estimate;
  const double low = bottom + 3.0 * h, high = surface - 3.0 * h;
  if (high <= low) return out;
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    const Vec<Dim>& p = fluid.position[i];
    if (p.y() < low || p.y() >= high || geometry.distance_to_walls(p) < 3.0 * h) continue;
    const auto b =
        static_cast<std::size_t>(std::clamp((p.y() - low) / (high - low) * bins, 0.0, bins - 1.0));
    out[b].y += p.y();
    out[b].pressure += fluid.pressure[i];
    out[b].count += 1;
  }
  for (auto& b : out) {
    if (b.count == 0) continue;
    b.y /= static_cast<double>(b.count);
    b.pressure /= static_cast<double>(b.count);
    b.hydrostatic = tait_hydrostatic_pressure(rho0, sound_speed, gravity, surface - b.y);
  }
  return out;
}

template std::vector<ProfileBin> pressure_profile<2>(const TankGeometry&, const ParticleSet<2>&,
                                                     double, double, double, int, double);
template std::vector<ProfileBin> pressure_profile<3>(const TankGeometry3&, const ParticleSet<3>&,
                                                     double, double, double, int, double);

template <int Dim>
PressureProfile<Dim>::PressureProfile(const TankGeometryOf<Dim>& geometry, double rho0,
                                      double gravity, double h, int bins,
                                      const std::filesystem::path& directory)
    : geometry_(geometry),
      rho0_(rho0),
      gravity_(gravity),
      h_(h),
      bins_(bins),
      file_(directory / "profile.csv") {}

template <int Dim>
void PressureProfile<Dim>::end_phase(const SimulationState<Dim>& state) {
  const auto bins =
      pressure_profile<Dim>(geometry_, state.fluid, rho0_, gravity_, h_, bins_, state.sound_speed);
  std::ostringstream out;
  out.precision(9);
  out << "y,pressure,hydrostatic,particles\n";
  worst_deviation_ = 0.0;
  for (const auto& b : bins) {
    if (b.count == 0) continue;
    out << b.y << ',' << b.pressure << ',' << b.hydrostatic << ',' << b.count << '\n';
    worst_deviation_ =
        std::max(worst_deviation_, std::abs(b.pressure - b.hydrostatic) / b.hydrostatic);
  }
  write_file_atomically(file_, out.str());
}

template <int Dim>
void PressureProfile<Dim>::summarise(Json& summary) const {
  summary["hydrostatic_profile_max_relative_deviation"] = worst_deviation_;
}

template class PressureProfile<2>;
template class PressureProfile<3>;
template class SkinPressureSampler<2>;
template class SkinPressureSampler<3>;
template class CentreOfGravitySampler<2>;
template class CentreOfGravitySampler<3>;
template class EnergyTracker<2>;
template class EnergyTracker<3>;
template class ExtremesTracker<2>;
template class ExtremesTracker<3>;
template Energy fluid_energy<2>(const ParticleSet<2>&, const Vec<2>&);
template Energy fluid_energy<3>(const ParticleSet<3>&, const Vec<3>&);

}  // namespace sloshsph
