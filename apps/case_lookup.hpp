#pragma once
// Where case files are found: as given, else by name among the installed (or, in a build
// tree, the source tree's) cases.
#include <filesystem>
#include <string>

namespace sloshsph::app {

// The case folder that ships with this binary: <prefix>/share/sloshsph/cases beside an
// installed (or unpacked) binary, else the source tree's cases/ it was built from.
std::filesystem::path shipped_cases_dir();

// `given` when that file exists; otherwise, for a bare name ("wingtank_80" or
// "wingtank_80.json", no folder), the shipped case of that name. A path that does not exist
// comes back unchanged (the reader names it); a bare name found nowhere is a ConfigError.
std::string find_case_file(const std::string& given);

}  // namespace sloshsph::app
