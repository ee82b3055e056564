# coxa_core: everything but the command-line front end, one folder per stage.
file(GLOB COXA_CORE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/mechanics/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/geometry/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/config/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/imaging/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/osteotomy/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sweep/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cpp)
if(COXA_WITH_CUDA)
  list(FILTER COXA_CORE_SOURCES EXCLUDE REGEX ".*_stub\\.cpp$")
endif()

# The cohort runner; its MPI queue is real when MPI was found, a one-process stub otherwise.
file(GLOB COXA_COHORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cohort/*.cpp)
if(COXA_HAVE_MPI)
  list(FILTER COXA_COHORT_SOURCES EXCLUDE REGEX ".*/mpi_world_stub\\.cpp$")
else()
  list(FILTER COXA_COHORT_SOURCES EXCLUDE REGEX ".*/mpi_world\\.cpp$")
endif()
list(APPEND COXA_CORE_SOURCES ${COXA_COHORT_SOURCES})

add_library(coxa_core STATIC ${COXA_CORE_SOURCES})
target_include_directories(coxa_core PUBLIC ${PROJECT_SOURCE_DIR}/include
                                     PRIVATE ${PROJECT_SOURCE_DIR}/src ${HDF5_INCLUDE_DIRS})
target_link_libraries(coxa_core PUBLIC Eigen3::Eigen fmt::fmt spdlog::spdlog Threads::Threads
                                PRIVATE ${HDF5_C_LIBRARIES} tomlplusplus::tomlplusplus coxa_gdcm ZLIB::ZLIB)
target_compile_definitions(coxa_core PUBLIC COXA_VERSION="${PROJECT_VERSION}"
                                            $<$<BOOL:${COXA_WITH_CUDA}>:COXA_WITH_CUDA=1>
                                     PRIVATE ${HDF5_DEFINITIONS})
target_compile_options(coxa_core PRIVATE -Wall -Wextra -Wpedantic)
if(COXA_HAVE_MPI)
  # Why: only the queue's one file sees MPI's headers; the rest of the core builds as without.
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/cohort/mpi_world.cpp PROPERTIES
    INCLUDE_DIRECTORIES "${MPI_C_INCLUDE_DIRS}"
    COMPILE_DEFINITIONS "${MPI_C_COMPILE_DEFINITIONS}"
    COMPILE_OPTIONS "${MPI_C_COMPILE_OPTIONS}")
  target_link_libraries(coxa_core PRIVATE ${MPI_C_LIBRARIES})
endif()
if(COXA_NATIVE)
  # CXX only: nvcc takes no -march (its host compiler flags go through -Xcompiler).
  target_compile_options(coxa_core PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-march=native>)
  # GCC 12 warns falsely inside its own AVX-512 intrinsics when Eigen uses them (GCC bug 105593).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(coxa_core PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wno-maybe-uninitialized>)
  endif()
endif()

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
target_link_libraries(coxa_segmentation PUBLIC coxa_core PRIVATE ${ITK_LIBRARIES} Boost::headers)
target_compile_options(coxa_segmentation PRIVATE -Wall -Wextra
  $<$<AND:$<BOOL:${COXA_NATIVE}>,$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-maybe-uninitialized>)

# coxa_pipeline: the use cases - prepare (CT or meshes), analyze, one sweep case, one cohort
# patient, the demo - called by the command-line front end and by the cohort alike, so both
# write the same files.
file(GLOB COXA_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/*.cpp)
add_library(coxa_pipeline STATIC ${COXA_PIPELINE_SOURCES})
target_include_directories(coxa_pipeline PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(coxa_pipeline PUBLIC coxa_segmentation coxa_core)
if(COXA_WITH_CUDA)
  target_link_libraries(coxa_pipeline PUBLIC coxa_cuda)
endif()
target_compile_options(coxa_pipeline PRIVATE -Wall -Wextra -Wpedantic)

file(GLOB COXA_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(coxa ${COXA_CLI_SOURCES})
target_include_directories(coxa PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(coxa PRIVATE coxa_pipeline CLI11::CLI11)
target_compile_options(coxa PRIVATE -Wall -Wextra)
set_target_properties(coxa PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
