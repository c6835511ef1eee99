// The sloshsph binary end to end: fill-level sweeps, and runs stopped by SIGTERM and continued.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>

#include "app_test_support.hpp"

namespace {

using namespace sloshsph::app_testing;

const std::string kWingTank = std::string(SLOSHSPH_SOURCE_DIR) + "/cases/wingtank_30.json";

const std::vector<std::string> kTinyTank = {"--set", "resolution.dx=0.03",
                                            "--set", "phases.0.duration=0.2",
                                            "--set", "phases.1.duration=0.2"};

TEST(Sweep, AThreeDimensionalCaseSweepsItsFillsByVolume) {
  // The 3-D demo box, coarse and short: each level's fill is a fraction of the box's volume,
  // so the fuller level carries more on every inboard floor.
  const fs::path out = scratch_dir("sweep_3d");
  const std::vector<std::string> args = {
      "sweep",     std::string(SLOSHSPH_SOURCE_DIR) + "/cases/demo3d.json",
      "--fill",    "0.2,0.4",
      "--jobs",    "2",
      "--threads", "1",
      "--out",     out.string(),
      "--set",     "resolution.dx=0.08",
      "--set",     "phases.0.duration=0.3",
      "--set",     "phases.1.duration=0.3",
      "--set",     "output.frames=null",
      "--set",     "output.vtu=null"};
  const Result result = run_binary(args, out / "sweep.log");
  ASSERT_EQ(result.status, 0) << result.output;
  const auto rows = csv_rows(out / "sweep.csv");
  ASSERT_EQ(rows.size(), 1u + 2u * 20u) << file_text(out / "sweep.csv");
  double floor_20 = 0.0, floor_40 = 0.0;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r][1] != "C01" || rows[r][2] != "L") continue;
    (rows[r][0] == "0.20" ? floor_20 : floor_40) = std::stod(rows[r][3]);
  }
  EXPECT_GT(floor_20, 0.0);
  EXPECT_GT(floor_40, floor_20);
  for (const char* level : {"fill_0.20", "fill_0.40"}) {
    const Json resolved = Json::parse(file_text(out / level / "resolved.json"));
    EXPECT_EQ(resolved["dimension"], 3) << level;
  }
}

TEST(Sweep, TwoFillLevelsGiveSweepCsvAndTheWorstCaseAndResume) {
  const fs::path out = scratch_dir("sweep");
  std::vector<std::string> args = {"sweep",  kWingTank, "--fill", "0.3,0.5",
                                   "--jobs", "2",       "--out",  out.string()};
  args.insert(args.end(), kTinyTank.begin(), kTinyTank.end());
  const Result first = run_binary(args, out / "sweep.log");
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_NE(first.output.find("worst case: fill 0."), std::string::npos) << first.output;
  // The dearer level (more particles) starts first, so that the two jobs end together.
  const auto started_50 = first.output.find("fill 0.50: started");
  const auto started_30 = first.output.find("fill 0.30: started");
  ASSERT_NE(started_50, std::string::npos) << first.output;
  ASSERT_NE(started_30, std::string::npos) << first.output;
  EXPECT_LT(started_50, started_30) << first.output;

  const auto rows = csv_rows(out / "sweep.csv");
  ASSERT_EQ(rows.size(), 1u + 2u * 20u);  // header, 2 levels x 10 compartments x 2 skins
  EXPECT_EQ(rows[0], (std::vector<std::string>{"fill", "compartment", "skin", "peak_pressure_pa",
                                               "time_s", "compartment_fill_at_gust_start"}));
  double largest = 0.0;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    ASSERT_EQ(rows[r].size(), 6u) << r;
    EXPECT_TRUE(rows[r][0] == "0.30" || rows[r][0] == "0.50") << rows[r][0];
    EXPECT_EQ(rows[r][1].substr(0, 1), "C");
    EXPECT_TRUE(rows[r][2] == "U" || rows[r][2] == "L") << rows[r][2];
    largest = std::max(largest, std::abs(std::stod(rows[r][3])));
    const double fill = std::stod(rows[r][5]);
    EXPECT_GE(fill, 0.0);
    EXPECT_LE(fill, 1.05);
  }
  EXPECT_GT(largest, 0.0);
  const std::string md = file_text(out / "sweep.md");
  EXPECT_NE(md.find("**Worst case:**"), std::string::npos) << md;
  for (const char* level : {"fill_0.30", "fill_0.50"}) {
    const Json summary = Json::parse(file_text(out / level / "summary.json"));
    EXPECT_EQ(summary["status"], "finished") << level;
    EXPECT_TRUE(fs::exists(out / level / "settled.h5")) << level;
  }

  // Resuming: a finished level is skipped, an unfinished one continues from its checkpoint.
  fs::remove(out / "fill_0.50" / "summary.json");
  const Result again = run_binary(args, out / "sweep_again.log");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("fill 0.30: already finished"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("fill 0.50: continuing from checkpoint.h5"), std::string::npos)
      << again.output;
  EXPECT_EQ(csv_rows(out / "sweep.csv"), rows);
}

TEST(Sweep, BadFillLevelsAreRejected) {
  const fs::path out = scratch_dir("sweep_bad");
  for (const char* fill : {"0.5:0.2:0.1", "1.5", "0.2:0.4:0", "abc"}) {
    const Result r =
        run_binary({"sweep", kWingTank, "--fill", fill, "--out", out.string()}, out / "log");
    EXPECT_EQ(r.status, 2) << fill << ": " << r.output;
    EXPECT_NE(r.output.find("--fill"), std::string::npos) << r.output;
  }
}

TEST(RunCommand, AProbeOutsideTheTankIsRefusedWithItsKeyAndNothingWritten) {
  const fs::path out = scratch_dir("run_bad_probe");
  const std::string points =
      R"([{"name": "P1", "x": 0.5, "y": 0.1}, {"name": "P2", "x": 2, "y": 0.1}])";
  const Result r =
      run_binary({"run", std::string(SLOSHSPH_SOURCE_DIR) + "/cases/dam_break.json", "--set",
                  "output.probes.points=" + points, "--out", (out / "run").string()},
                 out / "log");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("/output/probes/points/1"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "run" / "resolved.json"));
}

TEST(RunCommand, SigtermWritesACheckpointAndTheContinuedRunMatchesAnUninterruptedOne) {
  const fs::path straight = scratch_dir("run_straight");
  const fs::path split = scratch_dir("run_split");
  std::vector<std::string> common = {
      "--set", "resolution.dx=0.03",    "--set", "phases.0.duration=0.1",
      "--set", "phases.1.duration=0.6", "--set", "output.log_interval=0.05"};
  std::vector<std::string> args = {"run", kWingTank};
  args.insert(args.end(), common.begin(), common.end());

  auto with_out = [&](const fs::path& out) {
    auto a = args;
    a.insert(a.end(), {"--out", out.string()});
    return a;
  };
  ASSERT_EQ(run_binary(with_out(straight), straight / "log").status, 0);

  // Start, wait until it is stepping, then stop it.
  const auto split_args = with_out(split);
  const fs::path log = split / "log";
  const pid_t pid = start_binary(split_args, log);
  ASSERT_GE(pid, 0);
  wait_for_text(log, "[gust");
  kill(pid, SIGTERM);
  ASSERT_EQ(wait_for_exit(pid), 143) << file_text(log);
  const std::string message = file_text(log);
  EXPECT_NE(message.find("continue with:"), std::string::npos) << message;
  EXPECT_NE(message.find("--from " + (split / "checkpoint.h5").string()), std::string::npos)
      << message;
  EXPECT_EQ(Json::parse(file_text(split / "summary.json"))["status"], "interrupted");

  auto continued = with_out(split);
  continued.insert(continued.end(), {"--from", (split / "checkpoint.h5").string()});
  const Result resumed = run_binary(continued, split / "log2");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_EQ(Json::parse(file_text(split / "summary.json"))["status"], "finished");
  for (const char* csv : {"pressures.csv", "cog.csv", "compartments.csv"}) {
    EXPECT_EQ(file_text(straight / csv), file_text(split / csv)) << csv;
  }
  const Json a = Json::parse(file_text(straight / "summary.json"));
  const Json b = Json::parse(file_text(split / "summary.json"));
  EXPECT_EQ(a["peak_skin_pressure"], b["peak_skin_pressure"]);
  EXPECT_EQ(a["steps"], b["steps"]);
  // The in-situ output carries on where it stopped: the same frames, numbered on, and one
  // VTU series (builds without viz write neither, in both folders).
  auto frames = [](const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("frame_", 0) == 0) names.push_back(name);
    }
    std::sort(names.begin(), names.end());
    return names;
  };
  EXPECT_EQ(frames(straight), frames(split));
  if (!frames(straight).empty()) {
    EXPECT_EQ(file_text(straight / frames(straight).back()),
              file_text(split / frames(straight).back()));
  }
  EXPECT_EQ(fs::exists(straight / "particles.pvd"), fs::exists(split / "particles.pvd"));
  if (fs::exists(straight / "particles.pvd")) {
    EXPECT_EQ(file_text(straight / "particles.pvd"), file_text(split / "particles.pvd"));
  }

  // A corrupted checkpoint is refused with a clear error, exit 2.
  std::string bytes = file_text(split / "final.h5");
  bytes.resize(bytes.size() / 2);
  std::ofstream(split / "cut.h5", std::ios::binary) << bytes;
  auto from_cut = with_out(scratch_dir("run_cut"));
  from_cut.insert(from_cut.end(), {"--from", (split / "cut.h5").string()});
  const Result refused = run_binary(from_cut, split / "log3");
  EXPECT_EQ(refused.status, 2) << refused.output;
  EXPECT_NE(refused.output.find("cut.h5"), std::string::npos) << refused.output;
}

// A tiny validation case (stability metric: its error is the largest compression) in
// <cases>/<suite>/<name>.json, so that `validate --cases` runs in a second.
void write_tiny_case(const fs::path& cases, const std::string& suite, const std::string& name,
                     const Json& validation, double max_density_deviation = 0.10) {
  Json d = Json::parse(R"({
    "geometry": {"type": "box", "width": 0.5, "height": 0.3},
    "fill": {"blocks": [{"lower": [0, 0], "upper": [0.5, 0.2]}]},
    "resolution": {"dx": 0.05},
    "phases": [{"name": "run", "duration": 0.02}]
  })");
  d["name"] = name;
  d["validation"] = validation;
  d["validation"]["suite"] = suite;
  d["validation"]["metric"] = "stability";
  d["guard"]["max_density_deviation"] = max_density_deviation;
  fs::create_directories(cases / suite);
  std::ofstream(cases / suite / (name + ".json")) << d.dump(2);
}

// The files the closing line "validation: ... results in DIR (a, b, c)" names.
std::vector<std::string> listed_results(const std::string& output) {
  const auto line = output.find("validation: ");
  const auto open = output.find(" (", line), close = output.find(')', open);
  std::vector<std::string> names;
  if (line == std::string::npos || open == std::string::npos || close == std::string::npos)
    return names;
  std::stringstream list(output.substr(open + 2, close - open - 2));
  for (std::string name; std::getline(list, name, ',');)
    names.push_back(name.substr(name.find_first_not_of(' ')));
  return names;
}

// The closing line names exactly the result files written: a quick run (one resolution per
// case) draws no error_vs_runtime.png and must not say it did.
TEST(Validate, PrintsOnlyTheResultFilesItWrote) {
  const fs::path root = scratch_dir("validate_list");
  write_tiny_case(root / "cases", "validation", "tiny",
                  {{"resolutions", {0.1, 0.05}}, {"bound", 1.0}});
  for (const bool quick : {true, false}) {
    const fs::path out = root / (quick ? "quick" : "full");
    std::vector<std::string> args = {"validate", "--cases", (root / "cases").string(), "--out",
                                     out.string()};
    if (quick) args.push_back("--quick");
    const Result r = run_binary(args, root / "log");
    ASSERT_EQ(r.status, 0) << r.output;
    const auto names = listed_results(r.output);
    ASSERT_FALSE(names.empty()) << r.output;
    for (const auto& name : names) EXPECT_TRUE(fs::exists(out / name)) << name << "\n" << r.output;
    const bool listed =
        std::find(names.begin(), names.end(), "error_vs_runtime.png") != names.end();
    EXPECT_EQ(listed, fs::exists(out / "error_vs_runtime.png")) << r.output;
    if (quick) {
      EXPECT_FALSE(listed) << r.output;
    }
  }
}

// The full run holds every case to its bound at each resolution and to its minimum observed
// order between the two finest; a case that falls short fails the run and is named.
TEST(Validate, FullRunHoldsEachCaseToItsBoundAndMinimumOrder) {
  const fs::path root = scratch_dir("validate_full");
  const fs::path cases = root / "cases";
  write_tiny_case(cases, "validation", "within", {{"resolutions", {0.1, 0.05}}, {"bound", 1.0}});
  write_tiny_case(cases, "validation", "order_unreachable",
                  {{"resolutions", {0.1, 0.05}}, {"bound", 1.0}, {"min_order", 1000.0}});
  write_tiny_case(cases, "validation", "over_bound",
                  {{"resolutions", {0.1, 0.05}}, {"bound", 1e-12}});
  const Result r = run_binary(
      {"validate", "--cases", cases.string(), "--out", (root / "out").string()}, root / "log");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("order_unreachable: observed order"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("below min_order 1e+03  FAILED"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("over_bound: error"), std::string::npos) << r.output;
  for (const char* line : {"  within:", "  order_unreachable: error"}) {
    const auto at = r.output.find(line);
    ASSERT_NE(at, std::string::npos) << line << "\n" << r.output;
    const auto end = r.output.find('\n', at);
    EXPECT_EQ(r.output.substr(at, end - at).find("FAILED"), std::string::npos) << r.output;
  }
  const auto over = r.output.find("  over_bound: error");
  EXPECT_NE(r.output.substr(over, r.output.find('\n', over) - over).find("FAILED"),
            std::string::npos)
      << r.output;
}

// A known failure holds its measured error range at each resolution: inside it the case
// passes (marked as a known failure), outside it (a fix, or a worsening) it fails, named.
TEST(Validate, AKnownFailureMustStayInsideItsMeasuredRange) {
  const fs::path root = scratch_dir("validate_known");
  const fs::path cases = root / "cases";
  auto known = [](double low, double high) {
    return Json{{"reason", "test"}, {"error_ranges", Json::array({{low, high}})}};
  };
  // The stability metric's error is the run's largest compression: under 1 % here.
  write_tiny_case(cases, "validation", "held",
                  {{"resolutions", {0.05}}, {"bound", 1e-12}, {"known_failure", known(0.0, 0.5)}});
  write_tiny_case(cases, "validation", "fixed",
                  {{"resolutions", {0.05}}, {"bound", 1.0}, {"known_failure", known(0.5, 0.9)}});
  const Result r = run_binary(
      {"validate", "--quick", "--cases", cases.string(), "--out", (root / "out").string()},
      root / "log");
  EXPECT_EQ(r.status, 1) << r.output;
  const auto line_of = [&](const std::string& start) {
    const auto at = r.output.find(start);
    return at == std::string::npos ? std::string()
                                   : r.output.substr(at, r.output.find('\n', at) - at);
  };
  EXPECT_NE(line_of("  held: error").find("known failure"), std::string::npos) << r.output;
  EXPECT_EQ(line_of("  held: error").find("FAILED"), std::string::npos) << r.output;
  EXPECT_NE(line_of("  fixed: error").find("FAILED"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("fixed: known failure left its measured error range"), std::string::npos)
      << r.output;
  // One range per resolution, or the case is refused, naming the key.
  write_tiny_case(cases, "validation", "fixed",
                  {{"resolutions", {0.1, 0.05}}, {"known_failure", known(0.0, 0.5)}});
  const Result bad = run_binary(
      {"validate", "--quick", "--cases", cases.string(), "--out", (root / "out2").string()},
      root / "log2");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("/validation/known_failure/error_ranges"), std::string::npos)
      << bad.output;
}

// Each stress case says how its quick run ends (validation.expect); a different end fails the
// suite and names the case. A too-tight guard bound stops a run at its first step.
TEST(Validate, StressCasesMustEndAsTheyExpect) {
  const fs::path root = scratch_dir("validate_expect");
  const fs::path cases = root / "cases";
  const Json stop = {{"guard_stop", "compression"}, {"phase", "run"}};
  write_tiny_case(cases, "stress", "finishes_as_expected", {{"expect", "finish"}});
  write_tiny_case(cases, "stress", "stops_as_expected", {{"expect", stop}}, 1e-7);
  write_tiny_case(cases, "stress", "stops_unexpectedly", {{"expect", "finish"}}, 1e-7);
  write_tiny_case(cases, "stress", "finishes_unexpectedly", {{"expect", stop}});
  Json late = stop;
  late["after"] = 0.01;
  write_tiny_case(cases, "stress", "stops_too_early", {{"expect", late}}, 1e-7);

  const std::vector<std::string> args = {
      "validate", "--quick",      "--suite", "stress",
      "--cases",  cases.string(), "--out",   (root / "out").string()};
  const Result r = run_binary(args, root / "log");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("5 cases, 3 failed"), std::string::npos) << r.output;
  for (const char* name : {"stops_unexpectedly", "finishes_unexpectedly", "stops_too_early"}) {
    EXPECT_NE(r.output.find(std::string("    ") + name + ": expected"), std::string::npos)
        << name << "\n"
        << r.output;
  }
  for (const char* name : {"finishes_as_expected", "stops_as_expected"}) {
    EXPECT_EQ(r.output.find(std::string("    ") + name + ": expected"), std::string::npos)
        << name << "\n"
        << r.output;
  }

  // A bad expectation is refused naming its key, before anything runs.
  write_tiny_case(cases, "stress", "finishes_as_expected",
                  {{"expect", {{"guard_stop", "pressure"}, {"phase", "run"}}}});
  const Result bad = run_binary(args, root / "log_bad");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("/validation/expect/guard_stop"), std::string::npos) << bad.output;
}

}  // namespace
