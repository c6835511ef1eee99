#pragma once
// Analyzers: solver-side observers that see the full state after every step (so they can
// average over a sampling window) and write time histories. None of them changes the state.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "sloshsph/case.hpp"
#include "sloshsph/cell_list.hpp"
#include "sloshsph/config.hpp"
#include "sloshsph/kernels.hpp"
#include "sloshsph/output_file.hpp"
#include "sloshsph/periodic.hpp"
#include "sloshsph/scene.hpp"
#include "sloshsph/scene3d.hpp"
#include "sloshsph/state.hpp"

namespace sloshsph {

template <int Dim>
class BasicAnalyzer {
 public:
  virtual ~BasicAnalyzer() = default;
  virtual void begin_phase(const PhaseSpec& /*phase*/, const SimulationState<Dim>& /*state*/) {}
  // body_force: the body force per unit mass at state.time.
  virtual void after_step(const SimulationState<Dim>& state, const Vec<Dim>& body_force) = 0;
  // Whether after_step at this time reads the fluid arrays (rather than the walls' forces and
  // the state's clocks and figures alone). A run decomposed over ranks gathers the fluid for
  // its analyzers only at the steps where one of them says so.
  virtual bool reads_fluid_after_step(double /*time*/) const { return true; }
  virtual void end_phase(const SimulationState<Dim>& /*state*/) {}
  virtual void summarise(Json& /*summary*/) const {}

  // Checkpointing. An analyzer with a key has its save_state() stored in checkpoints;
  // restore_state() continues from it so that a restarted run writes exactly what the
  // uninterrupted run would have (sampling windows, next sample times, file lengths).
  virtual std::string checkpoint_key() const { return {}; }
  virtual Json save_state() const { return Json::object(); }
  virtual void restore_state(const Json& /*saved*/) {}
};
using Analyzer = BasicAnalyzer<2>;

// A CSV history that a restarted run continues. It is created (with its header) when the first
// phase begins, or by resume(), which cuts the file back to the length it had at the checkpoint
// so that rows written after it (by the run that was interrupted) are not repeated. Each row is
// formatted in memory (9 significant digits) and appended in one checked write (output_file.hpp):
// a failed write throws OutputError, and bytes() counts only what reached the file.
class CsvHistory {
 public:
  CsvHistory(std::filesystem::path file, std::string header);
  void ensure_open();
  // The row being formatted; end_row() ends it with a newline and appends it.
  std::ostream& row();
  void end_row();
  // Bytes written so far (0 if never opened).
  std::uint64_t bytes() const { return file_.bytes(); }
  // Continues after `bytes` (the checkpoint's length): afresh when the file is missing or bytes is
  // 0 (e.g. a new output folder); an OutputError when the file is shorter (rows were lost).
  void resume(std::uint64_t bytes);

 private:
  void open_fresh();

  AppendOnlyFile file_;
  std::string header_;
  std::ostringstream row_;
};

// When a periodic analyzer samples: at the first step at or after every `every` seconds, from
// the time given at each phase's start, in the phases it records. Saved in checkpoints as
// "recording" and "next".
class SampleClock {
 public:
  explicit SampleClock(double every) : every_(every) {}
  void begin_phase(bool recording, double first_sample_time) {
    recording_ = recording;
    next_ = first_sample_time;
  }
  // True once per sample; a long step may skip a sample, it never repeats one.
  bool due(double time);
  // What due(time) would say, without moving the clock on.
  bool would_be_due(double time) const;
  bool recording() const { return recording_; }
  void save(Json& saved) const;
  // Checkpoints of analyzers that sampled in every phase carry no "recording".
  void restore(const Json& saved);

 private:
  double every_;
  double next_ = 0.0;
  bool recording_ = false;
};

// A CSV history sampled by a SampleClock: what every periodic writer shares. Its state in a
// checkpoint: the clock's keys and the file's length under `bytes_key`.
class PeriodicHistory {
 public:
  PeriodicHistory(std::filesystem::path file, std::string header, double every,
                  std::string bytes_key = "csv_bytes")
      : csv_(std::move(file), std::move(header)), clock_(every), bytes_key_(std::move(bytes_key)) {}
  void begin_phase(bool recording, double first_sample_time) {
    csv_.ensure_open();
    clock_.begin_phase(recording, first_sample_time);
  }
  bool due(double time) { return clock_.due(time); }
  bool would_be_due(double time) const { return clock_.would_be_due(time); }
  std::ostream& row() { return csv_.row(); }
  void end_row() { csv_.end_row(); }
  void save(Json& saved) const;
  void restore(const Json& saved);

 private:
  CsvHistory csv_;
  SampleClock clock_;
  std::string bytes_key_;
};

// Fluid mass, and mass-weighted position sums, per compartment by current position.
template <int Dim>
struct BasicCompartmentTally {
  std::vector<double> mass;
  std::vector<Vec<Dim>> moment;  // sum of m x
  double total_mass = 0.0;
  Vec<Dim> total_moment = Vec<Dim>::Zero();
};
using CompartmentTally = BasicCompartmentTally<2>;
template <int Dim>
BasicCompartmentTally<Dim> tally_compartments(const TankGeometryOf<Dim>& geometry,
                                              const ParticleSet<Dim>& fluid);

// Fill fraction of compartment c holding fluid mass `mass`: its volume at rest (mass / rho0,
// as masses are rho0 dx^Dim) over the compartment's area (2-D) or volume (3-D).
double compartment_fill(const TankGeometry& geometry, std::size_t c, double mass, double rho0);
double compartment_fill(const TankGeometry3& geometry, std::size_t c, double mass, double rho0);

// Fluid mass in each compartment when the fill lattice fills the whole tank: what "full" can
// mean at this dx (sloped skins and ribs cut lattice cells: a full wing-tank compartment reads
// a fill of 0.983 at dx = 20 mm, 0.991 at 5 mm).
std::vector<double> lattice_full_masses(const TankGeometry& geometry, const FillSpec& fill,
                                        double rho0);
std::vector<double> lattice_full_masses(const TankGeometry3& geometry, const FillSpec& fill,
                                        double rho0);

// A compartment counts as full for the analytic check m_c a_n / w (which assumes the fluid
// moves with the tank: no free surface to slosh) while it holds at least this share of its
// lattice-full mass.
inline constexpr double full_compartment_share = 0.99;

// Time-averaged wall-normal force per unit length (2-D) or area (3-D) on each compartment's
// upper and lower skin (and, in 3-D when asked, its spars),
// written to pressures.csv; optionally the full-compartment analytic check to analytic_check.csv,
// with the compartment's fill at each sample: the check means something only while it is full
// (the summary flags it, compartment_full, from the smallest fill over the recorded samples).
template <int Dim>
class SkinPressureSampler final : public BasicAnalyzer<Dim> {
 public:
  SkinPressureSampler(const TankGeometryOf<Dim>& geometry, std::vector<SkinSegment> segments,
                      double every, const std::filesystem::path& directory,
                      const std::string& analytic_compartment, double rho0,
                      double full_mass);  // the checked compartment's lattice_full_masses
  void begin_phase(const PhaseSpec& phase, const SimulationState<Dim>& state) override;
  void after_step(const SimulationState<Dim>& state, const Vec<Dim>& body_force) override;
  // Walls only, but for the analytic check's compartment mass at a row's end.
  bool reads_fluid_after_step(double time) const override {
    return check_csv_ && recording_ && time - window_start_ >= every_ * (1.0 - 1e-9);
  }
  void summarise(Json& summary) const override;
  double analytic_relative_l2() const;
  std::string checkpoint_key() const override { return "pressures"; }
  Json save_state() const override;
  void restore_state(const Json& saved) override;

 private:
  void write_row(const SimulationState<Dim>& state);

  const TankGeometryOf<Dim>& geometry_;
  std::vector<SkinSegment> segments_;
  double every_;
  CsvHistory csv_;
  std::optional<CsvHistory> check_csv_;
  int check_compartment_ = -1;
  bool recording_ = false;
  std::string phase_;
  double window_start_ = 0.0, window_time_ = 0.0;
  std::vector<double> force_time_;  // integral of normal force over the window, per segment
  double body_normal_time_ = 0.0;   // integral of the body force's normal (y) component
  std::vector<double> peak_;
  std::vector<double> peak_time_;
  double error2_ = 0.0, reference2_ = 0.0;
  double rho0_, full_mass_;
  // Smallest fill and share of the lattice-full mass of the checked compartment so far.
  double min_fill_ = std::numeric_limits<double>::infinity();
  double min_share_ = std::numeric_limits<double>::infinity();
  std::size_t rows_ = 0;
};

// Centre of gravity of all fluid and of each compartment's fluid (cog.csv), and each
// compartment's fluid mass and fill fraction (compartments.csv).
template <int Dim>
class CentreOfGravitySampler final : public BasicAnalyzer<Dim> {
 public:
  CentreOfGravitySampler(const TankGeometryOf<Dim>& geometry, double rho0, double every,
                         const std::filesystem::path& directory);
  void begin_phase(const PhaseSpec& phase, const SimulationState<Dim>& state) override;
  void after_step(const SimulationState<Dim>& state, const Vec<Dim>& body_force) override;
  bool reads_fluid_after_step(double time) const override { return cog_csv_.would_be_due(time); }
  std::string checkpoint_key() const override { return "cog"; }
  Json save_state() const override;
  void restore_state(const Json& saved) override;

 private:
  const TankGeometryOf<Dim>& geometry_;
  double rho0_;
  PeriodicHistory cog_csv_;
  CsvHistory compartments_csv_;  // sampled with cog.csv
};

// Surge front of a dam break: the largest x of the fluid, and the column height at the
// inboard wall (front.csv).
// In 3-D the largest x anywhere across the tank's width.
template <int Dim>
class SurgeFrontTracker final : public BasicAnalyzer<Dim> {
 public:
  SurgeFrontTracker(double dx, double every, const std::filesystem::path& directory);
  void begin_phase(const PhaseSpec& phase, const SimulationState<Dim>& state) override;
  void after_step(const SimulationState<Dim>& state, const Vec<Dim>& body_force) override;
  bool reads_fluid_after_step(double time) const override { return csv_.would_be_due(time); }
  std::string checkpoint_key() const override { return "front"; }
  Json save_state() const override;
  void restore_state(const Json& saved) override;

 private:
  double dx_;
  PeriodicHistory csv_;
};

// Kinetic and potential energy of the fluid in the tank frame (energy.csv).
template <int Dim>
class EnergyTracker final : public BasicAnalyzer<Dim> {
 public:
  EnergyTracker(const Vec<Dim>& gravity, double every, const std::filesystem::path& directory);
  void begin_phase(const PhaseSpec& phase, const SimulationState<Dim>& state) override;
  void after_step(const SimulationState<Dim>& state, const Vec<Dim>& body_force) override;
  bool reads_fluid_after_step(double time) const override { return csv_.would_be_due(time); }
  void summarise(Json& summary) const override;
  std::string checkpoint_key() const override { return "energy"; }
  Json save_state() const override;
  void restore_state(const Json& saved) override;

 private:
  Vec<Dim> gravity_;
  PeriodicHistory csv_;
  std::string phase_;
  double max_kinetic_ = 0.0, last_kinetic_ = 0.0;
  double first_total_ = 0.0, last_total_ = 0.0;
  bool have_first_ = false;
};

// The largest fluid speed (also as a fraction of the c0 then in force) and compression, and the
// smallest dt, over each sampling window of every phase (extremes.csv), and per phase with
// their times in the summary: what a phase's sound_speed should be chosen from (keep the
// speed under 0.1 c0) and where the slams are.
struct ExtremePeak {
  double speed = 0.0, speed_time = 0.0, compression = 0.0, compression_time = 0.0;
  double sound_speed = 0.0;  // the c0 in force at the time of the largest speed
  double from = 0.0;         // phase time it was tracked from (> 0: added on a restart)
};

template <int Dim>
class ExtremesTracker final : public BasicAnalyzer<Dim> {
 public:
  ExtremesTracker(double every, const std::filesystem::path& directory);
  void begin_phase(const PhaseSpec& phase, const SimulationState<Dim>& state) override;
  void after_step(const SimulationState<Dim>& state, const Vec<Dim>& body_force) override;
  // The state's largest speed and compression of the step: no fluid arrays.
  bool reads_fluid_after_step(double) const override { return false; }
  void summarise(Json& summary) const override;
  std::string checkpoint_key() const override { return "extremes"; }
  Json save_state() const override;
  void restore_state(const Json& saved) override;

  using Peak = ExtremePeak;

 private:
  double every_;
  PeriodicHistory csv_;
  std::string phase_;
  Peak window_;
  double window_min_dt_ = 0.0;
  std::vector<std::pair<std::string, Peak>> phases_;  // in phase order, the current one last
};

// One probe's reading of the fluid: the Shepard interpolation
// p = sum_b p_b W_ab V_b / sum_b W_ab V_b (V_b = m_b / rho_b) over the fluid particles within the
// support that no rib hides from the probe.
struct ProbeReading {
  double pressure = 0.0;      // 0 when dry
  double kernel_sum = 0.0;    // sum_b W_ab V_b
  double wet_fraction = 0.0;  // kernel_sum over that of a support filled wherever the tank is
  bool wet = false;           // wet_fraction >= wet_threshold
};

// Kernel sums of the fluid at fixed points of the tank, shared by the pressure probes and the
// water-height gauges: each point's sum_b W V_b (and sum_b W V_b p_b) over the fluid particles
// no rib hides from it, and its wet fraction against the kernel's share inside the tank there
// (a point on a wall sees only the fluid side of its support, so it is measured against that
// share, not against 1). The cell list is built from the fluid positions at each sample only.
template <int Dim>
class KernelSampler {
 public:
  static constexpr double wet_threshold = 0.5;

  KernelSampler(const TankGeometryOf<Dim>& geometry, const ModelParameters& model,
                const PeriodicBox<Dim>& box, std::vector<Vec<Dim>> points);
  // Index the fluid once per sample, then read any of the points.
  void index(const ParticleSet<Dim>& fluid);
  ProbeReading read(const ParticleSet<Dim>& fluid, std::size_t point) const;
  const std::vector<double>& support_share() const { return share_; }

 private:
  const TankGeometryOf<Dim>& geometry_;
  Kernel<Dim> kernel_;
  double support_;
  PeriodicBox<Dim> box_;
  std::vector<Vec<Dim>> points_;
  std::vector<double> share_;   // the kernel's share inside the tank, not behind a rib
  std::vector<char> near_rib_;  // whether a rib reaches into the point's support
  CellList<Dim> cells_;
};

// Pressure probes (probes.csv: t, then one column per probe): each probe's reading at the first
// step at or after every `every` seconds of the recorded phases. A dry probe (under half of its
// support's share covered) reports 0.
template <int Dim>
class BasicPressureProbes final : public BasicAnalyzer<Dim> {
 public:
  static constexpr double wet_threshold = KernelSampler<Dim>::wet_threshold;

  BasicPressureProbes(const TankGeometryOf<Dim>& geometry, const ModelParameters& model,
                      const PeriodicBox<Dim>& box, std::vector<ProbeSpec> probes, double every,
                      const std::filesystem::path& directory);
  void begin_phase(const PhaseSpec& phase, const SimulationState<Dim>& state) override;
  void after_step(const SimulationState<Dim>& state, const Vec<Dim>& body_force) override;
  bool reads_fluid_after_step(double time) const override { return csv_.would_be_due(time); }
  void summarise(Json& summary) const override;
  std::string checkpoint_key() const override { return "probes"; }
  Json save_state() const override;
  void restore_state(const Json& saved) override;

  std::vector<ProbeReading> read(const ParticleSet<Dim>& fluid);
  // Per probe: the share of the kernel's integral inside the tank and not behind a rib.
  const std::vector<double>& support_share() const { return sampler_.support_share(); }

 private:
  std::vector<ProbeSpec> probes_;
  KernelSampler<Dim> sampler_;
  PeriodicHistory csv_;
  std::uint64_t samples_ = 0;
  std::vector<std::uint64_t> wet_samples_;
  std::vector<double> peak_, peak_time_;
};
using PressureProbes = BasicPressureProbes<2>;

// Water-height gauges (gauges.csv: t, then one column per gauge, m above the tank's floor): a
// vertical line at each gauge's x (and z in 3-D), sampled every dx/2 from the floor up; the
// height is where the wet fraction first falls below one half going up (interpolated between
// the samples), so spray above an air gap does not count, as for a wave probe's wire.
template <int Dim>
class HeightGauges final : public BasicAnalyzer<Dim> {
 public:
  HeightGauges(const TankGeometryOf<Dim>& geometry, const ModelParameters& model,
               const PeriodicBox<Dim>& box, std::vector<GaugeSpec> gauges, double every,
               const std::filesystem::path& directory);
  void begin_phase(const PhaseSpec& phase, const SimulationState<Dim>& state) override;
  void after_step(const SimulationState<Dim>& state, const Vec<Dim>& body_force) override;
  bool reads_fluid_after_step(double time) const override { return csv_.would_be_due(time); }
  void summarise(Json& summary) const override;
  std::string checkpoint_key() const override { return "gauges"; }
  Json save_state() const override;
  void restore_state(const Json& saved) override;

  std::vector<double> read(const ParticleSet<Dim>& fluid);

 private:
  std::vector<GaugeSpec> gauges_;
  double step_ = 0.0;  // between a gauge's samples
  std::size_t points_per_gauge_ = 0;
  KernelSampler<Dim> sampler_;
  PeriodicHistory csv_;
  std::vector<double> peak_, peak_time_;
};

struct Energy {
  double kinetic = 0.0, potential = 0.0;
};
template <int Dim>
Energy fluid_energy(const ParticleSet<Dim>& fluid, const Vec<Dim>& gravity);

// Front position: largest x among fluid particles that have a fluid neighbour within 2 dx
// (an isolated droplet ahead of the surge does not count).
template <int Dim>
double surge_front(const ParticleSet<Dim>& fluid, double dx);

// Binned pressure against height at the end of the run next to rho0 |g| (surface - y)
// (profile.csv); the summary gets the largest relative deviation in the interior.
template <int Dim>
class PressureProfile final : public BasicAnalyzer<Dim> {
 public:
  PressureProfile(const TankGeometryOf<Dim>& geometry, double rho0, double gravity, double h,
                  int bins, const std::filesystem::path& directory);
  void after_step(const SimulationState<Dim>&, const Vec<Dim>&) override {}
  bool reads_fluid_after_step(double) const override { return false; }
  void end_phase(const SimulationState<Dim>& state) override;
  void summarise(Json& summary) const override;
  std::string checkpoint_key() const override { return "profile"; }
  Json save_state() const override { return {{"worst_deviation", worst_deviation_}}; }
  void restore_state(const Json& saved) override {
    worst_deviation_ = saved.at("worst_deviation").get<double>();
  }

 private:
  const TankGeometryOf<Dim>& geometry_;
  double rho0_, gravity_, h_;
  int bins_;
  std::filesystem::path file_;
  double worst_deviation_ = 0.0;
};

struct ProfileBin {
  double y = 0.0, pressure = 0.0, hydrostatic = 0.0;
  std::size_t count = 0;
};
// The exact hydrostatic pressure at a depth below the free surface in the weakly compressible
// fluid (Tait, c0 = sound_speed; rho0 g depth when sound_speed is 0): its density grows with
// depth, so the pressure exceeds rho0 g depth by about g depth / (2 c0^2), a floor of the
// incompressible reference that refinement cannot remove (0.23 % at 0.46 m and c0 = 31 m/s).
double tait_hydrostatic_pressure(double rho0, double sound_speed, double gravity, double depth);
// Interior fluid (at least 3 h from walls and the surface) binned by height, with the Tait
// hydrostatic pressure of each bin's depth as the reference.
template <int Dim>
std::vector<ProfileBin> pressure_profile(const TankGeometryOf<Dim>& geometry,
                                         const ParticleSet<Dim>& fluid, double rho0, double gravity,
                                         double h, int bins, double sound_speed);

}  // namespace sloshsph
