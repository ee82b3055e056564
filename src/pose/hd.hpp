// COXA_HD marks the per-pose physics functions that both backends call: plain inline
// functions on the host, __host__ __device__ when compiled by nvcc. Nothing here includes a
// CUDA header, so the public headers stay CUDA-free.
#pragma once
#if defined(__CUDACC__)
#define COXA_HD __host__ __device__ __forceinline__
#else
#define COXA_HD inline
#endif
