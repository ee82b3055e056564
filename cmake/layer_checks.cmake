# Layer checks: for each stage library, an executable that links every object of the library
# (WHOLE_ARCHIVE) with nothing but the library's own declared dependencies. A call from one
# layer into a layer it does not declare (one above it, or beside it) is then an undefined
# symbol, and the build fails here, naming the library - the layering of src/CMakeLists.txt
# and docs/architecture.md is enforced by the linker, not by review.
file(WRITE ${PROJECT_BINARY_DIR}/layer_check_main.cpp "int main() { return 0; }\n")
function(coxa_layer_check library)
  add_executable(layer_check_${library} ${PROJECT_BINARY_DIR}/layer_check_main.cpp)
  target_link_libraries(layer_check_${library} PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,${library}>")
  set_target_properties(layer_check_${library} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                        ${PROJECT_BINARY_DIR}/layer_checks)
endfunction()
foreach(library coxa_model coxa_sweep coxa_backends coxa_report coxa_cohort coxa_segmentation coxa_pipeline)
  coxa_layer_check(${library})
endforeach()
