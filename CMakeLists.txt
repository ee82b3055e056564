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
# With COXA_NATIVE off, an -march level every target CPU has (say x86-64-v3: AVX2 and FMA, what
# tools/build_for_device.sh builds for the GPU hosts, so their CPU backend is not timed on SSE2
# code); empty: the compiler's default (baseline x86-64).
set(COXA_CPU_ARCH "" CACHE STRING "-march for a portable build (COXA_NATIVE OFF), e.g. x86-64-v3; empty: the default")

# Sanitizers (docs/limits.md, "Fuzzing and sanitizers"). COXA_SANITIZE builds everything with
# AddressSanitizer + UndefinedBehaviorSanitizer (the `asan` preset: the whole test suite).
# COXA_FUZZ (clang only) adds libFuzzer's coverage instrumentation and the targets in fuzz/
# (the `fuzz` preset, tools/fuzz.sh). -fno-sanitize-recover: a UBSan finding fails the run
# instead of printing a line and carrying on, so a green run means no finding. -O1 (after the
# build type's -O3, so it wins): the level the sanitizers' documentation recommends, and half the
# compile time of -O3 with ASan (measured per file, docs/limits.md), which keeps CI's sanitizer
# build well inside its time on 2 cores.
option(COXA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(COXA_FUZZ "Build the libFuzzer targets in fuzz/ (clang; implies the sanitizers)" OFF)
if(COXA_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "COXA_FUZZ=ON needs clang (libFuzzer); CMAKE_CXX_COMPILER is "
                      "${CMAKE_CXX_COMPILER_ID}. Use the 'fuzz' preset or -DCMAKE_CXX_COMPILER=clang++")
endif()
if(COXA_SANITIZE OR COXA_FUZZ)
  set(coxa_sanitizers -O1 -fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g1)
  if(COXA_FUZZ)
    list(APPEND coxa_sanitizers -fsanitize=fuzzer-no-link)
  endif()
  add_compile_options("$<$<COMPILE_LANGUAGE:C,CXX>:${coxa_sanitizers}>")
  add_link_options(-fsanitize=address,undefined)
endif()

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
if(COXA_FUZZ)
  add_subdirectory(fuzz)
endif()

message(STATUS "coxa ${PROJECT_VERSION}: CUDA backend ${COXA_WITH_CUDA}, MPI cohort queue ${COXA_HAVE_MPI}")
