// The backends' factories behind make_backend (backend_factory.cpp): the CPU backend, and the
// CUDA backend (kernels/cuda_backend.cpp, or its stub when the build has no CUDA).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "coxa/backend.hpp"

namespace coxa::detail {
std::unique_ptr<Backend> make_cpu_backend(int threads);
std::unique_ptr<Backend> make_cuda_backend(int threads);  // throws BackendUnavailable when not built
// The CUDA backend with each chunk split over the GPUs `devices` names, one part each (an index
// may repeat: the tests split chunks over parts of one GPU, to run the multi-GPU split there).
std::unique_ptr<Backend> make_cuda_backend_on(int threads, const std::vector<int>& devices);
bool cuda_device_present();
std::string cuda_status_text();
}  // namespace coxa::detail
