// MpiWorld over MPI (built when CMake finds it). See mpi_world.hpp for the protocol.
#include "cohort/mpi_world.hpp"

// Why: only MPI's C API is used; its deprecated C++ bindings would need libmpi_cxx.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "coxa/error.hpp"

namespace coxa::cohort {

namespace {

enum Tag : int { kRequest = 1, kRow = 2, kResult = 3, kDone = 4 };
constexpr long long kStop = -1;

bool started_by_launcher() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(var) != nullptr) return true;
  return false;
}

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw IoError(std::string("MPI: ") + what + " failed");
}

}  // namespace

MpiWorld::MpiWorld() {
  if (!started_by_launcher()) return;
  int provided = 0;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided), "MPI_Init_thread");
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  if (provided < MPI_THREAD_SERIALIZED && size_ > 1)
    throw ConfigError("the MPI library offers no MPI_THREAD_SERIALIZED support; run with --jobs 1");
}

MpiWorld::~MpiWorld() {
  if (initialised_) MPI_Finalize();
}

bool MpiWorld::built_with_mpi() { return true; }

std::optional<std::size_t> MpiWorld::request_row() {
  std::lock_guard lock(mutex_);
  const int zero = 0;
  check(MPI_Send(&zero, 1, MPI_INT, 0, kRequest, MPI_COMM_WORLD), "MPI_Send (request)");
  long long row = kStop;
  check(MPI_Recv(&row, 1, MPI_LONG_LONG, 0, kRow, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
        "MPI_Recv (row)");
  if (row == kStop) return std::nullopt;
  return static_cast<std::size_t>(row);
}

void MpiWorld::send_result(std::size_t row, const std::string& encoded) {
  std::lock_guard lock(mutex_);
  const std::string message = std::to_string(row) + "\n" + encoded;
  check(MPI_Send(message.data(), static_cast<int>(message.size()), MPI_CHAR, 0, kResult,
                 MPI_COMM_WORLD),
        "MPI_Send (result)");
}

void MpiWorld::send_done() {
  std::lock_guard lock(mutex_);
  const int zero = 0;
  check(MPI_Send(&zero, 1, MPI_INT, 0, kDone, MPI_COMM_WORLD), "MPI_Send (done)");
}

void MpiWorld::serve(const std::function<std::optional<std::size_t>()>& next_row,
                     const std::function<void(std::size_t, const std::string&)>& on_result) {
  int done = 0;
  while (done < size_ - 1) {
    int flag = 0;
    MPI_Status status;
    {
      std::lock_guard lock(mutex_);
      check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status), "MPI_Iprobe");
    }
    if (!flag) {
      // Why: polling, so that rank 0's own worker threads keep running; a request waits at
      // most this long.
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    const int source = status.MPI_SOURCE;
    if (status.MPI_TAG == kResult) {
      int count = 0;
      MPI_Get_count(&status, MPI_CHAR, &count);
      std::string message(static_cast<std::size_t>(count), '\0');
      check(MPI_Recv(message.data(), count, MPI_CHAR, source, kResult, MPI_COMM_WORLD,
                     MPI_STATUS_IGNORE),
            "MPI_Recv (result)");
      const auto newline = message.find('\n');
      on_result(std::stoull(message.substr(0, newline)), message.substr(newline + 1));
      continue;
    }
    int ignored = 0;
    check(MPI_Recv(&ignored, 1, MPI_INT, source, status.MPI_TAG, MPI_COMM_WORLD,
                   MPI_STATUS_IGNORE),
          "MPI_Recv");
    if (status.MPI_TAG == kDone) {
      ++done;
    } else if (status.MPI_TAG == kRequest) {
      const std::optional<std::size_t> row = next_row();
      const long long answer = row ? static_cast<long long>(*row) : kStop;
      check(MPI_Send(&answer, 1, MPI_LONG_LONG, source, kRow, MPI_COMM_WORLD), "MPI_Send (row)");
    }
  }
}

void MpiWorld::abort(int code) {
  if (initialised_ && size_ > 1) MPI_Abort(MPI_COMM_WORLD, code);
}

}  // namespace coxa::cohort
