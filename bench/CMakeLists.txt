# Benchmarks (Google Benchmark, JSON output). The smoke size runs under ctest so CI keeps the
# benchmark building and producing valid JSON; full runs are recorded in bench/RESULTS.md.
find_package(benchmark REQUIRED)

add_executable(coxa_bench_single_pose bench_single_pose.cpp)
target_link_libraries(coxa_bench_single_pose PRIVATE coxa_core benchmark::benchmark)

add_executable(coxa_bench_prepare_ct bench_prepare_ct.cpp)
target_link_libraries(coxa_bench_prepare_ct PRIVATE coxa_segmentation coxa_core benchmark::benchmark)
target_compile_definitions(coxa_bench_prepare_ct PRIVATE COXA_BINARY="$<TARGET_FILE:coxa>"
                                                         COXA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(coxa_bench_prepare_ct coxa)

add_executable(coxa_bench_sweep bench_sweep.cpp)
target_link_libraries(coxa_bench_sweep PRIVATE coxa_core benchmark::benchmark)

add_executable(coxa_bench_pose_stages bench_pose_stages.cpp)
target_link_libraries(coxa_bench_pose_stages PRIVATE coxa_core benchmark::benchmark)

add_executable(coxa_bench_pose_coverage bench_pose_coverage.cpp)
target_link_libraries(coxa_bench_pose_coverage PRIVATE coxa_core benchmark::benchmark)
# src/ and tests/ for the old host code kept as the bitwise test's oracle (tests/pose_coverage_oracle.hpp).
target_include_directories(coxa_bench_pose_coverage PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)

add_executable(coxa_bench_robust_optimum bench_robust_optimum.cpp)
target_link_libraries(coxa_bench_robust_optimum PRIVATE coxa_core benchmark::benchmark)

if(COXA_BUILD_TESTS)
  # One benchmark at its smoke size, its JSON checked by run_smoke.cmake.
  function(add_bench_smoke name target filter)
    add_test(NAME bench_smoke_${name}
             COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:${target}> -DFILTER=${filter}
                     -DOUT=${CMAKE_CURRENT_BINARY_DIR}/smoke_${name}.json
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/run_smoke.cmake)
  endfunction()
  add_bench_smoke(single_pose coxa_bench_single_pose BM_SolvePose/13)
  add_bench_smoke(sweep coxa_bench_sweep BM_Sweep/13/0/1/8)
  add_bench_smoke(pose_stages coxa_bench_pose_stages BM_PoseStages/13/2)
  add_bench_smoke(pose_coverage coxa_bench_pose_coverage BM_PoseCoverageAt/5/2/0)
  add_bench_smoke(robust_optimum coxa_bench_robust_optimum BM_RobustOptimum/11/3/4/1000/0)
  add_bench_smoke(prepare_ct coxa_bench_prepare_ct BM_PrepareCt/128/112)
  # The end-to-end sweep (the user's command) at its smoke size: a small phantom, 100 poses.
  add_test(NAME bench_smoke_sweep_e2e
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_sweep_e2e.sh $<TARGET_FILE:coxa>
                   ${CMAKE_CURRENT_BINARY_DIR}/smoke_sweep_e2e cpu 100 small)
  # CI's regression check on the CPU speed of the user's command: a ratio against a calibration
  # in the same run (bench/check_cpu_regression.sh, bench/cpu_regression_baseline.json).
  add_test(NAME bench_regression_cpu_sweep
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_cpu_regression.sh $<TARGET_FILE:coxa>
                   $<TARGET_FILE:coxa_bench_sweep> ${CMAKE_CURRENT_BINARY_DIR}/regression_cpu_sweep)
  set_tests_properties(bench_regression_cpu_sweep PROPERTIES RUN_SERIAL TRUE)
  add_test(NAME bench_smoke_cohort
           COMMAND ${CMAKE_COMMAND}
                   -DSCRIPT=${CMAKE_CURRENT_SOURCE_DIR}/bench_cohort.sh
                   -DCOXA=$<TARGET_FILE:coxa>
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/smoke_cohort
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cohort_smoke.cmake)
endif()

# The GPU sweep benchmark (built with the CUDA backend; prints {"skipped": ...} without a GPU).
if(COXA_WITH_CUDA)
  add_executable(coxa_bench_cuda_sweep bench_cuda_sweep.cpp)
  target_include_directories(coxa_bench_cuda_sweep PRIVATE ${PROJECT_SOURCE_DIR}/kernels)
  target_link_libraries(coxa_bench_cuda_sweep PRIVATE coxa_cuda coxa_core)
  if(COXA_BUILD_TESTS)
    add_test(NAME bench_smoke_cuda_sweep
             COMMAND coxa_bench_cuda_sweep --poses 100 --rings 13 --cpu-poses 100)
  endif()
endif()
