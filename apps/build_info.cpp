#include "build_info.hpp"

#include <omp.h>

#include "case_lookup.hpp"
#include "sloshsph/rates.hpp"

namespace sloshsph::app {

Json build_info() {
  Json info;
  info["version"] = SLOSHSPH_VERSION;
  info["commit"] = build_commit();
#ifdef SLOSHSPH_HAVE_VIZ
  info["viz"] = true;
#else
  info["viz"] = false;
#endif
  info["pair_loops"] = pair_loop_copies();
  info["openmp_max_threads"] = omp_get_max_threads();
  info["mpi"] = false;  // no distributed-memory build yet
  info["compiler"] = __VERSION__;
  return info;
}

std::string version_text() {
  const Json info = build_info();
  return "sloshsph " + info["version"].get<std::string>() + " (commit " +
         info["commit"].get<std::string>() + ")\n" +
         "  viz (VTK output, renders): " + (info["viz"].get<bool>() ? "on" : "off") + "\n" +
         "  pair loops: " + info["pair_loops"].get<std::string>() + "\n" + "  OpenMP: up to " +
         std::to_string(info["openmp_max_threads"].get<int>()) + " threads\n" +
         "  MPI: " + (info["mpi"].get<bool>() ? "on" : "off") + "\n" +
         "  compiler: " + info["compiler"].get<std::string>() + "\n" +
         "  shipped cases: " + shipped_cases_dir().string() + "\n";
}

}  // namespace sloshsph::app
