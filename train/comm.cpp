#include "train/comm.hpp"

#include "core/io.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#ifdef AIRLANE_HAVE_MPI
#include <mpi.h>
#endif

namespace airlane::train {

namespace {
Comm g_world;
[[maybe_unused]] bool g_mpi = false;
}  // namespace

const Comm& Comm::world() { return g_world; }

void Comm::init_mpi(int* argc, char*** argv) {
#ifdef AIRLANE_HAVE_MPI
  if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMIX_RANK") && !std::getenv("PMI_RANK")) return;
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_world.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &g_world.size_);
  g_mpi = true;
#else
  (void)argc, (void)argv;
  if (std::getenv("OMPI_COMM_WORLD_SIZE") && std::atoi(std::getenv("OMPI_COMM_WORLD_SIZE")) > 1) {
    std::fprintf(stderr, "error: started by mpirun, but this airlane was built without MPI (libopenmpi-dev)\n");
    std::exit(2);
  }
#endif
}

void Comm::finalize_mpi() {
#ifdef AIRLANE_HAVE_MPI
  if (g_mpi) MPI_Finalize();
  g_mpi = false;
#endif
}

void Comm::abort(int code) const {
#ifdef AIRLANE_HAVE_MPI
  if (g_mpi && size_ > 1) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

namespace {
template <class T>
void gather_copy(const T* mine, T* all, const std::vector<int>& counts, int rank) {
  std::size_t off = 0;
  for (int r = 0; r < rank; ++r) off += std::size_t(counts[r]);
  if (all + off != mine) std::memmove(all + off, mine, sizeof(T) * std::size_t(counts[rank]));
}
}  // namespace

#ifdef AIRLANE_HAVE_MPI
namespace {
template <class T>
void mpi_allgather(const T* mine, T* all, const std::vector<int>& counts, int rank, MPI_Datatype type) {
  static thread_local std::vector<int> displ;
  displ.resize(counts.size());
  int off = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) displ[r] = off, off += counts[r];
  gather_copy(mine, all, counts, rank);
  MPI_Allgatherv(MPI_IN_PLACE, 0, type, all, counts.data(), displ.data(), type, MPI_COMM_WORLD);
}
}  // namespace
#endif

void Comm::allgather(const float* mine, float* all, const std::vector<int>& counts) const {
#ifdef AIRLANE_HAVE_MPI
  if (size_ > 1) return mpi_allgather(mine, all, counts, rank_, MPI_FLOAT);
#endif
  gather_copy(mine, all, counts, rank_);
}

void Comm::allgather(const double* mine, double* all, const std::vector<int>& counts) const {
#ifdef AIRLANE_HAVE_MPI
  if (size_ > 1) return mpi_allgather(mine, all, counts, rank_, MPI_DOUBLE);
#endif
  gather_copy(mine, all, counts, rank_);
}

void Comm::alltoall(const float* send, const std::vector<int>& send_counts, float* recv,
                    const std::vector<int>& recv_counts) const {
#ifdef AIRLANE_HAVE_MPI
  if (size_ > 1) {
    static thread_local std::vector<int> sd, rd;
    sd.resize(send_counts.size()), rd.resize(recv_counts.size());
    for (std::size_t r = 0, a = 0, b = 0; r < sd.size(); ++r) {
      sd[r] = int(a), rd[r] = int(b);
      a += std::size_t(send_counts[r]), b += std::size_t(recv_counts[r]);
    }
    MPI_Alltoallv(send, send_counts.data(), sd.data(), MPI_FLOAT, recv, recv_counts.data(), rd.data(), MPI_FLOAT,
                  MPI_COMM_WORLD);
    return;
  }
#endif
  std::memmove(recv, send, sizeof(float) * std::size_t(send_counts[0]));
}

std::vector<std::string> Comm::allgather_bytes(const std::string& mine) const {
  std::vector<std::string> out(static_cast<std::size_t>(size_));
#ifdef AIRLANE_HAVE_MPI
  if (size_ > 1) {
    int n = int(mine.size());
    if (mine.size() > std::size_t(1) << 30) throw std::runtime_error("MPI: more than 1 GiB from one rank");
    const std::size_t R = static_cast<std::size_t>(size_);
    std::vector<int> counts(R), displ(R);
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    int64_t total = 0;
    for (std::size_t r = 0; r < R; ++r) displ[r] = int(total), total += counts[r];
    if (total > int64_t(1) << 31) throw std::runtime_error("MPI: more than 2 GiB gathered");
    std::string all(std::size_t(total), '\0');
    MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displ.data(), MPI_BYTE, MPI_COMM_WORLD);
    for (std::size_t r = 0; r < R; ++r) out[r] = all.substr(std::size_t(displ[r]), std::size_t(counts[r]));
    return out;
  }
#endif
  out[0] = mine;
  return out;
}

void Comm::broadcast(std::string& bytes) const {
#ifdef AIRLANE_HAVE_MPI
  if (size_ > 1) {
    int64_t n = int64_t(bytes.size());
    MPI_Bcast(&n, 1, MPI_INT64_T, 0, MPI_COMM_WORLD);
    bytes.resize(std::size_t(n));
    for (int64_t off = 0; off < n; off += int64_t(1) << 30) {
      int part = int(std::min<int64_t>(n - off, int64_t(1) << 30));
      MPI_Bcast(bytes.data() + off, part, MPI_BYTE, 0, MPI_COMM_WORLD);
    }
  }
#else
  (void)bytes;
#endif
}

std::string Comm::read_file(const std::string& path) const {
  std::string bytes;
  if (rank_ == 0) bytes = core::read_file(path);  // an error here ends the run (main aborts every rank)
  broadcast(bytes);
  return bytes;
}

int64_t Comm::max(int64_t v) const {
#ifdef AIRLANE_HAVE_MPI
  if (size_ > 1) MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT64_T, MPI_MAX, MPI_COMM_WORLD);
#endif
  return v;
}

int64_t Comm::sum(int64_t v) const {
#ifdef AIRLANE_HAVE_MPI
  if (size_ > 1) MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
#endif
  return v;
}

}  // namespace airlane::train
