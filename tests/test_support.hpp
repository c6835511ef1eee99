#pragma once
// Helpers for tests that run cases from cases/.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "sloshsph/case.hpp"
#include "sloshsph/run.hpp"
#include "test_files.hpp"

namespace sloshsph::testing {

inline std::filesystem::path source_dir() {
  return SLOSHSPH_SOURCE_DIR;
}

inline Json load_case(const std::string& relative, const std::vector<std::string>& overrides = {}) {
  Json d = load_json_file((source_dir() / relative).string());
  for (const auto& o : overrides) apply_override(d, o);
  return d;
}

// As the benchmark parses: the solver tests render nothing, so viz's output keys pass.
inline CaseSpec parse(const Json& d) {
  return parse_case(d, source_dir() / "cases", pass_over_in_situ_output());
}

// The first problem parse_case reports, as "path: message"; "accepted" when there is none.
inline std::string refusal(const Json& document) {
  try {
    parse(document);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

// A fresh, empty output folder per test. The test's name and the process id keep tests that
// ctest runs side by side (one process each) out of each other's folders.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string unique =
      name + "_" + (test ? std::string(test->name()) : "") + "_" + std::to_string(getpid());
  const auto dir = std::filesystem::temp_directory_path() / ("sloshsph_test_" + unique);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A run of 2 half steps straight into one folder, and the same split in another: half steps, a
// checkpoint, 37 more steps (rows that the restart must not repeat), then restored from the
// checkpoint and half more. Runs are scoped: their CSV streams flush when they close.
template <int Dim>
struct BasicStraightAndSplit {
  std::filesystem::path straight_dir, split_dir;
  SimulationState<Dim> straight, split;
  Json straight_summary, split_summary;
  std::uint64_t restored_step = 0;
};

using StraightAndSplit = BasicStraightAndSplit<2>;

template <int Dim = 2>
BasicStraightAndSplit<Dim> run_straight_and_split(const CaseSpec& spec, std::uint64_t half,
                                                  const std::string& name) {
  BasicStraightAndSplit<Dim> r;
  r.straight_dir = scratch_dir(name + "_straight");
  r.split_dir = scratch_dir(name + "_split");
  {
    BasicTankRun<Dim> run(spec);
    attach_case_analyzers(run, r.straight_dir);
    run.run({}, 2 * half);
    r.straight = run.state();
    r.straight_summary = run.summary();
  }
  const std::filesystem::path file = r.split_dir / "checkpoint.h5";
  {
    BasicTankRun<Dim> first(spec);
    attach_case_analyzers(first, r.split_dir);
    first.run({}, half);
    first.save_checkpoint(file);
    first.run({}, 37);
  }
  BasicTankRun<Dim> second(spec);
  attach_case_analyzers(second, r.split_dir);
  second.restore(read_checkpoint<Dim>(file));
  r.restored_step = second.state().step;
  second.run({}, half);
  r.split = second.state();
  r.split_summary = second.summary();
  return r;
}

}  // namespace sloshsph::testing
