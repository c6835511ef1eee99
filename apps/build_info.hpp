#pragma once
// What built this binary: version, commit and the options that change results or speed.
// --version prints it; summary.json and resolved.json record it under "build".
#include <string>

#include "sloshsph/config.hpp"

namespace sloshsph::app {

const char* build_commit();  // written at build time (cmake/write_commit.cmake)

Json build_info();
std::string version_text();

}  // namespace sloshsph::app
