#pragma once
// A run of one case: builds the particles, then takes the phases in order, stepping the
// integrator and calling analyzers every step and observers on their triggers.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "sloshsph/analysis.hpp"
#include "sloshsph/case.hpp"
#include "sloshsph/checkpoint.hpp"
#include "sloshsph/integrator.hpp"
#include "sloshsph/observer.hpp"
#include "sloshsph/state.hpp"

namespace sloshsph {

struct ProgressInfo {
  std::string phase;
  std::size_t phase_index = 0, phase_count = 0;
  double time = 0.0, duration = 0.0;  // on the phase clock
  std::uint64_t step = 0;
  double wall_seconds = 0.0;  // since run() started
  double steps_per_second = 0.0;
  double eta_seconds = 0.0;  // for the remaining phases
  std::size_t particles = 0;
};
using ProgressCallback = std::function<void(const ProgressInfo&)>;

// Where and how often a run writes checkpoints. At the end of every phase it writes
// checkpoint.h5, and also settled.h5 after a phase named "settle" and final.h5 after the last;
// every `every` seconds of simulated time (0: never) and when stopped by the stop flag it
// writes checkpoint.h5.
// A checkpoint that cannot be written (full disk, I/O error) does not stop the run: the previous
// one stays (checkpoints are written beside it and renamed), `warn` gets one line saying why and
// which checkpoint a continue would start from, and the summary counts the failures.
struct CheckpointPlan {
  std::filesystem::path directory;  // empty: no checkpoints
  double every = 0.0;
  std::function<void(const std::string&)> warn;
};

// The newest checkpoint a run has written: what a continue starts from.
struct CheckpointRecord {
  std::filesystem::path file;  // empty if none yet
  std::uint64_t step = 0;
  std::string phase;
  double time = 0.0;  // on the phase clock
};
// "FILE (step N, PHASE t = T s)": what warnings and errors name as the place to continue from.
std::string describe(const CheckpointRecord& record);

// One template for both dimensions: the 2-D section (TankRun) and the 3-D wing box (TankRun3).
template <int Dim>
class BasicTankRun {
 public:
  using Snapshot = BasicRunSnapshot<Dim>;
  explicit BasicTankRun(const CaseSpec& spec);

  const CaseSpec& spec() const { return spec_; }
  const TankGeometryOf<Dim>& geometry() const { return tank_geometry<Dim>(spec_); }
  // The state this process steps: the whole fluid, or (decomposed) this rank's rows.
  SimulationState<Dim>& state() { return state_; }
  const SimulationState<Dim>& state() const { return state_; }
  // The run's whole state as analyzers, observers, checkpoints and reports see it: state(), or
  // on rank 0 of a decomposed run the gathered one (its fluid as of the last step that needed
  // it, its clocks, figures and wall forces current).
  const SimulationState<Dim>& global_state() const { return decomposition_ ? global_ : state_; }

  // Steps the fluid decomposed over the communicator's ranks (issue 18; SlabDecomposition):
  // every rank builds the same run, calls this, restore() and run() alike; only rank 0 is given
  // analyzers, the observers of the gathered state and a progress callback (every rank those
  // that observe their own share), and only rank 0 writes checkpoints. Results are those of
  // the one-process run bit for bit, whatever the balance. Refuses (std::invalid_argument)
  // shifting and periodic axes (Integrator::set_decomposition). comm must outlive the run.
  void decompose(const Communicator& comm, SlabBalance balance = SlabBalance::particle_count);
  const SlabDecomposition<Dim>* decomposition() const { return decomposition_.get(); }
  const SceneInfo& scene() const { return scene_; }
  const std::vector<SkinSegment>& segments() const { return segments_; }
  std::size_t current_phase() const { return phase_index_; }

  void add_analyzer(std::unique_ptr<BasicAnalyzer<Dim>> analyzer) {
    analyzers_.push_back(std::move(analyzer));
  }
  void add_observer(ScheduledObserver observer) { observers_.push_back(std::move(observer)); }
  // Checked every step; when set, run() returns early with the state consistent.
  void set_stop_flag(const std::atomic<bool>* flag) { stop_flag_ = flag; }

  // Runs the remaining phases (or up to max_steps steps); returns true if all phases finished.
  bool run(const ProgressCallback& progress = {}, std::uint64_t max_steps = 0);

  void set_checkpoint_plan(CheckpointPlan plan) { checkpoint_plan_ = std::move(plan); }
  // Everything needed to continue this run, as write_checkpoint() stores it.
  Snapshot snapshot() const;
  void save_checkpoint(const std::filesystem::path& file) const {
    write_checkpoint(file, snapshot());
  }
  // Continues from a checkpoint instead of the initial fill. Attach analyzers and observers
  // first: their saved state is applied to those attached now. Throws CheckpointError listing
  // every way in which the checkpoint's case is incompatible with this one.
  void restore(const Snapshot& snapshot);
  // The checkpoint file last written by run() (empty if none yet), and where it stands.
  const std::filesystem::path& last_checkpoint() const { return last_checkpoint_.file; }
  const CheckpointRecord& last_checkpoint_record() const { return last_checkpoint_; }
  std::uint64_t checkpoint_failures() const { return checkpoint_failures_; }

  FrameState frame_state() const;
  // steps, wall time, particle-steps per second, compression, per-phase reports, analyzers.
  Json summary() const;
  const std::vector<PhaseReport>& phase_reports() const { return reports_; }
  const Integrator<Dim>& integrator() const { return integrator_; }
  std::size_t fill_particles() const { return fluid_particles_; }

 private:
  void begin_phase();
  // Gives the integrator the current phase's c0 and re-expresses the fluid's densities in it.
  void use_phase_sound_speed();
  // The one place a phase's integrator is set up: its c0 at the current time (densities
  // re-expressed on a change), its damping, and its grids and rates on the state. A phase's
  // start, a change of c0 within it and a restore all go through here.
  void prepare_integrator(const PhaseSpec& phase);
  void end_phase();
  void notify_observers(bool force);
  // Decomposed: whether the observer runs on this rank's own particles (no gather).
  bool observes_own_share(const ScheduledObserver& o) const {
    return decomposition_ && o.observer->observes_own_share();
  }
  // The time, phase and step every frame carries.
  FrameState frame_header() const;
  // Decomposed: this rank's own particles, as rank `piece` of `pieces`.
  FrameState share_frame_state();
  // Writes the named checkpoint; false (and a warning) when it could not be written.
  bool checkpoint_to(const std::string& file_name);
  void checkpoint_phase_end(const std::string& finished_phase);
  // Wall time of the whole run so far, the run() in progress included.
  double elapsed_wall_seconds() const;
  // Decomposed, collectively: global_state()'s clocks, figures and wall forces from this
  // step, and with with_fluid its fluid gathered too. Nothing when not decomposed.
  void refresh_global_state(bool with_fluid);
  // Decomposed: whether an analyzer or observer on this rank reads the fluid after this step.
  bool fluid_wanted_after_step() const;

  CaseSpec spec_;
  SimulationState<Dim> state_;
  std::vector<SkinSegment> segments_;
  SceneInfo scene_;
  Integrator<Dim> integrator_;
  BodyForce<Dim> body_force_;
  std::size_t phase_index_ = 0;
  bool phase_started_ = false;
  std::vector<std::unique_ptr<BasicAnalyzer<Dim>>> analyzers_;
  std::vector<ScheduledObserver> observers_;
  std::vector<PhaseReport> reports_;
  const std::atomic<bool>* stop_flag_ = nullptr;
  double wall_seconds_ = 0.0;
  std::uint64_t steps_run_ = 0;
  bool observers_begun_ = false;
  CheckpointPlan checkpoint_plan_;
  double next_checkpoint_time_ = 0.0;
  CheckpointRecord last_checkpoint_;
  std::uint64_t checkpoint_failures_ = 0;
  std::optional<std::chrono::steady_clock::time_point> run_started_;  // set while run() runs
  std::size_t fluid_particles_ = 0;                                   // of the whole run
  std::unique_ptr<SlabDecomposition<Dim>> decomposition_;
  SimulationState<Dim> global_;  // decomposed: what global_state() returns (whole on rank 0)
  ParticleSet<Dim> own_share_;   // decomposed: this rank's own rows, for share observers
};
using TankRun = BasicTankRun<2>;
using TankRun3 = BasicTankRun<3>;
extern template class BasicTankRun<2>;
extern template class BasicTankRun<3>;

// Observers' checkpointed states share the analyzers' map, under this prefix and their key.
inline constexpr const char* observer_state_prefix = "observer:";

// The analyzers the case's "output" section asks for, writing into directory.
template <int Dim>
void attach_case_analyzers(BasicTankRun<Dim>& run, const std::filesystem::path& directory);

template <int Dim = 2>
BodyForce<Dim> phase_body_force(const CaseSpec& spec, const PhaseSpec& phase);

// Particles and memory a case needs, from its geometry and spacing before anything is placed:
// the filled area over dx^2, the walls' length over their spacing times their layers, and the
// measured resident memory per particle (bench/README.md: about 750 B per fluid particle in the
// solver, 1,270 B in the full binary; the estimate takes 1,300 B, and 400 B per wall particle).
struct ResourceEstimate {
  double fluid_particles = 0.0;
  double wall_particles = 0.0;
  double bytes = 0.0;
};
ResourceEstimate estimate_resources(const CaseSpec& spec);

// The memory this process can have: MemAvailable, or the cgroup's limit less its usage when
// that is smaller. 0 when neither can be read.
double available_memory_bytes();

// Refuses (ConfigError at /resolution/dx) a case that cannot fit: more particles than the
// index types hold (2^31), or more memory than available_memory_bytes() (when known):
// "needs about N fluid and M wall particles, about X GiB; this machine has Y GiB available".
void check_resources(const CaseSpec& spec, double available_bytes);

// The density deficit at whose pressure a change of c0 clamps tension (reexpressed_density):
// half the guard's expansion bound, so that a clamped particle has room before the guard.
inline double tension_clamp_deficit(const CaseSpec& spec) {
  return 0.5 * spec.max_density_deficit;
}

}  // namespace sloshsph
