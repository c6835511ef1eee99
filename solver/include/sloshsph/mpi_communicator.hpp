#pragma once
// The Communicator on MPI (library sloshsph_mpi, built where MPI is found): the solver itself
// never includes mpi.h.
#include <mpi.h>

#include "sloshsph/communicator.hpp"

namespace sloshsph {

class MpiCommunicator final : public Communicator {
 public:
  // The communicator must outlive this object; MPI must be initialised.
  explicit MpiCommunicator(MPI_Comm comm = MPI_COMM_WORLD);
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  double max(double value) const override;
  double min(double value) const override;
  bool any(bool value) const override;
  void sum(std::vector<std::int64_t>& values) const override;
  std::vector<ByteBuffer> exchange(std::vector<ByteBuffer> outgoing) const override;

 private:
  MPI_Comm comm_;
  int rank_ = 0;
  int size_ = 1;
};

}  // namespace sloshsph
