// The compute backends behind the sweep (docs/architecture.md): "cpu" is always there; "cuda" is
// built when nvcc was found at configure time. Without CUDA, asking for it throws
// BackendUnavailable with a clear message; "auto" picks CUDA when a device is present.
// A backend only solves chunks of poses (PoseSolver); the one sweep driver
// (src/sweep/sweep_driver.cpp) enumerates the poses, chunks them, measures coverage, fills the
// defaults, and hands the chunks to the consumer in pose order.
#pragma once
#include <cstddef>
#include <memory>
#include <string>

#include "coxa/sweep.hpp"

namespace coxa {

// Where one sweep's time went, in seconds of wall time on the calling thread unless said
// otherwise: `coxa sweep --json` prints them ("timings_s") and the benchmarks read them.
struct SweepTimings {
  double submit_s = 0;         // enumerating the poses and handing each chunk to the solvers
  double collect_s = 0;        // in the solvers' collect: the CPU backend's solves, the wait for a GPU
  double host_coverage_s = 0;  // coverage per pose on the host (0 where the device measures it)
  double consume_s = 0;        // the consumer (the sweep file's writer)
  // Device time (CUDA events; summed over GPUs and load cases, so it can exceed the wall time):
  double device_solve_s = 0;     // the pose kernels
  double device_coverage_s = 0;  // the coverage kernels
};

// A backend's half of one sweep: turns chunks of poses into per-pose totals (and pressure maps
// when the request asks for them). Up to slots() chunks are in flight at once, one per slot;
// the driver submits a chunk to a free slot and later collects it from that slot.
class PoseSolver {
 public:
  virtual ~PoseSolver() = default;
  // 1: a chunk is solved when it is collected; 2: the device solves the next chunk while the
  // host measures coverage of this one and consumes it.
  virtual int slots() const = 0;
  // Starts `count` poses (at most the max_poses the solver was made for) in `slot`; `poses`
  // stays valid until that slot is collected.
  virtual void submit(int slot, const Pose* poses, std::size_t count) = 0;
  // Waits for slot's chunk and writes outcomes[0, count): status, iterations, totals and
  // ambiguous springs (coverage and the NaN of failed poses are the driver's); with fields
  // (count x model triangles, zeroed), each pose's pressure map. A pose whose solve throws is
  // recorded as failed, never thrown.
  virtual void collect(int slot, PoseOutcome* outcomes, float* fields) = 0;
  // True when collect() also writes each outcome's coverage (measured on the device from
  // SweepRequest::device_coverage): the driver then does not measure it on the host.
  virtual bool measures_coverage() const { return false; }
  // The device time of the chunks collected so far (SweepTimings' device fields); 0 on the CPU.
  virtual double device_solve_s() const { return 0; }
  virtual double device_coverage_s() const { return 0; }
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;    // "cpu" | "cuda"
  virtual std::string device() const = 0;  // e.g. "cpu (2 threads)", "NVIDIA H100 80GB HBM3"
  virtual int host_threads() const = 0;    // host worker threads (coverage, CPU solves)
  // Poses per chunk for this request: request.chunk_poses, or more where a device needs larger
  // chunks to be filled and the chunk's memory allows it.
  virtual std::size_t chunk_poses(const SweepRequest& request) const;
  // A solver of request's poses in chunks of at most max_poses (request outlives it).
  virtual std::unique_ptr<PoseSolver> pose_solver(const SweepRequest& request,
                                                  std::size_t max_poses) = 0;
  // Every pose of request's grid through this backend's solver (the driver): `consume` gets
  // the chunks in pose order on the calling thread, `progress` (if set) after each. One failed
  // pose is recorded in its outcome, never thrown. Every backend gives the same answers (tests).
  // Returns where the time went.
  SweepTimings sweep(const SweepRequest& request, const ChunkConsumer& consume,
                     const ProgressCallback& progress);
};

// True when this build has the CUDA backend and at least one CUDA device is visible.
bool cuda_backend_available();
// Why the CUDA backend is not available ("" if it is).
std::string cuda_backend_unavailable_reason();

// name: "auto" | "cpu" | "cuda". threads: CPU worker threads (0 = all cores).
std::unique_ptr<Backend> make_backend(const std::string& name, int threads = 0);

}  // namespace coxa
