// Every CUDA runtime call is checked: a failure throws BackendUnavailable naming
// the call, the file and line and the library's error text.
#pragma once
#include <cuda_runtime.h>

#include <string>

#include "coxa/error.hpp"

namespace coxa::cuda {
[[noreturn]] inline void throw_call_failed(const char* library, const char* call, const char* file, int line,
                                           const std::string& why) {
  throw BackendUnavailable(std::string(library) + " call " + call + " failed at " + file + ":" +
                           std::to_string(line) + ": " + why);
}
}  // namespace coxa::cuda

#define COXA_CUDA_CHECK(call)                                                                  \
  do {                                                                                         \
    const cudaError_t coxa_cuda_err = (call);                                                  \
    if (coxa_cuda_err != cudaSuccess)                                                          \
      ::coxa::cuda::throw_call_failed("CUDA", #call, __FILE__, __LINE__,                       \
                                      cudaGetErrorString(coxa_cuda_err));                      \
  } while (0)
