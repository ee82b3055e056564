# One static library per layer; each links only the layers below it (docs/architecture.md):
#   coxa_model     config, io, imaging, geometry, mechanics, osteotomy, pose (the per-pose code
#                  and its tables): the joint model, its files and its physics
#   coxa_sweep     the pose driver, the CPU backend, the optimum          -> coxa_model
#   coxa_cuda      the CUDA backend (kernels/)                            -> coxa_sweep
#   coxa_backends  make_backend: the CPU backend, and CUDA or its stub    -> coxa_sweep, coxa_cuda
#   coxa_report    figures, HTML, ParaView                                -> coxa_sweep
#   coxa_cohort    manifests, patient folders, the MPI queue              -> coxa_model
#   coxa_segmentation (ITK)                                               -> coxa_model
#   coxa_pipeline  the use cases                                          -> all of the above
#   coxa           the command-line front end                             -> coxa_pipeline
# A layer check per library (layer_checks.cmake) links its every object with only its
# declared dependencies, so a call into a layer above (or beside) fails the build.
function(coxa_stage_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src
                                     PRIVATE ${HDF5_INCLUDE_DIRS})
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic)
  if(COXA_NATIVE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12 warns falsely inside its own AVX-512 intrinsics when Eigen uses them (GCC bug 105593).
    target_compile_options(${name} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wno-maybe-uninitialized>)
  endif()
endfunction()

file(GLOB COXA_MODEL_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/config/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/imaging/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/geometry/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mechanics/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/osteotomy/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pose/*.cpp)
coxa_stage_library(coxa_model ${COXA_MODEL_SOURCES})
target_link_libraries(coxa_model PUBLIC Eigen3::Eigen fmt::fmt spdlog::spdlog Threads::Threads
                                 PRIVATE ${HDF5_C_LIBRARIES} tomlplusplus::tomlplusplus coxa_gdcm ZLIB::ZLIB)
target_compile_definitions(coxa_model PUBLIC COXA_VERSION="${PROJECT_VERSION}"
                                             $<$<BOOL:${COXA_WITH_CUDA}>:COXA_WITH_CUDA=1>
                                      PRIVATE ${HDF5_DEFINITIONS})
if(COXA_NATIVE)
  # CXX only: nvcc takes no -march (its host compiler flags go through -Xcompiler).
  target_compile_options(coxa_model PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-march=native>)
elseif(COXA_CPU_ARCH)
  target_compile_options(coxa_model PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-march=${COXA_CPU_ARCH}>)
endif()

file(GLOB COXA_SWEEP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sweep/*.cpp)
list(FILTER COXA_SWEEP_SOURCES EXCLUDE REGEX ".*/(backend_factory|cuda_backend_stub)\\.cpp$")
coxa_stage_library(coxa_sweep ${COXA_SWEEP_SOURCES})
target_link_libraries(coxa_sweep PUBLIC coxa_model)

# make_backend above both backends, so the core never calls into the kernels that link it.
coxa_stage_library(coxa_backends ${CMAKE_CURRENT_SOURCE_DIR}/sweep/backend_factory.cpp
                   $<$<NOT:$<BOOL:${COXA_WITH_CUDA}>>:${CMAKE_CURRENT_SOURCE_DIR}/sweep/cuda_backend_stub.cpp>)
target_link_libraries(coxa_backends PUBLIC coxa_sweep $<$<BOOL:${COXA_WITH_CUDA}>:coxa_cuda>)

file(GLOB COXA_REPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cpp)
coxa_stage_library(coxa_report ${COXA_REPORT_SOURCES})
target_link_libraries(coxa_report PUBLIC coxa_sweep PRIVATE ${HDF5_C_LIBRARIES})

# The cohort runner; its MPI queue is real when MPI was found, a one-process stub otherwise.
file(GLOB COXA_COHORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cohort/*.cpp)
if(COXA_HAVE_MPI)
  list(FILTER COXA_COHORT_SOURCES EXCLUDE REGEX ".*/mpi_world_stub\\.cpp$")
else()
  list(FILTER COXA_COHORT_SOURCES EXCLUDE REGEX ".*/mpi_world\\.cpp$")
endif()
coxa_stage_library(coxa_cohort ${COXA_COHORT_SOURCES})
target_link_libraries(coxa_cohort PUBLIC coxa_model)
if(COXA_HAVE_MPI)
  # Why: only the queue's one file sees MPI's headers; the rest builds as without.
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/cohort/mpi_world.cpp PROPERTIES
    INCLUDE_DIRECTORIES "${MPI_C_INCLUDE_DIRS}"
    COMPILE_DEFINITIONS "${MPI_C_COMPILE_DEFINITIONS}"
    COMPILE_OPTIONS "${MPI_C_COMPILE_OPTIONS}")
  target_link_libraries(coxa_cohort PRIVATE ${MPI_C_LIBRARIES})
endif()

# Every stage but the segmentation and the use cases: what the benchmarks and the GPU tests
# link (without ITK, whose shared libraries would have to travel to a GPU machine).
add_library(coxa_core INTERFACE)
target_link_libraries(coxa_core INTERFACE coxa_backends coxa_report coxa_cohort)

# coxa_segmentation: bone segmentation of a CT and foreign label volumes. Its own library
# because it links ITK (the Hessian of the sheetness filter, NRRD/NIfTI/MetaImage label
# files; docs/dependencies.md): the GPU tests and benchmarks link coxa_core only, so ITK's
# shared libraries need not travel to the GPU machine with them.
find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKImageFeature ITKImageIntensity ITKSmoothing
             ITKIOImageBase ITKIONRRD ITKIONIFTI ITKIOMeta)
find_package(Boost 1.74 REQUIRED)  # Boost.Graph's Boykov-Kolmogorov max-flow (header-only)
file(GLOB COXA_SEGMENTATION_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/segmentation/*.cpp)
add_library(coxa_segmentation STATIC ${COXA_SEGMENTATION_SOURCES})
target_include_directories(coxa_segmentation PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_include_directories(coxa_segmentation SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
target_link_libraries(coxa_segmentation PUBLIC coxa_model PRIVATE ${ITK_LIBRARIES} Boost::headers)
target_compile_options(coxa_segmentation PRIVATE -Wall -Wextra
  $<$<AND:$<BOOL:${COXA_NATIVE}>,$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-maybe-uninitialized>)

# coxa_pipeline: the use cases - prepare (CT or meshes), analyze, one sweep case, one cohort
# patient, the demo - called by the command-line front end and by the cohort alike, so both
# write the same files.
file(GLOB COXA_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/*.cpp)
add_library(coxa_pipeline STATIC ${COXA_PIPELINE_SOURCES})
target_include_directories(coxa_pipeline PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(coxa_pipeline PUBLIC coxa_segmentation coxa_report coxa_cohort coxa_backends
                                    PRIVATE ${HDF5_C_LIBRARIES})
target_compile_options(coxa_pipeline PRIVATE -Wall -Wextra -Wpedantic)

file(GLOB COXA_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(coxa ${COXA_CLI_SOURCES})
target_include_directories(coxa PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(coxa PRIVATE coxa_pipeline CLI11::CLI11)
target_compile_options(coxa PRIVATE -Wall -Wextra)
set_target_properties(coxa PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

include(${PROJECT_SOURCE_DIR}/cmake/layer_checks.cmake)
