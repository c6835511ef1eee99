// `sloshsph converge` end to end: a small box case at three particle spacings (and at two sound
// speeds), the tables it writes, resuming, and the arguments it refuses.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>

#include "app_test_support.hpp"

namespace {

using namespace sloshsph::app_testing;

const std::string kBox = std::string(SLOSHSPH_SOURCE_DIR) + "/cases/full_compartment.json";
// 0.3 s of a full 0.9 m x 0.6 m compartment: 150 to 600 particles.
const std::vector<std::string> kShortBox = {"--set", "phases.0.duration=0.1", "--set",
                                            "phases.1.duration=0.2"};

std::vector<std::string> converge_args(const fs::path& out, std::vector<std::string> more) {
  std::vector<std::string> args = {"converge", kBox, "--out", out.string()};
  args.insert(args.end(), kShortBox.begin(), kShortBox.end());
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

const std::vector<std::string> kHeader = {"setting",
                                          "dx",
                                          "c0",
                                          "skin",
                                          "peak_pa",
                                          "peak_time_s",
                                          "wall_s",
                                          "difference_pa",
                                          "relative_difference",
                                          "observed_order"};

TEST(Converge, ThreeSpacingsGiveTheTablesAndResume) {
  const fs::path out = scratch_dir("converge");
  const auto args = converge_args(out, {"--dx", "0.03,0.06,0.04", "--jobs", "2"});
  const Result first = run_binary(args, out / "converge.log");
  ASSERT_EQ(first.status, 0) << first.output;

  const auto rows = csv_rows(out / "converge.csv");
  ASSERT_EQ(rows.size(), 1u + 3u * 2u);  // header, 3 settings x the box's 2 skins
  EXPECT_EQ(rows[0], kHeader);
  const std::vector<std::string> order = {"dx_0.06", "dx_0.06", "dx_0.04",
                                          "dx_0.04", "dx_0.03", "dx_0.03"};
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    ASSERT_EQ(row.size(), kHeader.size()) << r;
    EXPECT_EQ(row[0], order[r - 1]);
    EXPECT_EQ(row[1], row[0].substr(3));
    EXPECT_EQ(row[2], "");  // no --c0: the case's own sound speeds
    EXPECT_TRUE(row[3] == "C01_U" || row[3] == "C01_L") << row[3];
    EXPECT_GT(std::stod(row[4]), 0.0);
    EXPECT_GE(std::stod(row[5]), 0.0);
    const Json summary = Json::parse(file_text(out / row[0] / "summary.json"));
    EXPECT_NEAR(std::stod(row[6]), summary["wall_seconds"].get<double>(), 1e-6);
    const double peak =
        std::abs(summary["peak_skin_pressure"][row[3]]["peak_pressure_pa"].get<double>());
    EXPECT_NEAR(std::stod(row[4]), peak, 1e-6 * peak);
    if (row[0] == "dx_0.03") {
      EXPECT_EQ(std::stod(row[7]), 0.0);
      EXPECT_EQ(std::stod(row[8]), 0.0);
      // The finest of three: a number, or n/a where the peaks are not monotone.
      EXPECT_FALSE(row[9].empty());
      if (row[9] != "n/a") {
        EXPECT_TRUE(std::isfinite(std::stod(row[9]))) << row[9];
      }
    } else {
      EXPECT_EQ(row[9], "");  // no three spacings end here
    }
  }
  const std::string md = file_text(out / "converge.md");
  for (const char* text : {"| C01_U |", "| C01_L |", "**wall time (s)**", "p (dx 0.06, 0.04, 0.03)",
                           "finest setting, dx 0.03"}) {
    EXPECT_NE(md.find(text), std::string::npos) << text << "\n" << md;
  }
#ifdef SLOSHSPH_HAVE_VIZ
  EXPECT_TRUE(fs::exists(out / "converge.png"));
#endif

  // Again: every setting is finished, so none runs.
  const auto summary_time = fs::last_write_time(out / "dx_0.03" / "summary.json");
  const auto start = std::chrono::steady_clock::now();
  const Result again = run_binary(args, out / "converge_again.log");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(again.status, 0) << again.output;
  for (const char* setting : {"dx 0.06", "dx 0.04", "dx 0.03"}) {
    EXPECT_NE(again.output.find(std::string(setting) + ": already finished, skipped"),
              std::string::npos)
        << again.output;
  }
  EXPECT_LT(seconds, 20.0);
  EXPECT_EQ(fs::last_write_time(out / "dx_0.03" / "summary.json"), summary_time);
  EXPECT_EQ(csv_rows(out / "converge.csv"), rows);

  // A setting without its summary continues from its checkpoint, to the same figures but its
  // wall time, which gains the continued run's.
  fs::remove(out / "dx_0.04" / "summary.json");
  const Result resumed = run_binary(args, out / "converge_resumed.log");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("dx 0.04: continuing from checkpoint.h5"), std::string::npos)
      << resumed.output;
  auto without_wall = [](std::vector<std::vector<std::string>> table) {
    for (auto& row : table) row.erase(row.begin() + 6);
    return table;
  };
  EXPECT_EQ(without_wall(csv_rows(out / "converge.csv")), without_wall(rows));
}

TEST(Converge, EachSoundSpeedIsTheRecordedPhasesAndPressuresAreAddedWhereTheCaseHasNone) {
  const fs::path out = scratch_dir("converge_c0");
  // A case without skin pressures whose gust sets its own c0 and changes it part-way.
  const auto args = converge_args(
      out, {"--dx", "0.06,0.04", "--c0", "45,30", "--threads", "1", "--set", "output={}", "--set",
            R"(phases.1.sound_speed={"c0":50,"changes":[{"at":0.1,"c0":20}]})"});
  const Result result = run_binary(args, out / "converge.log");
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("records no skin pressures"), std::string::npos) << result.output;

  const auto rows = csv_rows(out / "converge.csv");
  ASSERT_EQ(rows.size(), 1u + 4u * 2u);
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    ASSERT_EQ(row.size(), kHeader.size()) << r;
    EXPECT_EQ(row[0], "dx_" + row[1] + "_c0_" + row[2]);
    if (row[0] == "dx_0.04_c0_45")
      EXPECT_EQ(std::stod(row[7]), 0.0);  // the finest
    else
      EXPECT_NE(std::stod(row[7]), 0.0) << row[0];
    EXPECT_EQ(row[9], "");  // two spacings only
  }
  // The gust (recorded) runs at the setting's c0 with no changes; the settle (records nothing)
  // keeps the case's own sound speed, the same for every setting.
  double settle_c0 = 0.0;
  for (const char* folder : {"dx_0.06_c0_30", "dx_0.04_c0_30", "dx_0.06_c0_45", "dx_0.04_c0_45"}) {
    const double c0 = std::string(folder).ends_with("45") ? 45.0 : 30.0;
    const Json summary = Json::parse(file_text(out / folder / "summary.json"));
    ASSERT_EQ(summary["phases"].size(), 2u) << folder;
    const Json& settle = summary["phases"][0];
    const Json& gust = summary["phases"][1];
    EXPECT_EQ(gust["c0"].get<double>(), c0) << folder;
    EXPECT_TRUE(gust.value("c0_changes", Json::array()).empty()) << folder;
    if (settle_c0 == 0.0) settle_c0 = settle["c0"].get<double>();
    EXPECT_EQ(settle["c0"].get<double>(), settle_c0) << folder;
    EXPECT_GT(summary["pressure_samples"].get<int>(), 0) << folder;
  }
  EXPECT_NE(settle_c0, 30.0);
  EXPECT_NE(settle_c0, 45.0);
}

// At one dx the settings differ only in the gust's c0, so the settle runs once: the largest c0
// settles and the other starts from its settled.h5 (with 2 jobs, as soon as it is written),
// to the same figures, bit for bit, as the setting run on its own.
TEST(Converge, SoundSpeedsAtOneSpacingSettleOnceAndMatchTheStraightRun) {
  const fs::path out = scratch_dir("converge_shared_settle");
  const Result result = run_binary(
      converge_args(out, {"--dx", "0.06", "--c0", "45,30", "--jobs", "2", "--threads", "1"}),
      out / "converge.log");
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("dx 0.06, c0 45: started ("), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("dx 0.06, c0 30: started from the settled state of dx 0.06, c0 45"),
            std::string::npos)
      << result.output;
  const std::string log = file_text(out / "dx_0.06_c0_30" / "run.log");
  EXPECT_NE(log.find("continuing from " + (out / "dx_0.06_c0_45" / "settled.h5").string()),
            std::string::npos)
      << log;
  EXPECT_EQ(log.find("[settle"), std::string::npos) << log;  // no settle steps of its own

  const fs::path straight = scratch_dir("converge_shared_settle_straight");
  std::vector<std::string> run_args = {"run", kBox, "--out", straight.string(), "--threads", "1"};
  run_args.insert(run_args.end(), kShortBox.begin(), kShortBox.end());
  run_args.insert(run_args.end(),
                  {"--set", "resolution.dx=0.06", "--set", R"(phases.1.sound_speed={"c0":30})"});
  ASSERT_EQ(run_binary(run_args, straight / "log").status, 0);
  EXPECT_EQ(file_text(out / "dx_0.06_c0_30" / "pressures.csv"),
            file_text(straight / "pressures.csv"));
  const Json shared = Json::parse(file_text(out / "dx_0.06_c0_30" / "summary.json"));
  const Json alone = Json::parse(file_text(straight / "summary.json"));
  EXPECT_EQ(shared["steps"], alone["steps"]);
  EXPECT_EQ(shared["peak_skin_pressure"], alone["peak_skin_pressure"]);
}

TEST(Converge, AnInterruptedStudyContinuesItsRunsFromTheirCheckpoints) {
  const fs::path out = scratch_dir("converge_stopped");
  const fs::path straight = scratch_dir("converge_straight");
  const std::vector<std::string> more = {
      "--dx",  "0.06,0.04",           "--threads", "1",
      "--set", "phases.1.duration=1", "--set",     "output.log_interval=0.05"};
  ASSERT_EQ(run_binary(converge_args(straight, more), straight / "log").status, 0);

  const fs::path log = out / "converge.log";
  const pid_t pid = start_binary(converge_args(out, more), log);
  ASSERT_GE(pid, 0);
  // The dearer setting (dx 0.04) runs first; stopped in its gust, the cheaper one has not
  // started.
  EXPECT_TRUE(wait_for_text(out / "dx_0.04" / "run.log", "[gust")) << file_text(log);
  kill(pid, SIGTERM);  // forwarded to the running setting, which checkpoints
  EXPECT_EQ(wait_for_exit(pid), 143) << file_text(log);
  const std::string stopped = file_text(log);
  EXPECT_NE(stopped.find("dx 0.04: interrupted (exit 143)"), std::string::npos) << stopped;
  EXPECT_EQ(stopped.find("dx 0.06: started"), std::string::npos) << stopped;
  EXPECT_NE(stopped.find("run the same command again"), std::string::npos) << stopped;

  const Result resumed = run_binary(converge_args(out, more), out / "resumed.log");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("dx 0.04: continuing from checkpoint.h5"), std::string::npos)
      << resumed.output;
  EXPECT_NE(resumed.output.find("dx 0.06: started"), std::string::npos) << resumed.output;
  // Run again, the finished study starts nothing.
  const Result again = run_binary(converge_args(out, more), out / "again.log");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("dx 0.06: already finished"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("dx 0.04: already finished"), std::string::npos) << again.output;
  // The continued run is bit-identical to the uninterrupted one.
  for (const char* folder : {"dx_0.06", "dx_0.04"}) {
    EXPECT_EQ(file_text(out / folder / "pressures.csv"),
              file_text(straight / folder / "pressures.csv"))
        << folder;
  }
}

TEST(Converge, BadArgumentsExitTwoNamingTheArgument) {
  const fs::path out = scratch_dir("converge_bad");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--dx", "0.04,abc"}, "--dx"},
      {{"--dx", "0.04,,0.02"}, "--dx"},
      {{"--dx", "0.04,"}, "--dx"},
      {{"--dx", "0.04,-0.02"}, "--dx"},
      {{"--dx", "0"}, "--dx"},
      {{"--dx", "0.04,0.02,0.04"}, "--dx"},
      {{"--dx", "0.04", "--c0", "40,40"}, "--c0"},
      {{"--dx", "0.04", "--c0", "-1"}, "--c0"},
      {{"--dx", ""}, "--dx"},
      {{"--dx", "0.04", "--c0", ""}, "--c0"},
      {{"--dx", "0.04", "--jobs", "0"}, "--jobs"},
      {{"--dx", "0.04", "--jobs", "two"}, "--jobs"},
      {{"--jobs", "2"}, "converge"},
      {{"--dx", "0.04", "--bogus"}, "--bogus"}};
  for (const auto& [more, named] : cases) {
    const Result r = run_binary(converge_args(out / "o", more), out / "log");
    EXPECT_EQ(r.status, 2) << more[1] << ": " << r.output;
    EXPECT_NE(r.output.find("error: " + named), std::string::npos) << more[1] << ": " << r.output;
  }
  EXPECT_FALSE(fs::exists(out / "o"));  // nothing run, nothing written
}

}  // namespace
