// The MPI side of a cohort run, behind a plain interface. mpi_world.cpp is built when CMake
// finds MPI (COXA_WITH_MPI); otherwise mpi_world_stub.cpp gives a world of one process.
// Protocol (dynamic work queue): rank 0 coordinates and also works; a worker thread on another
// rank asks rank 0 for the next row, processes it, sends the encoded result back and asks
// again; when no row is left rank 0 answers "stop". A rank whose threads have all stopped
// sends "done"; rank 0 serves until every other rank is done. Only rank 0 writes the summary.
#pragma once
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace coxa::cohort {

class MpiWorld {
 public:
  // Initialises MPI (thread level "serialized") when this build has MPI and the process was
  // started by an MPI launcher (mpirun, mpiexec, srun: their environment variables say so);
  // otherwise a world of one rank that never calls MPI.
  MpiWorld();
  ~MpiWorld();  // MPI_Finalize
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;

  static bool built_with_mpi();
  int rank() const { return rank_; }
  int size() const { return size_; }

  // Worker ranks (rank > 0), callable from any thread: the next row index to process, or
  // nullopt when the queue is empty.
  std::optional<std::size_t> request_row();
  // Worker ranks, any thread: one finished row back to rank 0.
  void send_result(std::size_t row, const std::string& encoded);
  // Worker ranks, once all local threads have stopped.
  void send_done();

  // Rank 0, one thread: serves the other ranks until each has sent "done". next_row hands out
  // a row (shared with rank 0's own threads; thread-safe); on_result takes a remote result.
  void serve(const std::function<std::optional<std::size_t>()>& next_row,
             const std::function<void(std::size_t, const std::string&)>& on_result);

  // Ends every rank after a fatal error on one (MPI_Abort); a no-op in a world of one.
  void abort(int code);

 private:
  int rank_ = 0, size_ = 1;
  bool initialised_ = false;
  std::mutex mutex_;  // MPI calls from several threads of one rank, one at a time
};

}  // namespace coxa::cohort
