// Picks a backend by name; "auto" prefers CUDA when it is built and a device is visible.
#include <spdlog/spdlog.h>

#include "coxa/backend.hpp"
#include "sweep/backend_detail.hpp"
#include "coxa/error.hpp"

namespace coxa {

bool cuda_backend_available() { return detail::cuda_device_present(); }

std::string cuda_backend_unavailable_reason() {
  return cuda_backend_available() ? std::string() : detail::cuda_status_text();
}

std::unique_ptr<Backend> make_backend(const std::string& name, int threads) {
  if (name == "cpu") return detail::make_cpu_backend(threads);
  if (name == "cuda") return detail::make_cuda_backend(threads);
  if (name == "auto") {
    if (cuda_backend_available()) {
      auto backend = detail::make_cuda_backend(threads);
      spdlog::info("backend auto: using CUDA on {}", backend->device());
      return backend;
    }
    spdlog::info("backend auto: using the CPU ({})", detail::cuda_status_text());
    return detail::make_cpu_backend(threads);
  }
  throw ConfigError("backend '" + name + "' is not known; expected one of auto, cpu, cuda");
}

}  // namespace coxa
