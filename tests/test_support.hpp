#pragma once
// Helpers for tests that run cases from cases/.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "sloshsph/case.hpp"
#include "sloshsph/run.hpp"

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

}  // namespace sloshsph::testing
