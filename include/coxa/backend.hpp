// The compute backends behind the sweep (architecture.md): "cpu" is always there; "cuda" is
// built when nvcc was found at configure time. Without CUDA, asking for it throws
// BackendUnavailable with a clear message; "auto" picks CUDA when a device is present.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "coxa/contact_solver.hpp"
#include "coxa/joint_model.hpp"
#include "coxa/sweep.hpp"

namespace coxa {

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;    // "cpu" | "cuda"
  virtual std::string device() const = 0;  // e.g. "cpu (2 threads)", "NVIDIA H100 80GB HBM3"
  // Solves independent load cases of one model; result i belongs to params[i].
  virtual std::vector<ContactResult> solve_batch(const JointModel& model,
                                                 const std::vector<MechanicsParams>& params) = 0;
  // Every pose of request's grid, in chunks of request.chunk_poses; `consume` gets the chunks
  // in pose order on the calling thread, `progress` (if set) after each. One failed pose is
  // recorded in its outcome, never thrown. Every backend gives the same answers (tests).
  virtual void sweep(const SweepRequest& request, const ChunkConsumer& consume,
                     const ProgressCallback& progress) = 0;
};

// True when this build has the CUDA backend and at least one CUDA device is visible.
bool cuda_backend_available();
// Why the CUDA backend is not available ("" if it is).
std::string cuda_backend_unavailable_reason();

// name: "auto" | "cpu" | "cuda". threads: CPU worker threads (0 = all cores).
std::unique_ptr<Backend> make_backend(const std::string& name, int threads = 0);

namespace detail {
// Independent single solves on `threads` host threads (what both backends' solve_batch do:
// a single analysis is milliseconds of host work).
std::vector<ContactResult> solve_batch_on_host(const JointModel& model,
                                               const std::vector<MechanicsParams>& params,
                                               int threads);
std::unique_ptr<Backend> make_cpu_backend(int threads);
std::unique_ptr<Backend> make_cuda_backend(int threads);  // throws BackendUnavailable when not built
bool cuda_device_present();
std::string cuda_status_text();
}  // namespace detail

}  // namespace coxa
