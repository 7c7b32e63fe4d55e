// The processes of a run and the few collectives data-parallel training needs, on MPI (Open MPI)
// when airlane was built with it and started by mpirun; otherwise one process and plain copies.
// Every collective is called by every rank in the same order. Only the main thread calls them.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace airlane::train {

class Comm {
 public:
  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }
  // every rank's `mine` (counts[r] elements from rank r) into `all`, in rank order; `mine` may
  // point into `all` at rank_'s place (in place)
  void allgather(const float* mine, float* all, const std::vector<int>& counts) const;
  void allgather(const double* mine, double* all, const std::vector<int>& counts) const;
  // rank r sends send_counts[k] floats (consecutive blocks, in k order) to each rank k and gets
  // recv_counts[r] floats from each rank r into recv (consecutive blocks, in r order)
  void alltoall(const float* send, const std::vector<int>& send_counts, float* recv,
                const std::vector<int>& recv_counts) const;
  // every rank's bytes, in rank order
  std::vector<std::string> allgather_bytes(const std::string& mine) const;
  // rank 0's bytes on every rank
  void broadcast(std::string& bytes) const;
  // the file as rank 0 reads it, on every rank (inputs need not be on every host)
  std::string read_file(const std::string& path) const;
  int64_t max(int64_t v) const;
  int64_t sum(int64_t v) const;
  // ends every rank with `code` (MPI_Abort), after a message on stderr
  [[noreturn]] void abort(int code) const;

  // the process's communicator: MPI_COMM_WORLD after init_mpi, else one rank
  static const Comm& world();
  // under mpirun (OMPI_COMM_WORLD_SIZE set) starts MPI; a no-op otherwise or without MPI support
  static void init_mpi(int* argc, char*** argv);
  static void finalize_mpi();

 private:
  int rank_ = 0, size_ = 1;
};

// the block [lo, hi) of n items that part k of `parts` owns (contiguous, sizes differ by <= 1)
inline int block_lo(int n, int parts, int k) { return int(int64_t(n) * k / parts); }

}  // namespace airlane::train
