// The CUDA backend when coxa was built without CUDA: every entry point says so clearly.
// (Compiled only when COXA_WITH_CUDA is OFF; kernels/ provides the real one otherwise.)
#include "coxa/backend.hpp"
#include "sweep/backend_detail.hpp"
#include "coxa/error.hpp"

namespace coxa::detail {

std::unique_ptr<Backend> make_cuda_backend(int) {
  throw BackendUnavailable(
      "backend 'cuda' requested, but this coxa was built without CUDA (COXA_WITH_CUDA=OFF); "
      "rebuild with `cmake --preset cuda` on a machine with nvcc, or use --backend cpu");
}

std::unique_ptr<Backend> make_cuda_backend_on(int threads, const std::vector<int>&) {
  return make_cuda_backend(threads);  // throws: no CUDA in this build
}

bool cuda_device_present() { return false; }

std::string cuda_status_text() { return "this coxa was built without CUDA (COXA_WITH_CUDA=OFF)"; }

}  // namespace coxa::detail
