// Plain C++ view of the CUDA runtime's device list (implemented in device_info.cu), so the
// backend code compiled by the host compiler never includes a CUDA header.
#pragma once
#include <string>

namespace coxa::cuda {

int device_count();                 // 0 when no device or no driver
std::string device_name(int device);  // "NVIDIA H100 80GB HBM3 (sm_90)"
std::string runtime_error_text();    // why device_count() is 0, if it is

}  // namespace coxa::cuda
