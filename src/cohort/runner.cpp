#include "cohort/runner.hpp"

#include <algorithm>
#include <exception>
#include <map>
#include <mutex>
#include <thread>

namespace coxa::cohort {

namespace {

PatientResult run_guarded(const ProcessRow& process, std::size_t row) {
  try {
    return process(row);
  } catch (const std::exception& e) {
    PatientResult r = empty_result("");
    r.error = std::string("internal: ") + e.what();
    r.error_code = 1;
    return r;
  }
}

template <typename Body>
void run_threads(int jobs, Body body) {
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, jobs); ++t) pool.emplace_back(body);
  for (auto& th : pool) th.join();
}

}  // namespace

std::vector<PatientResult> run_rows(const std::vector<std::size_t>& rows, int jobs,
                                    const ProcessRow& process, const RowDone& done,
                                    MpiWorld& world) {
  if (world.rank() != 0) {
    run_threads(jobs, [&] {
      while (const auto row = world.request_row())
        world.send_result(*row, encode_result(run_guarded(process, *row)));
    });
    world.send_done();
    return {};
  }
  std::map<std::size_t, std::size_t> position;  // manifest index -> position in rows
  for (std::size_t i = 0; i < rows.size(); ++i) position[rows[i]] = i;
  std::vector<PatientResult> results(rows.size());
  std::mutex queue_mutex, results_mutex;
  std::size_t next = 0;
  const auto next_row = [&]() -> std::optional<std::size_t> {
    std::lock_guard lock(queue_mutex);
    if (next == rows.size()) return std::nullopt;
    return rows[next++];
  };
  const auto record = [&](std::size_t row, PatientResult r) {
    std::lock_guard lock(results_mutex);
    results[position.at(row)] = std::move(r);
    done(row, results[position.at(row)]);
  };
  std::thread local([&] {
    run_threads(jobs, [&] {
      while (const auto row = next_row()) record(*row, run_guarded(process, *row));
    });
  });
  try {
    world.serve(next_row, [&](std::size_t row, const std::string& encoded) {
      record(row, decode_result(result_columns(true), encoded));
    });
  } catch (...) {
    local.join();  // a joinable std::thread must not be destroyed
    throw;
  }
  local.join();
  return results;
}

}  // namespace coxa::cohort
