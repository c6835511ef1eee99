// Issue 18: the dam break (Riemann dissipation, Molteni-Colagrossi diffusion; Adami walls, or
// others by the key=value arguments) stepped on the ranks of MPI_COMM_WORLD as a slab decomposition
// must be the one-process run bit for bit: every fluid array, the clock and the largest
// compression. With --restart DIR, the run instead goes through a stop after STEPS steps, rank 0's
// checkpoint in DIR and a continue from it (compare_decomposed_restart). With --balance cost the
// slabs follow the ranks' measured speeds instead of equal counts (SlabBalance::measured_cost).
// Usage: decomposition_mpi CASES_DIR STEPS [--restart DIR] [--balance cost] [key=value ...];
// exit 0 when identical.
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "../decomposition_check.hpp"
#include "sloshsph/mpi_communicator.hpp"

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int status = 0;
  try {
    if (argc < 3) throw std::invalid_argument("usage: decomposition_mpi CASES_DIR STEPS [k=v...]");
    const std::string cases = argv[1];
    const std::size_t steps = std::stoul(argv[2]);
    sloshsph::Json document = sloshsph::load_json_file(cases + "/dam_break.json");
    std::string restart_directory;
    sloshsph::SlabBalance balance = sloshsph::SlabBalance::particle_count;
    for (int i = 3; i < argc; ++i) {
      if (std::string(argv[i]) == "--restart" && i + 1 < argc) {
        restart_directory = argv[++i];
      } else if (std::string(argv[i]) == "--balance" && i + 1 < argc) {
        if (std::string(argv[++i]) != "cost") throw std::invalid_argument("--balance cost");
        balance = sloshsph::SlabBalance::measured_cost;
      } else {
        sloshsph::apply_override(document, argv[i]);
      }
    }
    const sloshsph::CaseSpec spec =
        sloshsph::parse_case(document, cases, sloshsph::pass_over_in_situ_output());
    const sloshsph::MpiCommunicator comm(MPI_COMM_WORLD);
    if (!restart_directory.empty() && comm.rank() == 0) {
      std::filesystem::create_directories(restart_directory);
    }
    const auto result =
        restart_directory.empty()
            ? sloshsph::testing::compare_decomposed_run(spec, comm, steps, balance)
            : sloshsph::testing::compare_decomposed_restart(spec, comm, steps, restart_directory);
    // Every rank's figures, in rank order.
    for (int r = 0; r < comm.size(); ++r) {
      if (r == comm.rank()) {
        std::printf(
            "rank %d of %d: %zu owned, largest halo %zu rows, %zu migrated, %zu B per "
            "halo update\n",
            r, comm.size(), result.owned, result.largest_halo, result.migrated, result.halo_bytes);
        std::fflush(stdout);
      }
      MPI_Barrier(MPI_COMM_WORLD);
    }
    if (comm.rank() == 0) {
      std::printf(
          "%zu particles, %zu steps (t = %.4f s) on %d ranks: %zu elements differ from "
          "one process%s%s\n",
          result.particles, result.steps, result.time, comm.size(), result.differing,
          result.differing ? "; first: " : " (bit for bit)", result.first_difference.c_str());
      status = result.differing == 0 ? 0 : 1;
    }
    // Each rank must also have done a share of the work once there is more than one.
    if (comm.size() > 1 && comm.any(result.owned == 0)) {
      if (comm.rank() == 0) std::printf("a rank owns no particles\n");
      status = 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "decomposition_mpi: %s\n", e.what());
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  MPI_Bcast(&status, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return status;
}
