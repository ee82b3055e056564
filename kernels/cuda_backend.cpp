// The CUDA backend's entry points. Device discovery is real; the batched pose engine (the
// GPU sweep issue of the roadmap) plugs in behind solve_batch. Until then a CUDA build says
// clearly that the GPU engine is not there yet instead of silently running on the CPU.
#include <fmt/format.h>

#include "coxa/backend.hpp"
#include "coxa/error.hpp"
#include "device_info.hpp"

namespace coxa::detail {

namespace {
class CudaBackend final : public Backend {
 public:
  CudaBackend() : device_(cuda::device_name(0)) {}
  std::string name() const override { return "cuda"; }
  std::string device() const override { return device_; }
  std::vector<ContactResult> solve_batch(const JointModel&,
                                         const std::vector<MechanicsParams>&) override {
    throw BackendUnavailable("the CUDA pose engine is not in this version yet; use --backend cpu");
  }
  void sweep(const SweepRequest&, const ChunkConsumer&, const ProgressCallback&) override {
    throw BackendUnavailable("the CUDA sweep engine is not in this version yet; use --backend cpu");
  }

 private:
  std::string device_;
};
}  // namespace

bool cuda_device_present() { return cuda::device_count() > 0; }

std::string cuda_status_text() {
  const int n = cuda::device_count();
  if (n == 0)
    return fmt::format("built with CUDA, but no CUDA device is visible ({})",
                       cuda::runtime_error_text());
  return fmt::format("{} CUDA device(s), first: {}", n, cuda::device_name(0));
}

std::unique_ptr<Backend> make_cuda_backend() {
  if (!cuda_device_present())
    throw BackendUnavailable("backend 'cuda' requested, but " + cuda_status_text() +
                             "; use --backend cpu or auto");
  return std::make_unique<CudaBackend>();
}

}  // namespace coxa::detail
