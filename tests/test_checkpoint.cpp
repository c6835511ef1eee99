// Checkpoints: restart bit-identity, rejection of damaged files, refusal of other cases.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstring>
#include <fstream>
#include <map>

#include "sloshsph/checkpoint.hpp"
#include "test_support.hpp"

namespace sloshsph {
namespace {

namespace fs = std::filesystem;
using testing::file_text;
using testing::load_case;
using testing::parse;
using testing::scratch_dir;

// The reduced wing tank: 1.5 k fluid particles, a short settle and a short gust.
const std::vector<std::string> kSmallWingTank = {"resolution.dx=0.03", "phases.0.duration=0.1",
                                                 "phases.1.duration=0.2"};

void expect_identical_sets(const ParticleSet<2>& a, const ParticleSet<2>& b, const char* which) {
  ASSERT_EQ(a.size(), b.size()) << which;
  // Whole-array equality is exact (operator== on doubles, not a tolerance).
  EXPECT_TRUE(a.position == b.position) << which;
  EXPECT_TRUE(a.velocity == b.velocity) << which;
  EXPECT_TRUE(a.density == b.density) << which;
  EXPECT_TRUE(a.pressure == b.pressure) << which;
  EXPECT_TRUE(a.mass == b.mass) << which;
  EXPECT_TRUE(a.kind == b.kind) << which;
  EXPECT_TRUE(a.origin == b.origin) << which;
  EXPECT_TRUE(a.segment == b.segment) << which;
  EXPECT_TRUE(a.id == b.id) << which;
  EXPECT_TRUE(a.acceleration == b.acceleration) << which;
  EXPECT_TRUE(a.density_rate == b.density_rate) << which;
  EXPECT_TRUE(a.wall_force == b.wall_force) << which;
  EXPECT_TRUE(a.normal == b.normal) << which;
}

void expect_identical_states(const SimulationState<2>& a, const SimulationState<2>& b) {
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.dt, b.dt);
  EXPECT_EQ(a.max_compression, b.max_compression);
  EXPECT_EQ(a.min_dt, b.min_dt);
  EXPECT_EQ(a.max_speed, b.max_speed);
  EXPECT_EQ(a.sound_speed, b.sound_speed);
  expect_identical_sets(a.fluid, b.fluid, "fluid");
  expect_identical_sets(a.walls, b.walls, "walls");
}

TEST(Checkpoint, DamBreakContinuedFromACheckpointIsBitIdentical) {
  const CaseSpec spec = parse(load_case("cases/dam_break.json"));
  // 150 steps cross several reorders (every 20 steps).
  const auto r = testing::run_straight_and_split(spec, 150, "ckpt");
  EXPECT_EQ(r.restored_step, 150u);
  expect_identical_states(r.straight, r.split);
  EXPECT_EQ(r.straight_summary["energy"], r.split_summary["energy"]);
  for (const char* csv : {"front.csv", "energy.csv"}) {
    EXPECT_EQ(file_text(r.straight_dir / csv), file_text(r.split_dir / csv)) << csv;
  }
}

Json deterministic_phase_reports(Json summary) {
  Json phases = summary["phases"];
  for (auto& phase : phases) {
    EXPECT_TRUE(phase.contains("steps")) << phase.dump();
    for (const char* key :
         {"wall_seconds", "wall_seconds_per_simulated_second", "particle_steps_per_second"}) {
      phase.erase(key);
    }
  }
  return phases;
}

TEST(Checkpoint, WingTankContinuedMidGustAndFromSettledIsBitIdentical) {
  const CaseSpec spec = parse(load_case("cases/wingtank_30.json", kSmallWingTank));
  const auto straight_dir = scratch_dir("ckpt_wing_straight");
  SimulationState<2> straight;
  Json straight_summary;
  {
    TankRun run(spec);
    attach_case_analyzers(run, straight_dir);
    ASSERT_TRUE(run.run());
    straight = run.state();
    straight_summary = run.summary();
  }

  // Interrupted part-way through the gust, inside a pressure-sampling window.
  const auto split_dir = scratch_dir("ckpt_wing_split");
  {
    TankRun first(spec);
    attach_case_analyzers(first, split_dir);
    first.set_checkpoint_plan({split_dir, 0.0, {}});
    const std::uint64_t steps = 1000 + 7;
    first.run({}, steps);
    ASSERT_EQ(first.current_phase(), 1u) << "the checkpoint should fall in the gust";
    first.save_checkpoint(split_dir / "checkpoint.h5");
  }
  ASSERT_TRUE(fs::exists(split_dir / "settled.h5"));
  {
    TankRun second(spec);
    attach_case_analyzers(second, split_dir);
    second.restore(read_checkpoint(split_dir / "checkpoint.h5"));
    ASSERT_TRUE(second.run());
    expect_identical_states(straight, second.state());
    EXPECT_EQ(straight_summary["peak_skin_pressure"], second.summary()["peak_skin_pressure"]);
    // Everything but the wall-clock figures, which differ from run to run; the steps of each
    // phase add up across the interruption.
    EXPECT_EQ(deterministic_phase_reports(straight_summary),
              deterministic_phase_reports(second.summary()));
    // A named copy: a range-for over a member of a temporary would read freed memory.
    const Json second_summary = second.summary();
    for (const auto& phase : second_summary["phases"]) {
      EXPECT_GT(phase["wall_seconds"].get<double>(), 0.0) << phase["name"];
      EXPECT_GT(phase["wall_seconds_per_simulated_second"].get<double>(), 0.0) << phase["name"];
    }
  }
  EXPECT_EQ(file_text(straight_dir / "pressures.csv"), file_text(split_dir / "pressures.csv"));
  EXPECT_EQ(file_text(straight_dir / "cog.csv"), file_text(split_dir / "cog.csv"));
  EXPECT_EQ(file_text(straight_dir / "extremes.csv"), file_text(split_dir / "extremes.csv"));
  // The gust from settled.h5 into a fresh folder: the same gust, the same pressures.
  const auto gust_dir = scratch_dir("ckpt_wing_gust");
  {
    TankRun gust(spec);
    attach_case_analyzers(gust, gust_dir);
    gust.restore(read_checkpoint(split_dir / "settled.h5"));
    EXPECT_EQ(gust.current_phase(), 1u);
    ASSERT_TRUE(gust.run());
    expect_identical_states(straight, gust.state());
  }
  EXPECT_EQ(file_text(straight_dir / "pressures.csv"), file_text(gust_dir / "pressures.csv"));
}

// Records, at every step, the time, c0 and dt a run has when the analyzers see it, and the
// pressures (by particle id) at the step that lands on `mark`.
class StepRecorder final : public Analyzer {
 public:
  explicit StepRecorder(double mark) : mark_(mark) {}
  struct Step {
    std::uint64_t step;
    std::size_t phase;
    double time, sound_speed, dt;
  };
  void begin_phase(const PhaseSpec&, const SimulationState<2>&) override { ++phase_; }
  void after_step(const SimulationState<2>& state, const Point2&) override {
    steps.push_back({state.step, phase_, state.time, state.sound_speed, state.dt});
    if (phase_ == 2 && state.time == mark_) {
      for (std::size_t i = 0; i < state.fluid.size(); ++i)
        pressure_at_mark[state.fluid.id[i]] = state.fluid.pressure[i];
    }
  }
  std::vector<Step> steps;
  std::map<std::uint64_t, double> pressure_at_mark;

 private:
  double mark_;
  std::size_t phase_ = 0;
};

// On the study's case (Lennard-Jones walls, c0 = 350 m/s in the gust): its roof slam gives
// pressures of kPa at the change.
TEST(Checkpoint, GustChangesC0AtItsTimeWithPressureContinuousAndContinuesBitIdentical) {
  const std::string study = "cases/study/wingtank_30.json";
  const double at = 0.1;
  std::vector<std::string> changed = kSmallWingTank;
  changed.push_back("phases.1.sound_speed.changes=[{\"at\": 0.1, \"c0\": 40}]");
  const CaseSpec spec = parse(load_case(study, changed));
  const double c0_before = spec.phases[1].sound_speed;
  ASSERT_EQ(c0_before, 350.0);

  SimulationState<2> straight;
  const StepRecorder* record = nullptr;
  TankRun run(spec);
  {
    auto recorder = std::make_unique<StepRecorder>(at);
    record = recorder.get();
    run.add_analyzer(std::move(recorder));
    ASSERT_TRUE(run.run());
    straight = run.state();
  }
  // A step lands exactly on the change; from it on (and only then) the run has the new c0, and
  // its steps grow with 1 / c0.
  std::uint64_t change_step = 0;
  double dt_before = 0.0, dt_after = 0.0;
  for (const auto& s : record->steps) {
    if (s.phase != 2) continue;
    EXPECT_EQ(s.sound_speed, s.time < at ? c0_before : 40.0) << "t = " << s.time;
    if (s.time == at) change_step = s.step;
    if (s.time < at) dt_before = s.dt;
    if (s.time > at + 0.01 && dt_after == 0.0) dt_after = s.dt;
  }
  ASSERT_GT(change_step, 0u) << "no step landed on the change";
  EXPECT_GT(dt_after, 4.0 * dt_before);
  EXPECT_EQ(run.summary()["phases"][1]["c0_changes"][0]["c0"], 40.0);

  // The pressures the run carries on with are those it had: the same steps, ended at the
  // change, give them at the old c0.
  {
    std::vector<std::string> ended = changed;
    ended.push_back("phases.1.duration=0.1");
    TankRun until_change(parse(load_case(study, ended)));
    ASSERT_TRUE(until_change.run());
    const auto& fluid = until_change.state().fluid;
    ASSERT_EQ(until_change.state().step, change_step);
    ASSERT_EQ(record->pressure_at_mark.size(), fluid.size());
    double largest = 0.0, worst = 0.0;
    for (std::size_t i = 0; i < fluid.size(); ++i) {
      largest = std::max(largest, std::abs(fluid.pressure[i]));
      worst =
          std::max(worst, std::abs(record->pressure_at_mark.at(fluid.id[i]) - fluid.pressure[i]));
    }
    ASSERT_GT(largest, 1000.0);
    EXPECT_LT(worst, 1e-6 * largest);
  }

  // Stopped right after the change, with a checkpoint written at its time: that checkpoint
  // holds the new c0's densities and continues to the same end state.
  const auto dir = scratch_dir("ckpt_c0_change");
  {
    TankRun first(spec);
    first.set_checkpoint_plan({dir, at, {}});
    first.run({}, change_step);
    ASSERT_EQ(first.state().time, at);
    ASSERT_EQ(first.state().sound_speed, 40.0);
  }
  TankRun second(spec);
  second.restore(read_checkpoint(dir / "checkpoint.h5"));
  EXPECT_EQ(second.state().step, change_step);
  ASSERT_TRUE(second.run());
  expect_identical_states(straight, second.state());
}

// A case that gains an analyzer between the interrupted run and its continuation: the new
// analyzer starts where the checkpoint is and says so.
TEST(Checkpoint, AnalyzerAddedOnContinuingStartsAtTheCheckpoint) {
  Json without = load_case("cases/wingtank_30.json", kSmallWingTank);
  without["output"].erase("extremes");
  const auto dir = scratch_dir("ckpt_added_analyzer");
  {
    TankRun first(parse(without));
    attach_case_analyzers(first, dir);
    first.set_checkpoint_plan({dir, 0.0, {}});
    first.run({}, 1000 + 7);
    ASSERT_EQ(first.current_phase(), 1u);
    first.save_checkpoint(dir / "checkpoint.h5");
  }
  ASSERT_FALSE(fs::exists(dir / "extremes.csv"));
  TankRun second(parse(load_case("cases/wingtank_30.json", kSmallWingTank)));
  attach_case_analyzers(second, dir);
  const RunSnapshot snapshot = read_checkpoint(dir / "checkpoint.h5");
  second.restore(snapshot);
  ASSERT_TRUE(second.run());
  const Json summary = second.summary();
  EXPECT_FALSE(summary["phases"][0].contains("extremes"));  // the settle was not tracked
  const Json& gust = summary["phases"][1]["extremes"];
  EXPECT_DOUBLE_EQ(gust["tracked_from_time"].get<double>(), snapshot.state.time);
  EXPECT_GT(gust["max_speed"].get<double>(), 0.0);
  EXPECT_GE(gust["max_speed_time"].get<double>(), snapshot.state.time);
  EXPECT_TRUE(fs::exists(dir / "extremes.csv"));
}

TEST(Checkpoint, RunWritesPhaseEndAndPeriodicCheckpointsAtomically) {
  const CaseSpec spec = parse(load_case("cases/wingtank_30.json", kSmallWingTank));
  const auto dir = scratch_dir("ckpt_plan");
  TankRun run(spec);
  run.set_checkpoint_plan({dir, 0.05, {}});
  ASSERT_TRUE(run.run());
  for (const char* name : {"checkpoint.h5", "settled.h5", "final.h5"})
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
  const RunSnapshot settled = read_checkpoint(dir / "settled.h5");
  EXPECT_EQ(settled.phase_index, 1u);
  EXPECT_FALSE(settled.phase_started);
  EXPECT_EQ(settled.state.time, 0.0);
  ASSERT_EQ(settled.reports.size(), 1u);
  EXPECT_EQ(settled.reports[0].name, "settle");
  const RunSnapshot final_state = read_checkpoint(dir / "final.h5");
  EXPECT_EQ(final_state.phase_index, 2u);
  EXPECT_EQ(final_state.state.step, run.state().step);
  EXPECT_EQ(final_state.resolved_case, spec.resolved);
}

class DamagedCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch_dir("ckpt_damaged");
    const CaseSpec spec = parse(load_case("cases/dam_break.json"));
    TankRun run(spec);
    run.run({}, 5);
    original_ = run.snapshot();
    file_ = dir_ / "good.h5";
    write_checkpoint(file_, original_);
    bytes_ = file_text(file_);
  }
  fs::path damaged(const std::string& contents) const {
    const fs::path f = dir_ / "damaged.h5";
    std::ofstream(f, std::ios::binary | std::ios::trunc) << contents;
    return f;
  }
  static void expect_same(const RunSnapshot& a, const RunSnapshot& b) {
    expect_identical_states(a.state, b.state);
    EXPECT_EQ(a.resolved_case, b.resolved_case);
    EXPECT_EQ(a.analyzers, b.analyzers);
    EXPECT_EQ(a.phase_index, b.phase_index);
    EXPECT_EQ(a.phase_started, b.phase_started);
  }

  fs::path dir_, file_;
  RunSnapshot original_;
  std::string bytes_;
};

TEST_F(DamagedCheckpoint, RoundTripRestoresEverything) {
  expect_same(original_, read_checkpoint(file_));
}

TEST_F(DamagedCheckpoint, TruncatedFilesAreRejected) {
  for (const double fraction : {0.0, 0.1, 0.5, 0.9, 0.999}) {
    const auto keep = static_cast<std::size_t>(fraction * static_cast<double>(bytes_.size()));
    try {
      read_checkpoint(damaged(bytes_.substr(0, keep)));
      ADD_FAILURE() << "a file cut to " << keep << " of " << bytes_.size() << " bytes was accepted";
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find("damaged.h5"), std::string::npos) << e.what();
    }
  }
}

TEST_F(DamagedCheckpoint, FlippedBytesAreRejectedOrHarmless) {
  // A flipped byte in unused space is harmless; anywhere else it must be caught, never read
  // silently as a different state.
  int rejected = 0;
  const std::size_t probes = 150;
  for (std::size_t k = 0; k < probes; ++k) {
    std::string bytes = bytes_;
    const std::size_t at = k * (bytes.size() - 1) / (probes - 1);
    bytes[at] = static_cast<char>(bytes[at] ^ 0x5a);
    try {
      const RunSnapshot read = read_checkpoint(damaged(bytes));
      SCOPED_TRACE("flipped byte " + std::to_string(at));
      expect_same(original_, read);
    } catch (const CheckpointError&) {
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 0);

  // A flip inside the fluid positions specifically.
  const auto* first = reinterpret_cast<const char*>(original_.state.fluid.position.data()->data());
  const std::size_t at = bytes_.find(std::string(first, 4 * sizeof(double)));
  ASSERT_NE(at, std::string::npos);
  std::string bytes = bytes_;
  bytes[at + 20] = static_cast<char>(bytes[at + 20] ^ 0x01);
  try {
    read_checkpoint(damaged(bytes));
    FAIL() << "a flipped bit in /fluid/position was accepted";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("corrupted"), std::string::npos) << e.what();
  }
}

// Why read_checkpoint refused f ("read" when it did not).
std::string read_refusal(const fs::path& f) {
  try {
    read_checkpoint(f);
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "read";
}

// The writer stores every dataset in checksummed chunks. A dataset rewritten in another layout
// (contiguous here; compact ones shorter than their dataspace made HDF5 1.10.8 read past its
// own buffer, found by fuzz_checkpoint) is refused before it is read, though its values are
// the right ones.
TEST_F(DamagedCheckpoint, DatasetsOutsideTheWrittenLayoutAreRefusedBeforeReading) {
  const fs::path rewritten = dir_ / "contiguous.h5";
  fs::copy_file(file_, rewritten, fs::copy_options::overwrite_existing);
  const hid_t file = H5Fopen(rewritten.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const std::vector<double>& mass = original_.state.fluid.mass;
  ASSERT_GE(H5Ldelete(file, "/fluid/mass", H5P_DEFAULT), 0);
  const hsize_t rows = mass.size();
  const hid_t space = H5Screate_simple(1, &rows, nullptr);
  const hid_t dataset = H5Dcreate2(file, "/fluid/mass", H5T_IEEE_F64LE, space, H5P_DEFAULT,
                                   H5P_DEFAULT, H5P_DEFAULT);  // contiguous, no checksum
  ASSERT_GE(dataset, 0);
  ASSERT_GE(H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, mass.data()), 0);
  H5Dclose(dataset);
  H5Sclose(space);
  H5Fclose(file);
  EXPECT_NE(read_refusal(rewritten).find("/fluid/mass is not stored in chunks"), std::string::npos)
      << read_refusal(rewritten);
  // Checksummed chunks as written, but none stored (an interrupted write): HDF5 would read
  // its fill value; the chunks' stored size says they are missing.
  const hid_t again = H5Fopen(rewritten.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(again, 0);
  ASSERT_GE(H5Ldelete(again, "/fluid/mass", H5P_DEFAULT), 0);
  const hid_t chunked_space = H5Screate_simple(1, &rows, nullptr);
  const hid_t properties = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(properties, 1, &rows);
  H5Pset_fletcher32(properties);
  const hid_t empty = H5Dcreate2(again, "/fluid/mass", H5T_IEEE_F64LE, chunked_space, H5P_DEFAULT,
                                 properties, H5P_DEFAULT);
  ASSERT_GE(empty, 0);
  H5Dclose(empty);
  H5Pclose(properties);
  H5Sclose(chunked_space);
  H5Fclose(again);
  EXPECT_NE(read_refusal(rewritten).find("/fluid/mass stores 0 bytes"), std::string::npos)
      << read_refusal(rewritten);
}

TEST_F(DamagedCheckpoint, OtherVersionsAndOtherFilesAreRejected) {
  RunSnapshot future = original_;
  future.format_version = kCheckpointFormatVersion + 98;
  write_checkpoint(dir_ / "future.h5", future);
  try {
    read_checkpoint(dir_ / "future.h5");
    FAIL() << "a checkpoint of another format version was accepted";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("format version " + std::to_string(future.format_version)),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(read_checkpoint(damaged("{\"not\": \"hdf5\"}\n")), CheckpointError);
  EXPECT_THROW(read_checkpoint(dir_ / "missing.h5"), CheckpointError);
}

std::string refusal(const CaseSpec& spec, const RunSnapshot& snapshot) {
  TankRun run(spec);
  try {
    run.restore(snapshot);
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return {};
}

TEST(Checkpoint, IncompatibleCasesAreRefusedNamingWhatDiffers) {
  const CaseSpec spec = parse(load_case("cases/wingtank_30.json", kSmallWingTank));
  const auto dir = scratch_dir("ckpt_incompatible");
  RunSnapshot settled, mid_gust;
  {
    TankRun run(spec);
    run.set_checkpoint_plan({dir, 0.0, {}});
    run.run({}, 800);
    ASSERT_EQ(run.current_phase(), 1u);
    mid_gust = run.snapshot();
    settled = read_checkpoint(dir / "settled.h5");
  }
  auto with = [&](std::vector<std::string> extra) {
    auto overrides = kSmallWingTank;
    overrides.insert(overrides.end(), extra.begin(), extra.end());
    return parse(load_case("cases/wingtank_30.json", overrides));
  };
  const std::string fill = refusal(with({"fill.fraction=0.4"}), settled);
  EXPECT_NE(fill.find("/fill/fraction: checkpoint 0.3, case 0.4"), std::string::npos) << fill;
  EXPECT_NE(fill.find("fluid particles"), std::string::npos) << fill;
  const std::string spacing = refusal(with({"resolution.dx=0.031"}), settled);
  EXPECT_NE(spacing.find("/resolution/dx"), std::string::npos) << spacing;
  const std::string fluid = refusal(with({"fluid.density=800"}), settled);
  EXPECT_NE(fluid.find("/fluid/density"), std::string::npos) << fluid;
  const std::string geometry = refusal(with({"geometry.length=8.0"}), settled);
  EXPECT_NE(geometry.find("/geometry/length"), std::string::npos) << geometry;

  // Another gust on the settled fill is the point of settled.h5...
  const CaseSpec stronger = with({"phases.1.tank_acceleration.normal.amplitude_g=-3.0"});
  EXPECT_EQ(refusal(stronger, settled), "");
  // ...but a gust in progress continues only under its own motion.
  const std::string gust = refusal(stronger, mid_gust);
  EXPECT_NE(gust.find("/phases/1/tank_acceleration/normal/amplitude_g"), std::string::npos) << gust;
}

}  // namespace
}  // namespace sloshsph
