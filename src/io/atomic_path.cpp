#include "io/atomic_path.hpp"

#include <unistd.h>

#include <atomic>
#include <string>

#include "coxa/error.hpp"

namespace coxa {

AtomicPath::AtomicPath(std::filesystem::path final_path) : final_(std::move(final_path)) {
  // Same directory as the final name, so the rename is atomic (one filesystem); pid and a
  // counter keep concurrent writers (cohort workers, threads) from sharing a temporary.
  static std::atomic<unsigned long> counter{0};
  if (!final_.has_filename()) final_ = final_.parent_path();  // "out/ct/" names the folder
  temp_ = final_;
  temp_ += ".tmp-" + std::to_string(static_cast<long>(getpid())) + "-" +
           std::to_string(counter.fetch_add(1));
}

AtomicPath::~AtomicPath() {
  if (committed_) return;
  std::error_code ec;
  std::filesystem::remove_all(temp_, ec);  // a file or a folder; never throws
}

void AtomicPath::commit() {
  if (committed_) return;
  std::error_code ec;
  std::filesystem::rename(temp_, final_, ec);
  if (ec)
    throw IoError("cannot move '" + temp_.string() + "' into place as '" + final_.string() +
                  "': " + ec.message());
  committed_ = true;
}

}  // namespace coxa
