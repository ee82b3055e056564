find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB COXA_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(coxa_unit_tests ${COXA_UNIT_TESTS} ${CMAKE_CURRENT_SOURCE_DIR}/reference_contact_solver.cpp)
target_include_directories(coxa_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests
                                                   ${HDF5_INCLUDE_DIRS})
target_link_libraries(coxa_unit_tests PRIVATE coxa_segmentation coxa_core GTest::gtest_main
                                              ${HDF5_C_LIBRARIES} ZLIB::ZLIB)
if(COXA_WITH_CUDA)
  target_link_libraries(coxa_unit_tests PRIVATE coxa_cuda)
endif()
target_compile_definitions(coxa_unit_tests PRIVATE
  COXA_BINARY="$<TARGET_FILE:coxa>"
  COXA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  COXA_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(coxa_unit_tests coxa)
gtest_discover_tests(coxa_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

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
