// Runs the rows of a cohort: a pool of `jobs` threads on this process, and across MPI ranks
// through a dynamic work queue held by rank 0 (mpi_world.hpp), so a slow patient delays only
// the thread that has it. Every row's result ends up on rank 0, in manifest order.
#pragma once
#include <cstddef>
#include <functional>
#include <vector>

#include "cohort/mpi_world.hpp"
#include "cohort/patient_result.hpp"

namespace coxa::cohort {

// Processes one manifest row; must not throw (a failure is a failed result), but a throw is
// caught and recorded as an internal failure of that row.
using ProcessRow = std::function<PatientResult(std::size_t row)>;
// Called on rank 0 once per finished row (local or remote), one call at a time.
using RowDone = std::function<void(std::size_t row, const PatientResult& result)>;

// `rows`: the manifest indices to run (a shard's share). Returns on rank 0 one result per
// entry of `rows`, in that order; on other ranks an empty vector.
std::vector<PatientResult> run_rows(const std::vector<std::size_t>& rows, int jobs,
                                    const ProcessRow& process, const RowDone& done,
                                    MpiWorld& world);

}  // namespace coxa::cohort
