#pragma once
// The ranks of a run (issue 18). A process that an MPI launcher started (mpirun, mpiexec:
// Open MPI's OMPI_COMM_WORLD_SIZE, or PMI_SIZE / PMIX_RANK) initialises MPI and runs its share
// of a decomposed case; any other process, and every build without MPI, is one rank and never
// touches MPI.
#include <memory>

#include "sloshsph/communicator.hpp"

namespace sloshsph::app {

class RankSession {
 public:
  RankSession();
  ~RankSession();  // MPI_Finalize where MPI was initialised
  RankSession(const RankSession&) = delete;
  RankSession& operator=(const RankSession&) = delete;

  const Communicator& communicator() const { return *communicator_; }
  int rank() const { return communicator_->rank(); }
  int size() const { return communicator_->size(); }
  bool root() const { return rank() == 0; }
  // Ends every rank with this status after a failure only some ranks saw (an output error
  // on rank 0, an exception): MPI_Abort, so that no rank waits for the others for ever. Returns
  // the status where there is one rank.
  int stop_all(int status) const;

 private:
  bool initialised_mpi_ = false;
  std::unique_ptr<Communicator> communicator_;
};

}  // namespace sloshsph::app
