# libFuzzer targets (COXA_FUZZ=ON, clang only; tools/fuzz.sh builds and runs them, docs/limits.md
# "Fuzzing and sanitizers"). The libraries are compiled with -fsanitize=fuzzer-no-link,address,
# undefined by the option block of the top-level CMakeLists.txt, so coverage reaches into
# coxa's readers; only these executables link libFuzzer's main.
set(COXA_FUZZ_LINK -fsanitize=fuzzer,address,undefined)

function(coxa_fuzz_target name source)
  add_executable(coxa_fuzz_${name} ${source})
  target_include_directories(coxa_fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${HDF5_INCLUDE_DIRS})
  target_link_libraries(coxa_fuzz_${name} PRIVATE coxa_model ${HDF5_C_LIBRARIES})
  target_link_options(coxa_fuzz_${name} PRIVATE ${COXA_FUZZ_LINK})
  target_compile_definitions(coxa_fuzz_${name} PRIVATE ${ARGN})
  set_target_properties(coxa_fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(coxa_fuzz_all coxa_fuzz_${name})
endfunction()

add_custom_target(coxa_fuzz_all)
coxa_fuzz_target(nifti fuzz_ct_file.cpp COXA_FUZZ_CT_NIFTI)
coxa_fuzz_target(metaimage fuzz_ct_file.cpp)
coxa_fuzz_target(stl fuzz_mesh.cpp "COXA_FUZZ_MESH_EXT=\".stl\"")
coxa_fuzz_target(ply fuzz_mesh.cpp "COXA_FUZZ_MESH_EXT=\".ply\"")
coxa_fuzz_target(obj fuzz_mesh.cpp "COXA_FUZZ_MESH_EXT=\".obj\"")
coxa_fuzz_target(config fuzz_config.cpp)
coxa_fuzz_target(model fuzz_model.cpp)
coxa_fuzz_target(dicom fuzz_dicom.cpp)

# The seed writer is an ordinary program (no libFuzzer main), sanitized like the rest.
add_executable(coxa_fuzz_seeds make_seeds.cpp)
target_include_directories(coxa_fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR}/src ${HDF5_INCLUDE_DIRS})
target_link_libraries(coxa_fuzz_seeds PRIVATE coxa_model ${HDF5_C_LIBRARIES})
target_link_options(coxa_fuzz_seeds PRIVATE -fsanitize=address,undefined)
set_target_properties(coxa_fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
add_dependencies(coxa_fuzz_all coxa_fuzz_seeds)
