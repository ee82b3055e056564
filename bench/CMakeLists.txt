# Benchmarks (Google Benchmark, JSON output). The smoke size runs under ctest so CI keeps the
# benchmark building and producing valid JSON; full runs are recorded in bench/RESULTS.md.
find_package(benchmark REQUIRED)

add_executable(coxa_bench_single_pose bench_single_pose.cpp)
target_link_libraries(coxa_bench_single_pose PRIVATE coxa_core benchmark::benchmark)

add_executable(coxa_bench_prepare_ct bench_prepare_ct.cpp)
target_link_libraries(coxa_bench_prepare_ct PRIVATE coxa_core benchmark::benchmark)

add_executable(coxa_bench_sweep bench_sweep.cpp)
target_link_libraries(coxa_bench_sweep PRIVATE coxa_core benchmark::benchmark)

add_executable(coxa_bench_pose_stages bench_pose_stages.cpp)
target_link_libraries(coxa_bench_pose_stages PRIVATE coxa_core benchmark::benchmark)

if(COXA_BUILD_TESTS)
  add_test(NAME bench_smoke_single_pose
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:coxa_bench_single_pose>
                   -DFILTER=BM_SolvePose/13
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/smoke_single_pose.json
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_smoke.cmake)
  add_test(NAME bench_smoke_sweep
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:coxa_bench_sweep>
                   -DFILTER=BM_Sweep/13/0/1/8
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/smoke_sweep.json
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_smoke.cmake)
  add_test(NAME bench_smoke_pose_stages
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:coxa_bench_pose_stages>
                   -DFILTER=BM_PoseStages/13/2
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/smoke_pose_stages.json
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_smoke.cmake)
  add_test(NAME bench_smoke_prepare_ct
           COMMAND ${CMAKE_COMMAND}
                   -DBENCH=$<TARGET_FILE:coxa_bench_prepare_ct>
                   -DFILTER=BM_PrepareCt/128/112
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/smoke_prepare_ct.json
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_smoke.cmake)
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
