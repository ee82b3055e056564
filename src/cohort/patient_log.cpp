#include "cohort/patient_log.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <mutex>

namespace coxa::cohort {

namespace {

thread_local spdlog::sinks::sink* current_patient_sink = nullptr;

// The default logger's only sink: to this thread's patient log if it has one, else the console.
class RoutingSink final : public spdlog::sinks::sink {
 public:
  explicit RoutingSink(std::shared_ptr<spdlog::sinks::sink> console)
      : console_(std::move(console)) {}
  void log(const spdlog::details::log_msg& msg) override {
    if (current_patient_sink != nullptr) {
      current_patient_sink->log(msg);
      current_patient_sink->flush();  // Why: a patient that crashes keeps its log to that line
    } else if (console_->should_log(msg.level)) {
      console_->log(msg);
    }
  }
  void flush() override { console_->flush(); }
  void set_pattern(const std::string& pattern) override { console_->set_pattern(pattern); }
  void set_formatter(std::unique_ptr<spdlog::formatter> formatter) override {
    console_->set_formatter(std::move(formatter));
  }

 private:
  std::shared_ptr<spdlog::sinks::sink> console_;
};

}  // namespace

void install_cohort_logging(bool console_quiet) {
  auto console = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  console->set_pattern("[%H:%M:%S] %^%l%$: %v");
  console->set_level(console_quiet ? spdlog::level::warn : spdlog::level::info);
  auto logger = std::make_shared<spdlog::logger>("coxa-cohort",
                                                 std::make_shared<RoutingSink>(console));
  logger->set_level(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

struct PatientLogScope::Impl {
  std::shared_ptr<spdlog::sinks::basic_file_sink_mt> sink;
  spdlog::sinks::sink* previous = nullptr;
};

PatientLogScope::PatientLogScope(const std::filesystem::path& path) : impl_(new Impl) {
  impl_->sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(path.string(), true);
  impl_->sink->set_pattern("[%Y-%m-%d %H:%M:%S] %l: %v");
  impl_->previous = current_patient_sink;
  current_patient_sink = impl_->sink.get();
}

PatientLogScope::~PatientLogScope() {
  current_patient_sink = impl_->previous;
  impl_->sink->flush();
}

}  // namespace coxa::cohort
