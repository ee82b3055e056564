find_package(GTest REQUIRED)
include(GoogleTest)

# The tests by kind, one executable each (ctest -L unit | equivalence | cli):
#   unit/         one stage's behaviour against closed forms, invariances and known answers;
#   equivalence/  formulations and solvers against each other on seeded random inputs (the
#                 batched and fused sweeps against the direct one, the one-scan decision against
#                 the two-pass one, solve_contact against the Eigen oracle of reference_contact_solver);
#   cli/          end-to-end commands of the coxa executable (exit codes, files, --json).
# The GPU's equivalence tests (CUDA against the CPU) are in gpu/, an executable of their own.
function(add_test_kind kind)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*.cpp)
  set(target coxa_${kind}_tests)
  add_executable(${target} ${sources} ${CMAKE_CURRENT_SOURCE_DIR}/reference_contact_solver.cpp)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests
                                               ${HDF5_INCLUDE_DIRS})
  target_link_libraries(${target} PRIVATE coxa_pipeline GTest::gtest_main ${HDF5_C_LIBRARIES} ZLIB::ZLIB)
  target_compile_definitions(${target} PRIVATE
    COXA_BINARY="$<TARGET_FILE:coxa>"
    COXA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    COXA_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  add_dependencies(${target} coxa)
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${kind})
endfunction()
add_test_kind(unit)
add_test_kind(equivalence)
add_test_kind(cli)

# The GPU tests (and the backend's choice of device) in an executable of their own that links
# coxa_core and the CUDA backend only, not the segmentation's ITK: it is what travels to the
# GPU machine. Without a GPU (or without the CUDA build) every test in it says why and skips.
file(GLOB COXA_GPU_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gpu/*.cpp)
add_executable(coxa_gpu_tests ${COXA_GPU_TESTS})
# kernels/ for the one table of kernel policies (plain C++, also without the CUDA build).
target_include_directories(coxa_gpu_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests
                                                  ${PROJECT_SOURCE_DIR}/kernels)
target_link_libraries(coxa_gpu_tests PRIVATE coxa_core GTest::gtest_main)
if(COXA_WITH_CUDA)
  target_link_libraries(coxa_gpu_tests PRIVATE coxa_cuda)
endif()
target_compile_definitions(coxa_gpu_tests PRIVATE
  COXA_BINARY="$<TARGET_FILE:coxa>"
  COXA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  COXA_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
gtest_discover_tests(coxa_gpu_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
