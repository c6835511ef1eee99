#include "sloshsph/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace sloshsph {
namespace {

std::ofstream open_csv(const std::filesystem::path& file) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot write " + file.string());
  out.precision(9);
  return out;
}

}  // namespace

CompartmentTally tally_compartments(const TankGeometry& geometry, const ParticleSet<2>& fluid) {
  CompartmentTally t;
  const std::size_t n = geometry.compartment_count();
  t.mass.assign(n, 0.0);
  t.moment.assign(n, Point2::Zero());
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

// ---------------------------------------------------------------- skin pressures

SkinPressureSampler::SkinPressureSampler(const TankGeometry& geometry, std::vector<SkinSegment> segments,
                                         double every, const std::filesystem::path& directory,
                                         const std::string& analytic_compartment)
    : geometry_(geometry), segments_(std::move(segments)), every_(every) {
  csv_ = open_csv(directory / "pressures.csv");
  csv_ << "t";
  for (const auto& s : segments_) csv_ << ',' << s.name;
  csv_ << '\n';
  for (std::size_t c = 0; c < geometry.compartment_count(); ++c) {
    if (geometry.compartment_names[c] == analytic_compartment) check_compartment_ = static_cast<int>(c);
  }
  if (check_compartment_ >= 0) {
    check_csv_ = open_csv(directory / "analytic_check.csv");
    check_csv_ << "t,computed,analytic\n";
  }
  force_time_.assign(segments_.size(), 0.0);
  peak_.assign(segments_.size(), 0.0);
  peak_time_.assign(segments_.size(), 0.0);
}

void SkinPressureSampler::begin_phase(const PhaseSpec& phase, const SimulationState<2>& state) {
  recording_ = phase.record;
  phase_ = phase.name;
  window_start_ = state.time;
  window_time_ = 0.0;
  std::fill(force_time_.begin(), force_time_.end(), 0.0);
  body_normal_time_ = 0.0;
}

void SkinPressureSampler::after_step(const SimulationState<2>& state, const Point2& body_force) {
  if (!recording_) return;
  const auto& walls = state.walls;
  const double dt = state.dt;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const int s = walls.segment[w];
    if (s < 0) continue;
    // The fluid pushes the wall outwards: against the inward normal.
    force_time_[static_cast<std::size_t>(s)] -= dt * walls.wall_force[w].dot(walls.normal[w]);
  }
  body_normal_time_ += dt * body_force.y();
  window_time_ += dt;
  if (state.time - window_start_ >= every_ * (1.0 - 1e-9)) write_row(state);
}

void SkinPressureSampler::write_row(const SimulationState<2>& state) {
  const double t = state.time;
  csv_ << t;
  std::vector<double> pressure(segments_.size(), 0.0);
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    pressure[s] = segments_[s].length > 0.0 ? force_time_[s] / (window_time_ * segments_[s].length) : 0.0;
    csv_ << ',' << pressure[s];
    if (std::abs(pressure[s]) > std::abs(peak_[s])) {
      peak_[s] = pressure[s];
      peak_time_[s] = t;
    }
  }
  csv_ << '\n';
  csv_.flush();
  if (check_compartment_ >= 0) {
    const std::size_t c = static_cast<std::size_t>(check_compartment_);
    const double computed = pressure[2 * c + 1] - pressure[2 * c];
    const double mass = tally_compartments(geometry_, state.fluid).mass[c];
    const double normal_acceleration = -body_normal_time_ / window_time_;
    const double analytic = mass * normal_acceleration / geometry_.compartment_width(c);
    check_csv_ << t << ',' << computed << ',' << analytic << '\n';
    check_csv_.flush();
    error2_ += (computed - analytic) * (computed - analytic);
    reference2_ += analytic * analytic;
  }
  ++rows_;
  window_start_ = t;
  window_time_ = 0.0;
  std::fill(force_time_.begin(), force_time_.end(), 0.0);
  body_normal_time_ = 0.0;
}

double SkinPressureSampler::analytic_relative_l2() const {
  return reference2_ > 0.0 ? std::sqrt(error2_ / reference2_) : std::numeric_limits<double>::quiet_NaN();
}

void SkinPressureSampler::summarise(Json& summary) const {
  Json peaks = Json::object();
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    peaks[segments_[s].name] = {{"peak_pressure_pa", peak_[s]}, {"time_s", peak_time_[s]}};
  }
  summary["peak_skin_pressure"] = peaks;
  summary["pressure_samples"] = rows_;
  if (check_compartment_ >= 0) {
    summary["analytic_check"] = {{"compartment", geometry_.compartment_names[static_cast<std::size_t>(check_compartment_)]},
                                 {"relative_l2_error", analytic_relative_l2()}};
  }
}

// ---------------------------------------------------------------- centre of gravity

CentreOfGravitySampler::CentreOfGravitySampler(const TankGeometry& geometry, double rho0, double every,
                                               const std::filesystem::path& directory)
    : geometry_(geometry), rho0_(rho0), every_(every) {
  for (std::size_t c = 0; c < geometry.compartment_count(); ++c) {
    areas_.push_back(std::abs(polygon_area(geometry.compartment_outline(c))));
  }
  cog_csv_ = open_csv(directory / "cog.csv");
  compartments_csv_ = open_csv(directory / "compartments.csv");
  cog_csv_ << "t,x,y";
  compartments_csv_ << "t";
  for (const auto& name : geometry.compartment_names) {
    cog_csv_ << ',' << name << "_x," << name << "_y";
    compartments_csv_ << ',' << name << "_mass," << name << "_fill";
  }
  cog_csv_ << '\n';
  compartments_csv_ << '\n';
}

void CentreOfGravitySampler::begin_phase(const PhaseSpec& phase, const SimulationState<2>& state) {
  recording_ = phase.record;
  next_ = state.time;
}

void CentreOfGravitySampler::after_step(const SimulationState<2>& state, const Point2&) {
  if (!recording_ || state.time < next_ - 1e-9 * every_) return;
  next_ += every_ * std::max(1.0, std::floor((state.time - next_) / every_ + 1.0));
  const CompartmentTally t = tally_compartments(geometry_, state.fluid);
  const Point2 cog = t.total_moment / t.total_mass;
  cog_csv_ << state.time << ',' << cog.x() << ',' << cog.y();
  compartments_csv_ << state.time;
  for (std::size_t c = 0; c < t.mass.size(); ++c) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const Point2 local = t.mass[c] > 0.0 ? Point2(t.moment[c] / t.mass[c]) : Point2(nan, nan);
    cog_csv_ << ',' << local.x() << ',' << local.y();
    compartments_csv_ << ',' << t.mass[c] << ',' << t.mass[c] / rho0_ / areas_[c];
  }
  cog_csv_ << '\n';
  compartments_csv_ << '\n';
}

// ---------------------------------------------------------------- surge front

double surge_front(const ParticleSet<2>& fluid, double dx) {
  // Sort-free: candidates from the right; accept the first with a close neighbour.
  std::vector<std::size_t> order(fluid.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return fluid.position[a].x() > fluid.position[b].x() ||
           (fluid.position[a].x() == fluid.position[b].x() && fluid.id[a] < fluid.id[b]);
  });
  const double reach2 = 4.0 * dx * dx;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Point2& p = fluid.position[order[k]];
    for (std::size_t j = k + 1; j < order.size(); ++j) {
      const Point2& q = fluid.position[order[j]];
      if (p.x() - q.x() > 2.0 * dx) break;
      if ((p - q).squaredNorm() < reach2) return p.x();
    }
  }
  return order.empty() ? 0.0 : fluid.position[order.front()].x();
}

SurgeFrontTracker::SurgeFrontTracker(double dx, double every, const std::filesystem::path& directory)
    : dx_(dx), every_(every) {
  csv_ = open_csv(directory / "front.csv");
  csv_ << "t,front_x,column_height\n";
}

void SurgeFrontTracker::begin_phase(const PhaseSpec& phase, const SimulationState<2>& state) {
  recording_ = phase.record;
  next_ = state.time;
}

void SurgeFrontTracker::after_step(const SimulationState<2>& state, const Point2&) {
  if (!recording_ || state.time < next_ - 1e-9 * every_) return;
  next_ += every_ * std::max(1.0, std::floor((state.time - next_) / every_ + 1.0));
  const auto& f = state.fluid;
  double xmin = std::numeric_limits<double>::infinity();
  for (const auto& p : f.position) xmin = std::min(xmin, p.x());
  double column = 0.0;
  for (const auto& p : f.position) {
    if (p.x() <= xmin + 2.0 * dx_) column = std::max(column, p.y() + 0.5 * dx_);
  }
  csv_ << state.time << ',' << surge_front(f, dx_) + 0.5 * dx_ << ',' << column << '\n';
  csv_.flush();
}

// ---------------------------------------------------------------- energy

Energy fluid_energy(const ParticleSet<2>& fluid, const Point2& gravity) {
  Energy e;
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    e.kinetic += 0.5 * fluid.mass[i] * fluid.velocity[i].squaredNorm();
    e.potential -= fluid.mass[i] * gravity.dot(fluid.position[i]);
  }
  return e;
}

EnergyTracker::EnergyTracker(const Point2& gravity, double every, const std::filesystem::path& directory)
    : gravity_(gravity), every_(every) {
  csv_ = open_csv(directory / "energy.csv");
  csv_ << "phase,t,kinetic,potential\n";
}

void EnergyTracker::begin_phase(const PhaseSpec& phase, const SimulationState<2>& state) {
  phase_ = phase.name;
  next_ = state.time;
}

void EnergyTracker::after_step(const SimulationState<2>& state, const Point2&) {
  if (state.time < next_ - 1e-9 * every_) return;
  next_ += every_ * std::max(1.0, std::floor((state.time - next_) / every_ + 1.0));
  const Energy e = fluid_energy(state.fluid, gravity_);
  csv_ << phase_ << ',' << state.time << ',' << e.kinetic << ',' << e.potential << '\n';
  max_kinetic_ = std::max(max_kinetic_, e.kinetic);
  last_kinetic_ = e.kinetic;
  if (!have_first_) first_total_ = e.kinetic + e.potential, have_first_ = true;
  last_total_ = e.kinetic + e.potential;
}

void EnergyTracker::summarise(Json& summary) const {
  summary["energy"] = {{"max_kinetic_j", max_kinetic_}, {"final_kinetic_j", last_kinetic_},
                       {"total_change_j", last_total_ - first_total_}};
}

// ---------------------------------------------------------------- hydrostatic profile

std::vector<ProfileBin> pressure_profile(const TankGeometry& geometry, const ParticleSet<2>& fluid,
                                         double rho0, double gravity, double h, int bins) {
  double surface = -std::numeric_limits<double>::infinity(), bottom = -surface;
  for (const auto& p : fluid.position) {
    surface = std::max(surface, p.y());
    bottom = std::min(bottom, p.y());
  }
  // Mean spacing of the top row is about dx = h / 1.3; the free surface lies half of it above.
  std::vector<ProfileBin> out(static_cast<std::size_t>(bins));
  if (fluid.size() == 0) return out;
  const double dx_estimate = std::sqrt(fluid.mass[0] / fluid.density[0]);
  surface += 0.5 * dx_estimate;
  const double low = bottom + 3.0 * h, high = surface - 3.0 * h;
  if (high <= low) return out;
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    const Point2& p = fluid.position[i];
    if (p.y() < low || p.y() >= high || geometry.distance_to_walls(p) < 3.0 * h) continue;
    const auto b = static_cast<std::size_t>(std::clamp((p.y() - low) / (high - low) * bins, 0.0, bins - 1.0));
    out[b].y += p.y();
    out[b].pressure += fluid.pressure[i];
    out[b].count += 1;
  }
  for (auto& b : out) {
    if (b.count == 0) continue;
    b.y /= static_cast<double>(b.count);
    b.pressure /= static_cast<double>(b.count);
    b.hydrostatic = rho0 * gravity * (surface - b.y);
  }
  return out;
}

PressureProfile::PressureProfile(const TankGeometry& geometry, double rho0, double gravity, double h,
                                 int bins, const std::filesystem::path& directory)
    : geometry_(geometry), rho0_(rho0), gravity_(gravity), h_(h), bins_(bins), file_(directory / "profile.csv") {}

void PressureProfile::end_phase(const SimulationState<2>& state) {
  const auto bins = pressure_profile(geometry_, state.fluid, rho0_, gravity_, h_, bins_);
  std::ofstream out = open_csv(file_);
  out << "y,pressure,hydrostatic,particles\n";
  worst_deviation_ = 0.0;
  for (const auto& b : bins) {
    if (b.count == 0) continue;
    out << b.y << ',' << b.pressure << ',' << b.hydrostatic << ',' << b.count << '\n';
    worst_deviation_ = std::max(worst_deviation_, std::abs(b.pressure - b.hydrostatic) / b.hydrostatic);
  }
}

void PressureProfile::summarise(Json& summary) const {
  summary["hydrostatic_profile_max_relative_deviation"] = worst_deviation_;
}

}  // namespace sloshsph
