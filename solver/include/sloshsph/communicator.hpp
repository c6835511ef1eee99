#pragma once
// What the domain decomposition needs from a message-passing layer, and nothing more: the rank,
// exact reductions (max, min, logical or, integer sums: the same result in any order, so runs
// stay bit-identical at any rank count) and one personalised all-to-all of bytes. The solver
// library knows only this interface; `sloshsph_mpi` implements it on MPI (mpi_communicator.hpp),
// so a build without MPI keeps the solver whole.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sloshsph {

using ByteBuffer = std::vector<std::byte>;

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;

  // All ranks call these collectively, in the same order.
  virtual double max(double value) const = 0;
  virtual double min(double value) const = 0;
  virtual bool any(bool value) const = 0;
  // Element-wise sum over the ranks, in place (integers: exact).
  virtual void sum(std::vector<std::int64_t>& values) const = 0;
  // outgoing[r] goes to rank r (outgoing has size() entries; the own one is returned as is);
  // returns, for every rank r, what r sent to this one.
  virtual std::vector<ByteBuffer> exchange(std::vector<ByteBuffer> outgoing) const = 0;
};

// One rank: every reduction is the value itself. A decomposition on it is a whole-domain run
// that exercises the same code paths as many ranks.
class SingleRankCommunicator final : public Communicator {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  double max(double value) const override { return value; }
  double min(double value) const override { return value; }
  bool any(bool value) const override { return value; }
  void sum(std::vector<std::int64_t>&) const override {}
  std::vector<ByteBuffer> exchange(std::vector<ByteBuffer> outgoing) const override {
    return outgoing;
  }
};

}  // namespace sloshsph
