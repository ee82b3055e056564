find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB COXA_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(coxa_unit_tests ${COXA_UNIT_TESTS})
target_include_directories(coxa_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests
                                                   ${HDF5_INCLUDE_DIRS})
target_link_libraries(coxa_unit_tests PRIVATE coxa_core GTest::gtest_main ${HDF5_C_LIBRARIES} ZLIB::ZLIB)
if(COXA_WITH_CUDA)
  target_link_libraries(coxa_unit_tests PRIVATE coxa_cuda)
endif()
target_compile_definitions(coxa_unit_tests PRIVATE
  COXA_BINARY="$<TARGET_FILE:coxa>"
  COXA_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  COXA_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(coxa_unit_tests coxa)
gtest_discover_tests(coxa_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
