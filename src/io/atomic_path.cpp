#include "io/atomic_path.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <set>
#include <string>

#include "coxa/error.hpp"

namespace coxa {

namespace {

// ---- The registry the signal handler reads -------------------------------------------------
// Fixed storage, so the handler never allocates: a slot's path is written while it is
// `claimed`, then published as `live` (release); the handler removes only `live` slots.
constexpr int kSlots = 128;            // live temporaries at once (more are only RAII-cleaned)
constexpr std::size_t kPathBytes = 4096;
enum SlotState : int { kFree = 0, kClaimed = 1, kLive = 2 };
struct Slot {
  std::atomic<int> state{kFree};
  char path[kPathBytes];
};
std::array<Slot, kSlots> g_slots;

int register_temp(const std::filesystem::path& p) {
  const std::string& s = p.native();
  if (s.size() + 1 > kPathBytes) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (!g_slots[i].state.compare_exchange_strong(expected, kClaimed)) continue;
    std::memcpy(g_slots[i].path, s.c_str(), s.size() + 1);
    g_slots[i].state.store(kLive, std::memory_order_release);
    return i;
  }
  return -1;
}

void unregister_temp(int slot) {
  if (slot >= 0) g_slots[slot].state.store(kFree, std::memory_order_release);
}

// Removes a file or a folder tree with async-signal-safe calls only (no allocation, no
// locks): unlink, then for a folder openat/getdents through fdopendir-free syscalls.
void remove_tree_signal_safe(int dir_fd, const char* name, int depth) {
  if (unlinkat(dir_fd, name, 0) == 0 || errno == ENOENT) return;
  if (depth > 8) return;  // coxa's temp folders are one level deep (slices, figures)
  const int fd = openat(dir_fd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return;
  alignas(8) char buffer[4096];
  for (;;) {
    const long n = syscall(SYS_getdents64, fd, buffer, sizeof buffer);
    if (n <= 0) break;
    for (long off = 0; off < n;) {
      struct Entry {
        unsigned long long ino;
        long long off;
        unsigned short reclen;
        unsigned char type;
        char name[1];
      };
      const auto* e = reinterpret_cast<const Entry*>(buffer + off);
      off += e->reclen;
      if (std::strcmp(e->name, ".") == 0 || std::strcmp(e->name, "..") == 0) continue;
      remove_tree_signal_safe(fd, e->name, depth + 1);
    }
  }
  close(fd);
  unlinkat(dir_fd, name, AT_REMOVEDIR);
}

void write_text(const char* text) {
  const ssize_t ignored = write(STDERR_FILENO, text, std::strlen(text));
  (void)ignored;
}

extern "C" void on_terminate_signal(int sig) {
  int removed = 0;
  for (auto& slot : g_slots) {
    if (slot.state.load(std::memory_order_acquire) != kLive) continue;
    remove_tree_signal_safe(AT_FDCWD, slot.path, 0);
    ++removed;
  }
  write_text(sig == SIGINT ? "coxa: interrupted (SIGINT)" : "coxa: terminated (SIGTERM)");
  write_text(removed > 0 ? "; temporary outputs removed, no output written\n"
                         : "; no output written\n");
  _exit(128 + sig);
}

// ---- Stale temporaries of dead processes -------------------------------------------------

bool process_is_dead(long pid) {
  if (pid <= 0) return false;
  return kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

// Temporaries of this same output ("FINAL.tmp-PID-N") whose process is gone, once per output
// and process. Why only this output's: other names in the folder may belong to a process
// that reads them after its writer died (the cohort copies a crashed patient's log out of its
// temporary folder), and a pid from another pid namespace would look dead.
void remove_stale_temps(const std::filesystem::path& final_path) {
  static std::mutex mutex;
  static std::set<std::string> scanned;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (!scanned.insert(final_path.string()).second) return;
  }
  const std::filesystem::path folder =
      final_path.parent_path().empty() ? std::filesystem::path(".") : final_path.parent_path();
  const std::string prefix = final_path.filename().string() + ".tmp-";
  std::error_code ec;
  std::filesystem::directory_iterator it(folder, ec);
  if (ec) return;
  const long self = static_cast<long>(getpid());
  for (const auto& entry : it) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const auto pid = temp_name_pid(name);
    if (!pid || *pid == self || !process_is_dead(*pid)) continue;
    std::error_code rm;
    std::filesystem::remove_all(entry.path(), rm);
    if (!rm)
      spdlog::info("removed '{}', a temporary left by process {} which is no longer running",
                   entry.path().string(), *pid);
  }
}

}  // namespace

std::optional<long> temp_name_pid(const std::string& filename) {
  const auto at = filename.rfind(".tmp-");
  if (at == std::string::npos || at == 0) return std::nullopt;
  const std::string rest = filename.substr(at + 5);
  const auto dash = rest.find('-');
  if (dash == std::string::npos || dash == 0 || dash + 1 == rest.size()) return std::nullopt;
  for (std::size_t i = 0; i < rest.size(); ++i)
    if (i != dash && (rest[i] < '0' || rest[i] > '9')) return std::nullopt;
  if (dash > 9) return std::nullopt;  // no pid has more digits
  return std::stol(rest.substr(0, dash));
}

void install_signal_cleanup() {
  struct sigaction action {};
  action.sa_handler = on_terminate_signal;
  sigemptyset(&action.sa_mask);
  sigaddset(&action.sa_mask, SIGINT);
  sigaddset(&action.sa_mask, SIGTERM);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

AtomicPath::AtomicPath(std::filesystem::path final_path) : final_(std::move(final_path)) {
  // Same directory as the final name, so the rename is atomic (one filesystem); pid and a
  // counter keep concurrent writers (cohort workers, threads) from sharing a temporary.
  static std::atomic<unsigned long> counter{0};
  if (!final_.has_filename()) final_ = final_.parent_path();  // "out/ct/" names the folder
  remove_stale_temps(final_);
  temp_ = final_;
  temp_ += ".tmp-" + std::to_string(static_cast<long>(getpid())) + "-" +
           std::to_string(counter.fetch_add(1));
  // Absolute, so the handler finds it whatever the working folder is by then.
  std::error_code ec;
  const auto absolute = std::filesystem::absolute(temp_, ec);
  slot_ = register_temp(ec ? temp_ : absolute);
}

AtomicPath::~AtomicPath() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove_all(temp_, ec);  // a file or a folder; never throws
  }
  unregister_temp(slot_);
}

void AtomicPath::commit() {
  if (committed_) return;
  std::error_code ec;
  std::filesystem::rename(temp_, final_, ec);
  if (ec)
    throw IoError("cannot move '" + temp_.string() + "' into place as '" + final_.string() +
                  "': " + ec.message());
  committed_ = true;
  unregister_temp(slot_);  // the final file is the user's now: a signal must not remove it
  slot_ = -1;
}

}  // namespace coxa
