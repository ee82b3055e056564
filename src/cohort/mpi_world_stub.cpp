// MpiWorld without MPI (CMake found none): always a world of one rank. Under mpirun each rank
// of such a build would run the whole cohort, so a launcher's environment is refused.
#include <cstdlib>

#include "cohort/mpi_world.hpp"
#include "coxa/error.hpp"

namespace coxa::cohort {

MpiWorld::MpiWorld() {
  const char* size = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (size == nullptr) size = std::getenv("PMI_SIZE");
  if (size != nullptr && std::atoi(size) > 1)
    throw ConfigError("coxa was built without MPI (no MPI found at configure time) but was "
                      "started by an MPI launcher with several ranks; rebuild with MPI, or use "
                      "--shard i/n to split a cohort between processes");
}
MpiWorld::~MpiWorld() = default;
bool MpiWorld::built_with_mpi() { return false; }
std::optional<std::size_t> MpiWorld::request_row() { return std::nullopt; }
void MpiWorld::send_result(std::size_t, const std::string&) {}
void MpiWorld::send_done() {}
void MpiWorld::serve(const std::function<std::optional<std::size_t>()>&,
                     const std::function<void(std::size_t, const std::string&)>&) {}
void MpiWorld::abort(int) {}

}  // namespace coxa::cohort
