#include <cuda_runtime.h>

#include <cstdio>

#include "device_info.hpp"

namespace coxa::cuda {

namespace {
std::string& last_error() {
  static std::string text;
  return text;
}
}  // namespace

int device_count() {
  int n = 0;
  const cudaError_t err = cudaGetDeviceCount(&n);
  if (err != cudaSuccess) {
    last_error() = cudaGetErrorString(err);
    (void)cudaGetLastError();  // clear the error so later calls start clean
    return 0;
  }
  if (n == 0) last_error() = "no CUDA device";
  return n;
}

std::string device_name(int device) {
  cudaDeviceProp prop{};
  if (cudaGetDeviceProperties(&prop, device) != cudaSuccess) return "unknown CUDA device";
  char buf[320];
  std::snprintf(buf, sizeof buf, "%s (sm_%d%d)", prop.name, prop.major, prop.minor);
  return buf;
}

std::string runtime_error_text() { return last_error(); }

}  // namespace coxa::cuda
