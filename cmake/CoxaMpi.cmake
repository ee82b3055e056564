# MPI for `mpirun -np N coxa cohort` (optional). COXA_WITH_MPI: AUTO (default) builds the MPI
# work queue when CMake finds MPI, ON requires it, OFF never looks. Without MPI the cohort
# queue is a one-process stub (src/cohort/mpi_world_stub.cpp) and --shard i/n still splits
# a cohort between processes. Debian: apt-get install libopenmpi-dev openmpi-bin.
set(COXA_WITH_MPI AUTO CACHE STRING "MPI cohort queue: AUTO, ON or OFF")
set_property(CACHE COXA_WITH_MPI PROPERTY STRINGS AUTO ON OFF)
set(COXA_HAVE_MPI OFF)
if(COXA_WITH_MPI STREQUAL "ON")
  find_package(MPI REQUIRED COMPONENTS C)
  set(COXA_HAVE_MPI ON)
elseif(NOT COXA_WITH_MPI STREQUAL "OFF")
  find_package(MPI QUIET COMPONENTS C)
  if(MPI_C_FOUND)
    set(COXA_HAVE_MPI ON)
  endif()
endif()
