// The outcome of one active-set solve, shared by the single analysis (solve_contact), both
// sweep backends and their device code: one definition, no Eigen or std::string, so that CUDA
// kernels include it too.
#pragma once
#include <cstdint>

namespace coxa {

// Stored as an integer enum in HDF5 with the names as an attribute; the numbers are part of
// the file format and never change meaning.
enum class SolveStatus : std::int32_t {
  ok = 0,
  no_contact = 1,           // every spring went into tension: the load pulls the joint apart
  zero_stiffness_mode = 2,  // the contact cannot resist some motion (e.g. normal springs on a
                            // sphere with rotations free): the answer would be arbitrary
  singular = 3,             // the stiffness matrix could not be factored
  not_converged = 4,        // the active set still changed after solver.max_iterations
  cycling = 5,              // the active set returned to an earlier state
  no_springs = 6,           // the pose has no candidate triangle at all
};

}  // namespace coxa
