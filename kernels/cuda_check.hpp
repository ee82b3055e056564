// Every CUDA runtime call is checked: a failure throws BackendUnavailable naming the call,
// the file and line and the CUDA error text.
#pragma once
#include <cuda_runtime.h>

#include <string>

#include "coxa/error.hpp"

#define COXA_CUDA_CHECK(call)                                                                  \
  do {                                                                                         \
    const cudaError_t coxa_cuda_err = (call);                                                  \
    if (coxa_cuda_err != cudaSuccess)                                                          \
      throw ::coxa::BackendUnavailable(std::string("CUDA call ") + #call + " failed at " +     \
                                       __FILE__ + ":" + std::to_string(__LINE__) + ": " +      \
                                       cudaGetErrorString(coxa_cuda_err));                     \
  } while (0)
