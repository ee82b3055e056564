cmake_minimum_required(VERSION 3.24)
project(coxa VERSION 0.1.0 LANGUAGES C CXX)

# Why: the CUDA backend is optional. It is built when nvcc is found (or forced with
# -DCOXA_WITH_CUDA=ON); without it the backend is a stub that throws a clear error.
include(cmake/CoxaCuda.cmake)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(COXA_BUILD_TESTS "Build the test suite" ON)
option(COXA_BUILD_BENCH "Build the benchmarks" ON)
option(COXA_NATIVE "Optimise for the build machine's CPU (-march=native); OFF for binaries that must run on other CPUs" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
include(cmake/FindCoxaGdcm.cmake)
include(cmake/CoxaMpi.cmake)

add_subdirectory(src)
if(COXA_WITH_CUDA)
  add_subdirectory(kernels)
endif()

if(COXA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COXA_BUILD_BENCH)
  add_subdirectory(bench)
endif()

message(STATUS "coxa ${PROJECT_VERSION}: CUDA backend ${COXA_WITH_CUDA}, MPI cohort queue ${COXA_HAVE_MPI}")
