// Writes an output through a temporary name beside the final one and renames it into place
// on commit(), so a reader never sees a half-written file or folder. If commit() is never
// called (an exception), the destructor removes the temporary; a SIGINT/SIGTERM removes every
// live temporary through install_signal_cleanup()'s handler; a temporary left by a process
// that died otherwise (kill -9, power loss) is removed by the next AtomicPath to the same
// output. The output is complete or absent. This is the one place temp names are made, used
// by every writer (HDF5 files, STL, NIfTI, MetaImage, DICOM series and report folders).
#pragma once
#include <filesystem>
#include <optional>
#include <string>

namespace coxa {

class AtomicPath {
 public:
  explicit AtomicPath(std::filesystem::path final_path);
  ~AtomicPath();
  AtomicPath(const AtomicPath&) = delete;
  AtomicPath& operator=(const AtomicPath&) = delete;
  const std::filesystem::path& temp() const { return temp_; }
  const std::filesystem::path& final_path() const { return final_; }
  void commit();  // rename temp -> final (IoError on failure); an empty final folder is replaced

 private:
  std::filesystem::path final_;
  std::filesystem::path temp_;
  int slot_ = -1;  // index in the signal handler's registry, -1 = not registered
  bool committed_ = false;
};

// The process id in a temporary name "NAME.tmp-PID-N", empty if `filename` is not one.
std::optional<long> temp_name_pid(const std::string& filename);

// Installs SIGINT/SIGTERM handlers that unlink every live temporary (async-signal-safe calls
// only), print one line and _exit(128 + signal): 130 for SIGINT, 143 for SIGTERM. Called once
// by the coxa executable's main(); library users keep their own handlers.
void install_signal_cleanup();

}  // namespace coxa
