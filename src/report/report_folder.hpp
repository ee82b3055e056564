// A report folder built complete beside its target and then published, so a killed or
// out-of-disk `coxa report` leaves the previous folder (or none), never figures without
// report.html (issue #16). The staging folder is an AtomicPath: removed on an exception, a
// SIGINT/SIGTERM, or by the next run after a kill -9.
#pragma once
#include <filesystem>
#include <string>

#include "io/atomic_path.hpp"

namespace coxa::report {

class StagedFolder {
 public:
  explicit StagedFolder(const std::filesystem::path& target);
  const std::filesystem::path& staging() const { return temp_.temp(); }
  const std::filesystem::path& target() const { return temp_.final_path(); }
  // The published name of a file written as staging()/NAME.
  std::filesystem::path published(const std::filesystem::path& staged) const;
  // A new or empty target is replaced by the staging folder in one rename; an existing report
  // folder (a rerun) gets each file renamed in, `last_file` (report.html) last, so its page
  // never links a figure that is not there yet.
  void publish(const std::string& last_file);

 private:
  AtomicPath temp_;
};

}  // namespace coxa::report
