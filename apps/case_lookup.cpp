#include "case_lookup.hpp"

#include <system_error>

#include "sloshsph/config.hpp"

namespace sloshsph::app {
namespace fs = std::filesystem;

fs::path shipped_cases_dir() {
  std::error_code error;
  const fs::path executable = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    // bin/sloshsph -> share/sloshsph/cases, wherever the prefix was unpacked.
    const fs::path installed = executable.parent_path().parent_path() / "share/sloshsph/cases";
    if (fs::is_directory(installed, error)) return installed;
  }
  return SLOSHSPH_CASES_DIR;
}

std::string find_case_file(const std::string& given) {
  std::error_code error;
  if (given.empty() || fs::exists(given, error)) return given;
  const fs::path name(given);
  if (name.has_parent_path()) return given;
  const fs::path shipped = shipped_cases_dir();
  for (const fs::path& candidate : {shipped / name, shipped / fs::path(given + ".json")}) {
    if (fs::is_regular_file(candidate, error)) return candidate.string();
  }
  throw ConfigError(
      given, "no such case file here, nor a shipped case of that name in " + shipped.string());
}

}  // namespace sloshsph::app
