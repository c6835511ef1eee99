#include "sloshsph/run.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace sloshsph {
namespace {

Eigen::Vector3d lift(const Point2& p) {
  return Eigen::Vector3d(p.x(), p.y(), 0.0);
}

SceneInfo describe_scene(const CaseSpec& spec) {
  SceneInfo s;
  s.dim = 2;
  s.case_name = spec.name;
  const auto& g = spec.geometry;
  std::vector<Eigen::Vector3d> outline;
  for (const auto& p : g.outline) outline.push_back(lift(p));
  outline.push_back(lift(g.outline.front()));
  s.wall_polylines.push_back(outline);
  for (const auto& rib : g.ribs) {
    std::vector<Eigen::Vector3d> line;
    for (const auto& p : rib) line.push_back(lift(p));
    s.wall_polylines.push_back(line);
  }
  for (std::size_t c = 0; c < g.compartment_count(); ++c) {
    CompartmentInfo info;
    info.name = g.compartment_names[c];
    Point2 lower = Point2::Constant(1e300), upper = Point2::Constant(-1e300);
    for (const auto& p : g.compartment_outline(c)) {
      info.outline.push_back(lift(p));
      lower = lower.cwiseMin(p);
      upper = upper.cwiseMax(p);
    }
    info.lower = lift(lower);
    info.upper = lift(upper);
    s.compartments.push_back(info);
  }
  Point2 lower, upper;
  g.bounds(lower, upper);
  s.domain_lower = lift(lower);
  s.domain_upper = lift(upper);
  return s;
}

// The wing box for viz: its twelve edges and each rib's section outline as polylines, and each
// compartment's bounding box with its x-y side (z = 0) as the outline.
SceneInfo describe_scene_3d(const CaseSpec& spec) {
  SceneInfo s;
  s.dim = 3;
  s.case_name = spec.name;
  const TankGeometry3& g = spec.geometry3;
  const WingBoxSpec& box = g.box;
  auto section = [&](double x) {
    return std::vector<Eigen::Vector3d>{{x, 0.0, 0.0},
                                        {x, box.height_at(x), 0.0},
                                        {x, box.height_at(x), box.chord_at(x)},
                                        {x, 0.0, box.chord_at(x)},
                                        {x, 0.0, 0.0}};
  };
  const auto root = section(0.0), tip = section(box.span);
  s.wall_polylines.push_back(root);
  s.wall_polylines.push_back(tip);
  for (std::size_t k = 0; k < 4; ++k) s.wall_polylines.push_back({root[k], tip[k]});
  for (std::size_t r = 1; r + 1 < g.stations.size(); ++r)
    s.wall_polylines.push_back(section(g.stations[r]));
  s.mid_chord = {{0.0, 0.0, 0.5 * box.root_chord}, {box.span, 0.0, 0.5 * box.tip_chord}};
  for (const BoxFace face : {BoxFace::lower_skin, BoxFace::upper_skin, BoxFace::front_spar,
                             BoxFace::rear_spar, BoxFace::root, BoxFace::tip}) {
    if (box.periodic_chord && (face == BoxFace::front_spar || face == BoxFace::rear_spar)) continue;
    const auto corners = face_corners(box, face, 0.0, box.span);
    s.wall_faces.push_back({corners.begin(), corners.end()});
    s.wall_face_normals.push_back(
        (corners[1] - corners[0]).cross(corners[3] - corners[0]).normalized());
  }
  // Obstacles: their edges, and their faces with the normal toward the fluid (outward), so
  // that the faces seen from the camera are drawn as the tank's far faces are.
  for (const SolidBlock& o : box.obstacles) {
    auto corner = [&](int k) { return box_corner(o.lower, o.upper, k); };
    for (int k = 0; k < 8; ++k) {
      for (const int bit : {1, 2, 4}) {
        if (!(k & bit)) s.wall_polylines.push_back({corner(k), corner(k | bit)});
      }
    }
    for (int axis = 0; axis < 3; ++axis) {
      const int u = 1 << ((axis + 1) % 3), v = 1 << ((axis + 2) % 3), a = 1 << axis;
      for (const int side : {0, a}) {
        s.wall_faces.push_back(
            {corner(side), corner(side | u), corner(side | u | v), corner(side | v)});
        s.wall_face_normals.push_back((side ? 1.0 : -1.0) * Eigen::Vector3d::Unit(axis));
      }
    }
  }
  for (std::size_t c = 0; c < g.compartment_count(); ++c) {
    CompartmentInfo info;
    info.name = g.compartment_names[c];
    const double x0 = g.stations[c], x1 = g.stations[c + 1];
    info.outline = {
        {x0, 0.0, 0.0}, {x1, 0.0, 0.0}, {x1, box.height_at(x1), 0.0}, {x0, box.height_at(x0), 0.0}};
    info.lower = Eigen::Vector3d(x0, 0.0, 0.0);
    info.upper = Eigen::Vector3d(x1, std::max(box.height_at(x0), box.height_at(x1)),
                                 std::max(box.chord_at(x0), box.chord_at(x1)));
    s.compartments.push_back(info);
  }
  Point3 lower, upper;
  g.bounds(lower, upper);
  s.domain_lower = lower;
  s.domain_upper = upper;
  return s;
}

template <int Dim>
SceneInfo scene_of(const CaseSpec& spec) {
  if constexpr (Dim == 2) {
    return describe_scene(spec);
  } else {
    return describe_scene_3d(spec);
  }
}

template <int Dim>
BlowUpGuard<Dim> make_guard(const CaseSpec& spec) {
  BlowUpGuard<Dim> guard;
  guard.rho0 = spec.model.rho0;
  guard.max_density_deviation = spec.max_density_deviation;
  guard.max_density_deficit = spec.max_density_deficit;
  Vec<Dim> lower, upper;
  tank_geometry<Dim>(spec).bounds(lower, upper);
  guard.domain_lower = lower - Vec<Dim>::Constant(spec.domain_margin);
  guard.domain_upper = upper + Vec<Dim>::Constant(spec.domain_margin);
  // Along a periodic axis the fluid is wrapped, never lost: no bound there.
  const PeriodicBox<Dim> box = periodic_box<Dim>(spec);
  for (int d = 0; d < Dim; ++d) {
    if (!box.is_periodic(d)) continue;
    guard.domain_lower[d] = -std::numeric_limits<double>::infinity();
    guard.domain_upper[d] = std::numeric_limits<double>::infinity();
  }
  return guard;
}

// The measured walls: 2-D skins; 3-D skins, and spars when the case asks.
std::vector<SkinSegment> measured_segments(const TankGeometry& geometry, const CaseSpec&) {
  return skin_segments(geometry);
}
std::vector<SkinSegment> measured_segments(const TankGeometry3& geometry, const CaseSpec& spec) {
  return skin_segments(geometry, spec.spar_pressures);
}

// The unit vector against gravity (y without gravity).
template <int Dim>
Vec<Dim> up_of(const CaseSpec& spec) {
  Vec<Dim> up = Vec<Dim>::Zero();
  if (spec.gravity > 0.0) return Vec<Dim>(-gravity_of<Dim>(spec) / spec.gravity);
  up[1] = 1.0;
  return up;
}

}  // namespace

// The case's model with the sound speed in force at time t of the phase.
ModelParameters phase_model(const CaseSpec& spec, std::size_t phase_index, double t) {
  ModelParameters model = spec.model;
  if (phase_index < spec.phases.size() && spec.phases[phase_index].sound_speed > 0.0)
    model.c0 = spec.phases[phase_index].sound_speed_at(t);
  return model;
}

template <int Dim>
BodyForce<Dim> phase_body_force(const CaseSpec& spec, const PhaseSpec& phase) {
  if constexpr (Dim == 2) {
    return BodyForce<2>(spec.gravity_vector, {phase.span, phase.normal});
  } else {
    // A gust without a chordwise component has none.
    std::shared_ptr<const Signal> chord = phase.chord;
    if (!chord) chord = std::make_shared<ZeroSignal>();
    return BodyForce<3>(gravity_of<3>(spec), {phase.span, phase.normal, chord});
  }
}
template BodyForce<2> phase_body_force<2>(const CaseSpec&, const PhaseSpec&);
template BodyForce<3> phase_body_force<3>(const CaseSpec&, const PhaseSpec&);

template <int Dim>
BasicTankRun<Dim>::BasicTankRun(const CaseSpec& spec)
    : spec_(spec),
      segments_(measured_segments(tank_geometry<Dim>(spec), spec)),
      scene_(scene_of<Dim>(spec)),
      integrator_(phase_model(spec, 0, 0.0), spec.time, make_guard<Dim>(spec),
                  periodic_box<Dim>(spec)) {
  if (spec_.model.wall_model == WallModel::adami) {
    // Enough layers that a fluid particle at the wall sees a full kernel support.
    place_boundary_particles(geometry(), spec_.model.dx,
                             spec_.model.support() + 0.5 * spec_.model.dx, spec_.model.rho0,
                             state_.boundary, segments_);
    place_walls(geometry(), spec_.wall_spacing, state_.walls, segments_,
                /*include_outline=*/false);
  } else {
    place_walls(geometry(), spec_.wall_spacing, state_.walls, segments_);
    if (spec_.model.no_slip) {
      // No-slip behind Lennard-Jones lines: dummy layers for the viscous term only. The skins
      // are measured on the LJ lines, so the layers get no segment and add no skin length.
      std::vector<SkinSegment> unused = measured_segments(geometry(), spec_);
      place_boundary_particles(geometry(), spec_.model.dx,
                               spec_.model.support() + 0.5 * spec_.model.dx, spec_.model.rho0,
                               state_.boundary, unused);
      std::fill(state_.boundary.segment.begin(), state_.boundary.segment.end(), -1);
    }
  }
  place_fluid(geometry(), spec_.fill, up_of<Dim>(spec_), spec_.gravity, integrator_.eos(),
              state_.fluid);
  if constexpr (Dim == 2) {
    if (spec_.fill.taylor_green)
      set_taylor_green(*spec_.fill.taylor_green, integrator_.eos(), state_.fluid);
  }
  state_.sound_speed = integrator_.eos().c0;
  fluid_particles_ = state_.fluid.size();
}

template <int Dim>
void BasicTankRun<Dim>::decompose(const Communicator& comm, SlabBalance balance) {
  auto decomposition = std::make_unique<SlabDecomposition<Dim>>(comm, balance);
  integrator_.set_decomposition(decomposition.get());  // refuses what it cannot carry
  decomposition_ = std::move(decomposition);
  global_ = state_;
  decomposition_->adopt(state_.fluid);
  if (comm.rank() != 0) global_.fluid = ParticleSet<Dim>{};
}

template <int Dim>
void BasicTankRun<Dim>::refresh_global_state(bool with_fluid) {
  if (!decomposition_) return;
  global_.time = state_.time;
  global_.step = state_.step;
  global_.dt = state_.dt;
  global_.max_compression = state_.max_compression;
  global_.min_dt = state_.min_dt;
  global_.max_speed = state_.max_speed;
  global_.step_compression = state_.step_compression;
  global_.step_speed = state_.step_speed;
  global_.sound_speed = state_.sound_speed;
  decomposition_->gather_wall_forces(state_.walls, global_.walls);
  decomposition_->gather_wall_forces(state_.boundary, global_.boundary);
  if (with_fluid) global_.fluid = decomposition_->gather(state_.fluid);
}

template <int Dim>
bool BasicTankRun<Dim>::fluid_wanted_after_step() const {
  for (const auto& a : analyzers_) {
    if (a->reads_fluid_after_step(state_.time)) return true;
  }
  const bool recording = phase_index_ >= spec_.phases.size() || spec_.phases[phase_index_].record;
  for (const auto& o : observers_) {
    if (recording && !observes_own_share(o) && o.trigger.due(state_.time)) return true;
  }
  return false;
}

template <int Dim>
void BasicTankRun<Dim>::use_phase_sound_speed() {
  const ModelParameters model = phase_model(spec_, phase_index_, state_.time);
  if (integrator_.eos().c0 != model.c0) {
    integrator_ =
        Integrator<Dim>(model, spec_.time, make_guard<Dim>(spec_), periodic_box<Dim>(spec_));
    if (decomposition_) integrator_.set_decomposition(decomposition_.get());
  }
  if (state_.sound_speed == model.c0) return;
  // Same pressures under the new equation of state: the densities move, the forces do not, so
  // the change of c0 launches no pressure wave. Tension is clamped at the new c0's pressure at
  // half the guard's density deficit: past it no density (or one the guard stops) would match.
  const TaitEos before{model.rho0, state_.sound_speed};
  const TaitEos after = integrator_.eos();
  const double max_deficit = tension_clamp_deficit(spec_);
  auto& fluid = state_.fluid;
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    fluid.density[i] = reexpressed_density(before, after, fluid.density[i], max_deficit);
    fluid.pressure[i] = after.pressure(fluid.density[i]);
  }
  state_.sound_speed = model.c0;
}

template <int Dim>
void BasicTankRun<Dim>::prepare_integrator(const PhaseSpec& phase) {
  use_phase_sound_speed();
  integrator_.set_damping_time(phase.damping_time);
  integrator_.initialise(state_, body_force_);
}

template <int Dim>
FrameState BasicTankRun<Dim>::frame_header() const {
  FrameState f;
  f.time = state_.time;
  f.phase = phase_index_ < spec_.phases.size() ? spec_.phases[phase_index_].name : "end";
  f.step = state_.step;
  return f;
}

template <int Dim>
FrameState BasicTankRun<Dim>::share_frame_state() {
  FrameState f = frame_header();
  const std::vector<std::uint8_t>& owned = decomposition_->owned();
  std::vector<Index> rows;
  rows.reserve(decomposition_->owned_count());
  for (std::size_t i = 0; i < owned.size(); ++i) {
    if (owned[i]) rows.push_back(static_cast<Index>(i));
  }
  state_.fluid.permute(rows, own_share_);
  f.fluid = own_share_.view();
  f.piece = decomposition_->communicator().rank();
  f.pieces = decomposition_->communicator().size();
  return f;
}

template <int Dim>
FrameState BasicTankRun<Dim>::frame_state() const {
  FrameState f = frame_header();
  const SimulationState<Dim>& whole = global_state();
  f.fluid = whole.fluid.view();
  const BasicCompartmentTally<Dim> t = tally_compartments<Dim>(geometry(), whole.fluid);
  const Vec<Dim> cog =
      t.total_mass > 0.0 ? Vec<Dim>(t.total_moment / t.total_mass) : Vec<Dim>::Zero();
  f.centre_of_gravity = Eigen::Vector3d::Zero();
  f.centre_of_gravity.head<Dim>() = cog;
  f.compartment_mass = t.mass;
  return f;
}

template <int Dim>
void BasicTankRun<Dim>::notify_observers(bool force) {
  if (observers_.empty()) return;
  if (phase_index_ < spec_.phases.size() && !spec_.phases[phase_index_].record) return;
  bool gathered_due = false, share_due = false;
  for (const auto& o : observers_) {
    if (force || o.trigger.due(state_.time))
      (observes_own_share(o) ? share_due : gathered_due) = true;
  }
  if (!gathered_due && !share_due) return;
  const FrameState frame = gathered_due ? frame_state() : FrameState{};
  const FrameState share = share_due ? share_frame_state() : FrameState{};
  for (auto& o : observers_) {
    if (force || o.trigger.due(state_.time)) {
      o.observer->observe(observes_own_share(o) ? share : frame);
      o.trigger.advance(state_.time);
    }
  }
}

template <int Dim>
void BasicTankRun<Dim>::begin_phase() {
  const PhaseSpec& phase = spec_.phases[phase_index_];
  body_force_ = phase_body_force<Dim>(spec_, phase);
  prepare_integrator(phase);
  refresh_global_state(true);
  for (auto& a : analyzers_) a->begin_phase(phase, global_state());
  for (auto& o : observers_) o.trigger.restore(state_.time, 0);
  next_checkpoint_time_ = state_.time + checkpoint_plan_.every;
  if (!observers_begun_) {
    for (auto& o : observers_) o.observer->begin(scene_);
    observers_begun_ = true;
  }
  notify_observers(false);
  phase_started_ = true;
}

template <int Dim>
void BasicTankRun<Dim>::end_phase() {
  refresh_global_state(true);
  for (auto& a : analyzers_) a->end_phase(global_state());
  PhaseReport report;
  report.name = spec_.phases[phase_index_].name;
  const BasicCompartmentTally<Dim> t = tally_compartments<Dim>(geometry(), global_state().fluid);
  for (std::size_t c = 0; c < t.mass.size(); ++c)
    report.fill_fractions.push_back(compartment_fill(geometry(), c, t.mass[c], spec_.model.rho0));
  report.wall_seconds_at_end = elapsed_wall_seconds();
  report.steps_at_end = static_cast<long long>(steps_run_);
  reports_.push_back(report);
  ++phase_index_;
  phase_started_ = false;
  state_.time = 0.0;
  global_.time = 0.0;
  checkpoint_phase_end(report.name);
}

template <int Dim>
bool BasicTankRun<Dim>::checkpoint_to(const std::string& file_name) {
  if (checkpoint_plan_.directory.empty()) return false;
  // Decomposed, rank 0 writes the gathered state: the file a one-process run writes, which any
  // rank count continues from.
  if (decomposition_) refresh_global_state(true);
  const std::filesystem::path file = checkpoint_plan_.directory / file_name;
  bool written = true;
  if (!decomposition_ || decomposition_->communicator().rank() == 0) {
    try {
      save_checkpoint(file);
    } catch (const std::exception& e) {
      ++checkpoint_failures_;
      written = false;
      if (checkpoint_plan_.warn) {
        checkpoint_plan_.warn(
            "checkpoint not written, the run goes on: " + std::string(e.what()) + "; " +
            (last_checkpoint_.file.empty() ? std::string("none was written before")
                                           : "the last good one is " + describe(last_checkpoint_)));
      }
    }
  }
  // Every rank keeps the last good checkpoint, so that whichever rank stops the run names it.
  if (decomposition_) written = !decomposition_->any(!written);
  if (!written) return false;
  last_checkpoint_ = {file, state_.step,
                      phase_index_ < spec_.phases.size() ? spec_.phases[phase_index_].name : "end",
                      state_.time};
  return true;
}

template <int Dim>
void BasicTankRun<Dim>::checkpoint_phase_end(const std::string& finished_phase) {
  if (checkpoint_plan_.directory.empty()) return;
  // The named files first, checkpoint.h5 (the newest state, which a continue starts from) last:
  // a run killed between the writes then continues from before the phase end and writes the
  // named files again, where the other order would continue past them and never write them.
  if (finished_phase == "settle") checkpoint_to("settled.h5");
  if (phase_index_ == spec_.phases.size()) checkpoint_to("final.h5");
  checkpoint_to("checkpoint.h5");
}

template <int Dim>
BasicRunSnapshot<Dim> BasicTankRun<Dim>::snapshot() const {
  Snapshot s;
  s.resolved_case = spec_.resolved;
  s.state = global_state();
  s.phase_index = phase_index_;
  s.phase_started = phase_started_;
  s.phase_name = phase_index_ < spec_.phases.size() ? spec_.phases[phase_index_].name : "end";
  s.reports = reports_;
  for (const auto& a : analyzers_) {
    const std::string key = a->checkpoint_key();
    if (!key.empty()) s.analyzers[key] = a->save_state();
  }
  for (const auto& o : observers_) {
    s.observer_triggers.push_back({o.trigger.start(), o.trigger.fired()});
    const std::string key = o.observer->checkpoint_key();
    if (!key.empty()) s.analyzers[observer_state_prefix + key] = o.observer->save_state();
  }
  s.next_checkpoint_time = next_checkpoint_time_;
  s.wall_seconds = elapsed_wall_seconds();
  s.steps_run = steps_run_;
  return s;
}

template <int Dim>
double BasicTankRun<Dim>::elapsed_wall_seconds() const {
  double seconds = wall_seconds_;
  if (run_started_) {
    seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - *run_started_).count();
  }
  return seconds;
}

template <int Dim>
void BasicTankRun<Dim>::restore(const Snapshot& s) {
  const auto problems =
      checkpoint_incompatibilities(s, spec_.resolved, fluid_particles_, state_.walls.size());
  if (!problems.empty()) {
    std::string what = "the checkpoint does not fit this case:";
    for (const auto& p : problems) what += "\n  " + p;
    throw CheckpointError(what);
  }
  // The dummy boundary is static and rebuilt from the case; checkpoints do not carry it.
  ParticleSet<Dim> boundary = std::move(state_.boundary);
  state_ = s.state;
  state_.boundary = std::move(boundary);
  if (decomposition_) {
    global_ = state_;
    decomposition_->adopt(state_.fluid);
  }
  phase_index_ = s.phase_index;
  phase_started_ = s.phase_started;
  reports_ = s.reports;
  next_checkpoint_time_ = s.next_checkpoint_time;
  wall_seconds_ = s.wall_seconds;
  steps_run_ = s.steps_run;
  for (std::size_t i = 0; i < observers_.size() && i < s.observer_triggers.size(); ++i) {
    observers_[i].trigger.restore(s.observer_triggers[i].start, s.observer_triggers[i].fired);
  }
  for (auto& a : analyzers_) {
    const std::string key = a->checkpoint_key();
    if (key.empty() || !s.analyzers.contains(key)) continue;
    try {
      a->restore_state(s.analyzers[key]);
    } catch (const Json::exception& e) {
      throw CheckpointError("checkpointed state of analyzer \"" + key +
                            "\" is unreadable: " + e.what());
    }
  }
  for (auto& o : observers_) {
    const std::string key = observer_state_prefix + o.observer->checkpoint_key();
    if (key == observer_state_prefix || !s.analyzers.contains(key)) continue;
    try {
      o.observer->restore_state(s.analyzers[key]);
    } catch (const Json::exception& e) {
      throw CheckpointError("checkpointed state of observer \"" + key +
                            "\" is unreadable: " + e.what());
    }
  }
  if (!phase_started_) return;
  // Mid-phase: rebuild what the integrator derives from the state (neighbour grids). Its rate
  // evaluation is replaced by the rates carried in the checkpoint, which the uninterrupted run
  // would use for its next half kick.
  const PhaseSpec& phase = spec_.phases[phase_index_];
  body_force_ = phase_body_force<Dim>(spec_, phase);
  const double c0_now = phase_model(spec_, phase_index_, state_.time).c0;
  if (state_.sound_speed != c0_now) {
    throw CheckpointError(
        "the checkpoint's densities belong to c0 = " + std::to_string(state_.sound_speed) +
        " m/s, this phase has c0 = " + std::to_string(c0_now) +
        " m/s at t = " + std::to_string(state_.time) + " s");
  }
  SimulationState<Dim> carried = decomposition_ ? global_ : state_;
  prepare_integrator(phase);
  if (decomposition_) {
    // This rank's rows (in the same order) take the checkpoint's rates by particle id.
    std::unordered_map<std::int64_t, std::size_t> row_of;
    for (std::size_t i = 0; i < carried.fluid.size(); ++i) row_of[carried.fluid.id[i]] = i;
    auto& local = state_.fluid;
    for (std::size_t i = 0; i < local.size(); ++i) {
      const std::size_t from = row_of.at(local.id[i]);
      local.acceleration[i] = carried.fluid.acceleration[from];
      local.density_rate[i] = carried.fluid.density_rate[from];
    }
    refresh_global_state(true);
  } else {
    if (state_.fluid.id != carried.fluid.id) {
      throw std::logic_error("restore: rebuilding the neighbour grid reordered the particles");
    }
    state_ = std::move(carried);
  }
  for (auto& a : analyzers_) {
    const std::string key = a->checkpoint_key();
    if (key.empty() || !s.analyzers.contains(key)) a->begin_phase(phase, global_state());
  }
}

template <int Dim>
bool BasicTankRun<Dim>::run(const ProgressCallback& progress, std::uint64_t max_steps) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const std::uint64_t first_step = steps_run_;
  double total_remaining = 0.0;
  auto remaining_time = [&]() {
    double r = 0.0;
    for (std::size_t p = phase_index_; p < spec_.phases.size(); ++p) {
      r += spec_.phases[p].duration - (p == phase_index_ ? state_.time : 0.0);
    }
    return r;
  };
  total_remaining = remaining_time();
  // The ETA comes from the pace since the current phase (or its latest change of c0) began: a
  // gust at a higher c0 costs more per simulated second than the settle before it. What is
  // left is costed at that pace scaled by its c0 (the time step goes as 1 / c0). Until there
  // is a pace, the run's average pace stands in.
  std::size_t paced_phase = spec_.phases.size();
  double paced_c0 = 0.0;
  double pace_start_time = 0.0;
  auto pace_start_wall = start;
  // Simulated seconds times c0 from phase time t to the phase's end: what its steps cost.
  auto c0_weighted_rest = [&](std::size_t p, double t) {
    const PhaseSpec& phase = spec_.phases[p];
    double sum = 0.0;
    while (t < phase.duration) {
      const double stop = phase.next_stop_after(t);
      sum += (stop - t) * phase.sound_speed_at(t);
      t = stop;
    }
    return sum;
  };
  auto eta = [&](double elapsed) {
    if (phase_index_ >= spec_.phases.size()) return 0.0;
    if (paced_phase != phase_index_ || paced_c0 != state_.sound_speed) {
      paced_phase = phase_index_;
      paced_c0 = state_.sound_speed;
      pace_start_time = state_.time;
      pace_start_wall = Clock::now();
    }
    const double phase_done = state_.time - pace_start_time;
    const double phase_wall = std::chrono::duration<double>(Clock::now() - pace_start_wall).count();
    if (phase_done <= 0.0 || phase_wall < 1.0) {
      const double done = total_remaining - remaining_time();
      return done > 0.0 ? elapsed * remaining_time() / done : 0.0;
    }
    const double pace = phase_wall / phase_done;  // wall seconds per simulated second
    double weighted = c0_weighted_rest(phase_index_, state_.time);
    for (std::size_t p = phase_index_ + 1; p < spec_.phases.size(); ++p)
      weighted += c0_weighted_rest(p, 0.0);
    return paced_c0 > 0.0 ? weighted * pace / paced_c0 : 0.0;
  };
  auto report = [&]() {
    if (!progress) return;
    ProgressInfo info;
    const PhaseSpec& phase = spec_.phases[std::min(phase_index_, spec_.phases.size() - 1)];
    info.phase = phase.name;
    info.phase_index = std::min(phase_index_, spec_.phases.size() - 1);
    info.phase_count = spec_.phases.size();
    info.time = phase_index_ < spec_.phases.size() ? state_.time : phase.duration;
    info.duration = phase.duration;
    info.step = state_.step;
    info.wall_seconds = wall_seconds_ + std::chrono::duration<double>(Clock::now() - start).count();
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    info.steps_per_second =
        elapsed > 0.0 ? static_cast<double>(steps_run_ - first_step) / elapsed : 0.0;
    info.eta_seconds = eta(elapsed);
    info.particles = fluid_particles_;
    progress(info);
  };

  run_started_ = start;
  bool finished = true;
  bool stopped_by_flag = false;
  try {
    if (phase_started_ && !observers_begun_) {  // continuing a phase from a checkpoint
      for (auto& o : observers_) o.observer->begin(scene_);
      observers_begun_ = true;
    }
    while (phase_index_ < spec_.phases.size()) {
      if (!phase_started_) begin_phase();
      const PhaseSpec& phase = spec_.phases[phase_index_];
      while (state_.time < phase.duration * (1.0 - 1e-12)) {
        stopped_by_flag = stop_flag_ && stop_flag_->load();
        // A signal reaches the ranks at different steps: all stop at the first that saw one.
        if (decomposition_) stopped_by_flag = decomposition_->any(stopped_by_flag);
        if (stopped_by_flag || (max_steps && steps_run_ - first_step >= max_steps)) {
          finished = false;
          break;
        }
        double dt = integrator_.stable_dt(state_);
        // Land exactly on the phase's end and on each change of c0; avoid a sliver of a step
        // before them.
        const double left = phase.next_stop_after(state_.time) - state_.time;
        if (dt >= left || left < 1.5 * dt) dt = dt >= left ? left : 0.5 * left;
        integrator_.step(state_, body_force_, dt);
        ++steps_run_;
        // A change of c0 applies before anything sees the state, so that a checkpoint written
        // at its time already holds the new c0's densities.
        if (phase.sound_speed_at(state_.time) != state_.sound_speed) prepare_integrator(phase);
        if (decomposition_) {
          refresh_global_state(decomposition_->any(fluid_wanted_after_step()));
        }
        const Vec<Dim> b = body_force_.at(state_.time);
        for (auto& a : analyzers_) a->after_step(global_state(), b);
        notify_observers(false);
        if (checkpoint_plan_.every > 0.0 &&
            state_.time >= next_checkpoint_time_ - 1e-9 * checkpoint_plan_.every &&
            state_.time < phase.duration * (1.0 - 1e-12)) {  // the phase end writes its own
          next_checkpoint_time_ +=
              checkpoint_plan_.every *
              std::max(
                  1.0,
                  std::floor((state_.time - next_checkpoint_time_) / checkpoint_plan_.every + 1.0));
          checkpoint_to("checkpoint.h5");
        }
        report();
      }
      if (!finished) break;
      end_phase();
    }
  } catch (...) {
    // A blow-up ends the run here; its wall time still counts in the summary.
    wall_seconds_ += std::chrono::duration<double>(Clock::now() - start).count();
    run_started_.reset();
    throw;
  }
  report();
  wall_seconds_ += std::chrono::duration<double>(Clock::now() - start).count();
  run_started_.reset();
  if (stopped_by_flag) checkpoint_to("checkpoint.h5");
  if (finished) {
    const FrameState last = frame_state();
    for (auto& o : observers_) o.observer->end(last);
  }
  return finished;
}

template <int Dim>
Json BasicTankRun<Dim>::summary() const {
  Json s = Json::object();
  s["case"] = spec_.name;
  s["fluid_particles"] = fluid_particles_;
  s["wall_particles"] = state_.walls.size();
  s["steps"] = state_.step;
  s["wall_seconds"] = wall_seconds_;
  s["particle_steps_per_second"] =
      wall_seconds_ > 0.0
          ? static_cast<double>(steps_run_) * static_cast<double>(fluid_particles_) / wall_seconds_
          : 0.0;
  s["max_compression"] = state_.max_compression;
  s["min_dt"] = state_.min_dt;
  s["max_speed"] = state_.max_speed;
  // Speeds and compressions peak in the most violent phase, which has the highest c0.
  double highest_c0 = spec_.model.c0;
  for (const auto& phase : spec_.phases) {
    highest_c0 = std::max(highest_c0, phase.sound_speed);
    for (const auto& change : phase.sound_speed_changes)
      highest_c0 = std::max(highest_c0, change.sound_speed);
  }
  s["c0"] = highest_c0;
  s["neighbour_pairs_per_particle"] =
      state_.fluid.size() ? static_cast<double>(integrator_.rates().last_pair_count()) /
                                static_cast<double>(state_.fluid.size())
                          : 0.0;
  Json phases = Json::array();
  for (const auto& r : reports_) {
    Json fill = Json::object();
    for (std::size_t c = 0; c < r.fill_fractions.size(); ++c)
      fill[geometry().compartment_names[c]] = r.fill_fractions[c];
    const std::size_t p = phases.size();
    Json phase = {{"name", r.name},
                  {"c0", spec_.phases[p].sound_speed},
                  {"simulated_seconds", spec_.phases[p].duration},
                  {"fill_fraction_at_end", fill}};
    for (const auto& change : spec_.phases[p].sound_speed_changes) {
      if (change.at < spec_.phases[p].duration)
        phase["c0_changes"].push_back({{"at", change.at}, {"c0", change.sound_speed}});
    }
    // Run time of the phase: the difference of the cumulative clocks at the ends of this
    // phase and the one before (both recorded unless restored from an older checkpoint).
    const double wall_before = p ? reports_[p - 1].wall_seconds_at_end : 0.0;
    const long long steps_before = p ? reports_[p - 1].steps_at_end : 0;
    if (r.wall_seconds_at_end >= 0.0 && wall_before >= 0.0 && r.steps_at_end >= 0 &&
        steps_before >= 0) {
      const double wall = r.wall_seconds_at_end - wall_before;
      const long long steps = r.steps_at_end - steps_before;
      phase["wall_seconds"] = wall;
      phase["steps"] = steps;
      phase["wall_seconds_per_simulated_second"] =
          spec_.phases[p].duration > 0.0 ? wall / spec_.phases[p].duration : 0.0;
      phase["particle_steps_per_second"] =
          wall > 0.0 ? static_cast<double>(steps) * static_cast<double>(fluid_particles_) / wall
                     : 0.0;
    }
    phases.push_back(phase);
  }
  s["phases"] = phases;
  if (checkpoint_failures_ > 0) s["checkpoint_failures"] = checkpoint_failures_;
  for (const auto& a : analyzers_) a->summarise(s);
  return s;
}

std::string describe(const CheckpointRecord& record) {
  char where[96];
  std::snprintf(where, sizeof where, " (step %llu, %s t = %.6g s)",
                static_cast<unsigned long long>(record.step), record.phase.c_str(), record.time);
  return record.file.string() + where;
}

namespace {
// The 3-D wing box: the filled volume over dx^3; the faces' area over dx^2 times the layers
// (Adami) or over the LJ spacing squared, and the rib plates' area (taken whole) over the LJ
// spacing squared. Per particle a third more than 2-D's measured figures (3-vectors) until
// the 3-D benchmark measures them.
ResourceEstimate estimate_resources_3d(const CaseSpec& spec) {
  const TankGeometry3& g = spec.geometry3;
  const WingBoxSpec& box = g.box;
  const double dx = spec.model.dx;
  const double skins = 2.0 * g.volume() / (0.5 * (box.root_height + box.tip_height));
  const double spars =
      box.periodic_chord ? 0.0 : 2.0 * 0.5 * (box.root_height + box.tip_height) * box.span;
  const double ends = box.root_height * box.root_chord + box.tip_height * box.tip_chord;
  double ribs = 0.0;
  for (std::size_t r = 1; r + 1 < g.stations.size(); ++r)
    ribs += box.height_at(g.stations[r]) * box.chord_at(g.stations[r]);
  const double outline = skins + spars + ends;
  const bool adami = spec.model.wall_model == WallModel::adami;
  const double s2 = spec.wall_spacing * spec.wall_spacing;
  ResourceEstimate e;
  e.fluid_particles = spec.fill.fraction.value_or(0.0) * g.volume() / (dx * dx * dx);
  e.wall_particles =
      (adami ? outline / (dx * dx) * std::ceil(spec.model.support() / dx) : outline / s2) +
      ribs / s2;
  e.bytes = 1700.0 * e.fluid_particles + 530.0 * e.wall_particles;
  return e;
}
}  // namespace

ResourceEstimate estimate_resources(const CaseSpec& spec) {
  if (spec.dimension == 3) return estimate_resources_3d(spec);
  const TankGeometry& g = spec.geometry;
  const double dx = spec.model.dx;
  double filled_area = 0.0;
  if (spec.fill.fraction) {
    filled_area = *spec.fill.fraction * g.area();
  } else {
    Point2 lower, upper;
    g.bounds(lower, upper);
    for (const Block& b : spec.fill.blocks) {
      const Point2 low = b.lower.cwiseMax(lower), high = b.upper.cwiseMin(upper);
      if ((high.array() > low.array()).all()) filled_area += (high - low).prod();
    }
  }
  double outline_length = 0.0, rib_length = 0.0;
  for (std::size_t e = 0; e < g.outline.size(); ++e) {
    if (g.is_wall_edge(e))
      outline_length += (g.outline[(e + 1) % g.outline.size()] - g.outline[e]).norm();
  }
  for (const Polyline2& rib : g.ribs) {
    for (std::size_t k = 1; k < rib.size(); ++k) rib_length += (rib[k] - rib[k - 1]).norm();
  }
  // Lennard-Jones walls are lines of particles wall_spacing apart; dummy boundary particles
  // (Adami) fill the support behind the outline on the fluid's lattice (the ribs stay lines).
  const bool adami = spec.model.wall_model == WallModel::adami;
  const double outline_particles = adami
                                       ? outline_length / dx * std::ceil(spec.model.support() / dx)
                                       : outline_length / spec.wall_spacing;
  ResourceEstimate e;
  e.fluid_particles = filled_area / (dx * dx);
  e.wall_particles = outline_particles + rib_length / spec.wall_spacing;
  e.bytes = 1300.0 * e.fluid_particles + 400.0 * e.wall_particles;
  return e;
}

double available_memory_bytes() {
  double available = 0.0;
  // Line by line: some /proc/meminfo lines have no unit, so a word-by-word read would drift.
  std::ifstream meminfo("/proc/meminfo");
  for (std::string line; std::getline(meminfo, line);) {
    if (line.rfind("MemAvailable:", 0) == 0)
      available = 1024.0 * std::strtod(line.c_str() + 13, nullptr);  // kB
  }
  std::ifstream limit_file("/sys/fs/cgroup/memory.max"),
      usage_file("/sys/fs/cgroup/memory.current");
  std::string limit_text;
  double usage = 0.0;
  if (limit_file >> limit_text && limit_text != "max" && usage_file >> usage) {
    const double room = std::strtod(limit_text.c_str(), nullptr) - usage;
    if (room > 0.0 && (available == 0.0 || room < available)) available = room;
  }
  return available;
}

void check_resources(const CaseSpec& spec, double available_bytes) {
  const ResourceEstimate e = estimate_resources(spec);
  const double gib = 1024.0 * 1024.0 * 1024.0;
  char text[320];
  std::snprintf(text, sizeof text, "needs about %.3g fluid and %.3g wall particles, about %.3g GiB",
                e.fluid_particles, e.wall_particles, e.bytes / gib);
  constexpr double index_limit = 2147483648.0;  // 2^31: Index and the pieces' int counts
  if (e.fluid_particles + e.wall_particles >= index_limit) {
    throw ConfigError("/resolution/dx", std::string(text) +
                                            "; the index types hold at most 2^31 "
                                            "particles: use a larger dx");
  }
  if (available_bytes > 0.0 && e.bytes > available_bytes) {
    char room[96];
    std::snprintf(room, sizeof room, "; this machine has %.3g GiB available: use a larger dx",
                  available_bytes / gib);
    throw ConfigError("/resolution/dx", std::string(text) + room);
  }
}

template <int Dim>
void attach_case_analyzers(BasicTankRun<Dim>& run, const std::filesystem::path& directory) {
  const CaseSpec& spec = run.spec();
  const auto& out = spec.output;
  const auto& geometry = run.geometry();
  if (out.pressures_every > 0.0) {
    double full_mass = 0.0;  // of the checked compartment
    const auto& names = geometry.compartment_names;
    const auto checked = std::find(names.begin(), names.end(), out.analytic_compartment);
    if (checked != names.end()) {
      full_mass = lattice_full_masses(
          geometry, spec.fill, spec.model.rho0)[static_cast<std::size_t>(checked - names.begin())];
    }
    run.add_analyzer(std::make_unique<SkinPressureSampler<Dim>>(
        geometry, run.segments(), out.pressures_every, directory, out.analytic_compartment,
        spec.model.rho0, full_mass));
  }
  if (out.cog_every > 0.0) {
    run.add_analyzer(std::make_unique<CentreOfGravitySampler<Dim>>(geometry, spec.model.rho0,
                                                                   out.cog_every, directory));
  }
  if (out.energy_every > 0.0) {
    run.add_analyzer(
        std::make_unique<EnergyTracker<Dim>>(gravity_of<Dim>(spec), out.energy_every, directory));
  }
  if (out.extremes_every > 0.0) {
    run.add_analyzer(std::make_unique<ExtremesTracker<Dim>>(out.extremes_every, directory));
  }
  if (out.front_every > 0.0) {
    run.add_analyzer(
        std::make_unique<SurgeFrontTracker<Dim>>(spec.model.dx, out.front_every, directory));
  }
  if (!out.probes.empty()) {
    run.add_analyzer(std::make_unique<BasicPressureProbes<Dim>>(
        geometry, spec.model, periodic_box<Dim>(spec), out.probes, out.probes_every, directory));
  }
  if (!out.gauges.empty()) {
    run.add_analyzer(std::make_unique<HeightGauges<Dim>>(
        geometry, spec.model, periodic_box<Dim>(spec), out.gauges, out.gauges_every, directory));
  }
  if (out.profile_bins > 0) {
    run.add_analyzer(std::make_unique<PressureProfile<Dim>>(
        geometry, spec.model.rho0, spec.gravity, spec.model.h, out.profile_bins, directory));
  }
}

template void attach_case_analyzers<2>(BasicTankRun<2>&, const std::filesystem::path&);
template void attach_case_analyzers<3>(BasicTankRun<3>&, const std::filesystem::path&);
template class BasicTankRun<2>;
template class BasicTankRun<3>;

}  // namespace sloshsph
