#include "rank_session.hpp"

#include <cstdio>
#include <cstdlib>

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

}  // namespace

RankSession::RankSession() {
#ifdef SLOSHSPH_HAVE_MPI
  if (started_by_an_mpi_launcher()) {
    int provided = 0;
    // Only the main thread calls MPI; OpenMP threads work between the calls.
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    initialised_mpi_ = true;
    communicator_ = std::make_unique<MpiCommunicator>(MPI_COMM_WORLD);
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
