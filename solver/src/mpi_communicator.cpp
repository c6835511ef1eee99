#include "sloshsph/mpi_communicator.hpp"

#include <climits>
#include <stdexcept>
#include <string>

namespace sloshsph {
namespace {

void check(int code, const char* call) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw std::runtime_error(std::string(call) + " failed: " + std::string(text, length));
}

int as_count(std::size_t bytes) {
  if (bytes > static_cast<std::size_t>(INT_MAX)) {
    throw std::length_error("MPI message of " + std::to_string(bytes) + " bytes, over INT_MAX");
  }
  return static_cast<int>(bytes);
}

}  // namespace

MpiCommunicator::MpiCommunicator(MPI_Comm comm) : comm_(comm) {
  check(MPI_Comm_rank(comm_, &rank_), "MPI_Comm_rank");
  check(MPI_Comm_size(comm_, &size_), "MPI_Comm_size");
}

double MpiCommunicator::max(double value) const {
  double out = value;
  check(MPI_Allreduce(&value, &out, 1, MPI_DOUBLE, MPI_MAX, comm_), "MPI_Allreduce");
  return out;
}

double MpiCommunicator::min(double value) const {
  double out = value;
  check(MPI_Allreduce(&value, &out, 1, MPI_DOUBLE, MPI_MIN, comm_), "MPI_Allreduce");
  return out;
}

bool MpiCommunicator::any(bool value) const {
  int in = value ? 1 : 0, out = 0;
  check(MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, comm_), "MPI_Allreduce");
  return out != 0;
}

void MpiCommunicator::sum(std::vector<std::int64_t>& values) const {
  check(MPI_Allreduce(MPI_IN_PLACE, values.data(), as_count(values.size()), MPI_INT64_T, MPI_SUM,
                      comm_),
        "MPI_Allreduce");
}

std::vector<ByteBuffer> MpiCommunicator::exchange(std::vector<ByteBuffer> outgoing) const {
  const auto ranks = static_cast<std::size_t>(size_);
  if (outgoing.size() != ranks) throw std::logic_error("exchange: one buffer per rank");
  std::vector<int> send_counts(ranks), receive_counts(ranks), send_offsets(ranks),
      receive_offsets(ranks);
  for (std::size_t r = 0; r < ranks; ++r) send_counts[r] = as_count(outgoing[r].size());
  send_counts[static_cast<std::size_t>(rank_)] = 0;  // the own buffer stays here
  check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, comm_),
        "MPI_Alltoall");
  ByteBuffer send, receive;
  std::size_t total_send = 0, total_receive = 0;
  for (std::size_t r = 0; r < ranks; ++r) {
    send_offsets[r] = as_count(total_send);
    receive_offsets[r] = as_count(total_receive);
    total_send += static_cast<std::size_t>(send_counts[r]);
    total_receive += static_cast<std::size_t>(receive_counts[r]);
  }
  send.resize(total_send);
  receive.resize(total_receive);
  for (std::size_t r = 0; r < ranks; ++r) {
    if (send_counts[r] > 0) {
      std::copy(outgoing[r].begin(), outgoing[r].end(),
                send.begin() + static_cast<long>(send_offsets[r]));
    }
  }
  check(
      MPI_Alltoallv(send.data(), send_counts.data(), send_offsets.data(), MPI_BYTE, receive.data(),
                    receive_counts.data(), receive_offsets.data(), MPI_BYTE, comm_),
      "MPI_Alltoallv");
  std::vector<ByteBuffer> incoming(ranks);
  for (std::size_t r = 0; r < ranks; ++r) {
    if (static_cast<int>(r) == rank_) {
      incoming[r] = std::move(outgoing[r]);
      continue;
    }
    const auto first = receive.begin() + static_cast<long>(receive_offsets[r]);
    incoming[r].assign(first, first + receive_counts[r]);
  }
  return incoming;
}

}  // namespace sloshsph
