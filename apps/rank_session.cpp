#include "rank_session.hpp"

#include <climits>
#include <cstdio>
#include <cstdlib>

#ifdef __GLIBC__
#include <malloc.h>
#endif

#ifdef SLOSHSPH_HAVE_MPI
#include "sloshsph/mpi_communicator.hpp"
#endif

namespace sloshsph::app {
namespace {

bool started_by_an_mpi_launcher() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"}) {
    if (std::getenv(name)) return true;
  }
  return false;
}

// A decomposed run allocates and frees blocks of 0.1 to 30 MB at every neighbour rebuild
// (migration, the halo, the renumbering) and every gather. Above glibc's mmap threshold each
// is a fresh mapping whose pages fault in, zeroed, on first touch, and trimming hands freed
// heap back to the kernel: on the 80 % tank page faults took 9 % of one rank's samples, and
// with blocks up to 32 MiB (glibc's largest threshold) taken from the heap and no trimming, 2
// ranks step 30 % faster (bench/README.md, issue 18). Settings the user made win.
void keep_freed_memory_for_reuse() {
#ifdef __GLIBC__
  for (const char* name : {"MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "GLIBC_TUNABLES"}) {
    if (std::getenv(name)) return;
  }
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, INT_MAX);
#endif
}

}  // namespace

RankSession::RankSession() {
#ifdef SLOSHSPH_HAVE_MPI
  if (started_by_an_mpi_launcher()) {
    int provided = 0;
    // Only the main thread calls MPI; OpenMP threads work between the calls.
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    initialised_mpi_ = true;
    communicator_ = std::make_unique<MpiCommunicator>(MPI_COMM_WORLD);
    if (communicator_->size() > 1) keep_freed_memory_for_reuse();
    return;
  }
#else
  if (started_by_an_mpi_launcher()) {
    std::fprintf(stderr,
                 "warning: started by an MPI launcher, but this sloshsph was built without MPI: "
                 "every rank runs the whole case alone\n");
  }
#endif
  communicator_ = std::make_unique<SingleRankCommunicator>();
}

RankSession::~RankSession() {
#ifdef SLOSHSPH_HAVE_MPI
  communicator_.reset();
  if (initialised_mpi_) MPI_Finalize();
#endif
}

int RankSession::stop_all(int status) const {
#ifdef SLOSHSPH_HAVE_MPI
  if (initialised_mpi_ && size() > 1) {
    std::fflush(stdout);
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, status);
  }
#endif
  return status;
}

}  // namespace sloshsph::app
