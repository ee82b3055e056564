# Decide whether the CUDA backend is built.
# COXA_WITH_CUDA defaults to ON exactly when a CUDA compiler is found at configure time.
include(CheckLanguage)
if(NOT DEFINED CMAKE_CUDA_COMPILER AND NOT DEFINED ENV{CUDACXX})
  # nvcc is often installed off PATH; look where the CUDA packages put it.
  find_program(COXA_NVCC nvcc HINTS /usr/local/cuda/bin /usr/local/cuda-13.0/bin)
  if(COXA_NVCC)
    set(CMAKE_CUDA_COMPILER "${COXA_NVCC}" CACHE FILEPATH "CUDA compiler")
  endif()
endif()
check_language(CUDA)
if(CMAKE_CUDA_COMPILER)
  set(_coxa_cuda_default ON)
else()
  set(_coxa_cuda_default OFF)
endif()
option(COXA_WITH_CUDA "Build the CUDA sweep backend (default: ON when nvcc is found)" ${_coxa_cuda_default})
if(COXA_WITH_CUDA)
  if(NOT CMAKE_CUDA_COMPILER)
    message(FATAL_ERROR "COXA_WITH_CUDA=ON but no CUDA compiler was found; install the CUDA toolkit "
                        "or configure with -DCOXA_WITH_CUDA=OFF (preset 'cpu')")
  endif()
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    # sm_90 (H100/H200) as real code plus PTX so newer cards can JIT it.
    set(CMAKE_CUDA_ARCHITECTURES 90-real 90-virtual)
  endif()
  enable_language(CUDA)
  set(CMAKE_CUDA_STANDARD 17)  # CMake 3.25 knows no CUDA 20 dialect
  set(CMAKE_CUDA_STANDARD_REQUIRED ON)
endif()
