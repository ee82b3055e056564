// The cohort's thread pool (one process) and its per-patient logs, without patients.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <set>
#include <thread>

#include "cohort/mpi_world.hpp"
#include "cohort/patient_log.hpp"
#include "cohort/runner.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

using namespace coxa::cohort;

TEST(CohortRunner, EveryRowOnceInOrderWhateverTheFinishingOrder) {
  MpiWorld world;  // not under a launcher: a world of one
  ASSERT_EQ(world.size(), 1);
  std::vector<std::size_t> rows = {0, 2, 4, 5, 7, 9};
  std::atomic<int> running{0}, most{0};
  std::set<std::size_t> seen;
  const auto results = run_rows(
      rows, 3,
      [&](std::size_t row) {
        const int now = ++running;
        for (int m = most; now > m && !most.compare_exchange_weak(m, now);) {
        }
        // Later rows finish first: the order of the results must not depend on it.
        std::this_thread::sleep_for(std::chrono::milliseconds(5 * (10 - static_cast<int>(row))));
        --running;
        if (row == 5) throw std::runtime_error("boom");
        PatientResult r = empty_result("P" + std::to_string(row));
        r.ok = true;
        return r;
      },
      [&](std::size_t row, const PatientResult&) { EXPECT_TRUE(seen.insert(row).second); },
      world);
  ASSERT_EQ(results.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows[i] == 5) {
      EXPECT_FALSE(results[i].ok);
      EXPECT_NE(results[i].error.find("boom"), std::string::npos);
      continue;
    }
    EXPECT_EQ(results[i].patient_id, "P" + std::to_string(rows[i]));
  }
  EXPECT_EQ(seen.size(), rows.size());
  EXPECT_LE(most.load(), 3);
  EXPECT_GE(most.load(), 2);
}

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(CohortLog, EachThreadsLinesGoToItsPatientsFileOnly) {
  const auto dir = test::scratch_dir("cohort-log-" + std::to_string(::getpid()));
  const auto previous = spdlog::default_logger();
  install_cohort_logging(true);
  const auto work = [&](const std::string& id) {
    PatientLogScope scope(dir / (id + ".log"));
    for (int i = 0; i < 50; ++i) spdlog::info("line {} of {}", i, id);
  };
  std::thread a(work, "A"), b(work, "B");
  a.join();
  b.join();
  spdlog::set_default_logger(previous);
  const std::string la = read_all(dir / "A.log"), lb = read_all(dir / "B.log");
  EXPECT_NE(la.find("line 49 of A"), std::string::npos);
  EXPECT_EQ(la.find("of B"), std::string::npos);
  EXPECT_NE(lb.find("line 0 of B"), std::string::npos);
  EXPECT_EQ(lb.find("of A"), std::string::npos);
}

}  // namespace
}  // namespace coxa
