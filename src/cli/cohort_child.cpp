#include "cli/cohort_child.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>

#include "pipeline/cohort_patient.hpp"
#include "cohort/patient_folder.hpp"
#include "io/atomic_path.hpp"
#include "coxa/error.hpp"

extern char** environ;

namespace coxa::cli {

namespace fs = std::filesystem;
using cohort::PatientResult;

namespace {

class Slot {  // one of --max-cts, held until the child says "prepared" or ends
 public:
  explicit Slot(std::counting_semaphore<>* s) : s_(s) {
    if (s_) s_->acquire();
  }
  ~Slot() { release(); }
  Slot(const Slot&) = delete;
  Slot& operator=(const Slot&) = delete;
  void release() {
    if (s_) s_->release();
    s_ = nullptr;
  }

 private:
  std::counting_semaphore<>* s_;
};

std::string last_line(const fs::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return last.size() > 400 ? last.substr(0, 400) + "..." : last;
}

std::string how_it_ended(int status) {
  if (WIFSIGNALED(status))
    return "crashed: signal " + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  if (WIFEXITED(status)) return "the patient's process exited with code " + std::to_string(WEXITSTATUS(status)) + " and no result";
  return "the patient's process ended without a result";
}

// The folder of a patient whose child died: its log as far as it got, and the failure.
void record_crash(const cohort::ManifestRow& row, const fs::path& out_dir, pid_t child,
                  const PatientResult& r) {
  // The child's log first: the AtomicPath below removes the dead child's temporaries of this
  // patient's folder (stale-temporary cleanup, docs/limits.md).
  const std::string prefix = row.patient_id + ".tmp-" + std::to_string(child) + "-";
  std::string log_text;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(out_dir, ec)) {
    const fs::path log = entry.path() / "patient.log";
    if (entry.path().filename().string().rfind(prefix, 0) == 0 && fs::exists(log)) {
      std::ifstream in(log, std::ios::binary);
      log_text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
  }
  AtomicPath folder(out_dir / row.patient_id);
  fs::create_directories(folder.temp());
  {
    std::ofstream out(folder.temp() / "patient.log", std::ios::binary);
    out << log_text << "error: " << r.error << "\n";
  }
  cohort::write_status(folder.temp(), r);
  fs::remove_all(out_dir / row.patient_id, ec);
  folder.commit();
}

}  // namespace

PatientResult run_patient_in_child(const cohort::ManifestRow& row, const ChildCommand& cmd) {
  static std::atomic<unsigned long> counter{0};
  cohort::remove_leftovers(cmd.out_dir, row.patient_id);  // a killed run's temporaries
  const fs::path stderr_file =
      cmd.out_dir / (row.patient_id + ".tmp-stderr-" + std::to_string(::getpid()) + "-" +
                     std::to_string(counter.fetch_add(1)));
  std::vector<std::string> args = {cmd.executable.string()};
  args.insert(args.end(), cmd.args.begin(), cmd.args.end());
  args.push_back("--only-row");
  args.push_back(std::to_string(row.index));
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  Slot slot(cmd.ct_slots);
  int pipe_fd[2];
  if (::pipe2(pipe_fd, O_CLOEXEC) != 0) throw IoError(std::string("pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fd[1], STDOUT_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_file.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipe_fd[1]);
  if (rc != 0) {
    ::close(pipe_fd[0]);
    throw IoError("cannot start " + args[0] + ": " + std::strerror(rc));
  }

  PatientResult r;
  bool have_result = false;
  FILE* from_child = ::fdopen(pipe_fd[0], "r");
  char* line = nullptr;
  std::size_t capacity = 0;
  for (ssize_t n; (n = ::getline(&line, &capacity, from_child)) > 0;) {
    std::string text(line, static_cast<std::size_t>(n));
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    if (text == "prepared") {
      slot.release();
    } else if (text.rfind("result ", 0) == 0 || text.rfind("skipped ", 0) == 0) {
      const bool skipped = text[0] == 's';
      r = cohort::decode_result(cohort::result_columns(true), text.substr(text.find(' ') + 1));
      r.skipped = skipped;
      have_result = true;
    }
  }
  std::free(line);
  std::fclose(from_child);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  slot.release();
  if (have_result && WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    std::error_code ec;
    fs::remove(stderr_file, ec);
    return r;
  }
  r = cohort::empty_result(row.patient_id);
  r.side = row.side;
  r.error = how_it_ended(status);
  const std::string said = pipeline::clean_reason(last_line(stderr_file), row.ct);
  if (!said.empty()) r.error += "; its last message: " + said;
  r.error_code = static_cast<int>(ExitCode::internal);
  record_crash(row, cmd.out_dir, pid, r);
  cohort::remove_leftovers(cmd.out_dir, row.patient_id);
  return r;
}

void report_prepared() {
  std::cout << "prepared" << std::endl;
}

void report_result(const PatientResult& result) {
  std::cout << (result.skipped ? "skipped " : "result ") << cohort::encode_result(result, true)
            << std::endl;
}

}  // namespace coxa::cli
