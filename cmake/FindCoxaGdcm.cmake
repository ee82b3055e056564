# GDCM (Debian libgdcm-dev) without its CMake package, whose Debian GDCMTargets.cmake
# references files the -dev package does not ship and floods the configure log with warnings.
find_path(GDCM_INCLUDE_DIR gdcmImageReader.h PATH_SUFFIXES gdcm-3.0 gdcm REQUIRED)
set(GDCM_LIBRARIES)
foreach(lib gdcmMSFF gdcmMEXD gdcmDSED gdcmDICT gdcmIOD gdcmCommon)
  find_library(GDCM_${lib}_LIBRARY ${lib} REQUIRED)
  list(APPEND GDCM_LIBRARIES ${GDCM_${lib}_LIBRARY})
endforeach()
add_library(coxa_gdcm INTERFACE)
target_include_directories(coxa_gdcm SYSTEM INTERFACE ${GDCM_INCLUDE_DIR})
target_link_libraries(coxa_gdcm INTERFACE ${GDCM_LIBRARIES})
message(STATUS "GDCM: ${GDCM_INCLUDE_DIR}")
