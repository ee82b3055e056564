#include "cohort/patient_folder.hpp"

#include <fmt/format.h>

#include <cstdint>
#include <fstream>

#include "cohort/csv.hpp"
#include "io/atomic_path.hpp"
#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"
#include "io/sweep_file.hpp"

namespace coxa::cohort {

namespace fs = std::filesystem;

namespace {
// Whether `file` opens as HDF5 and passes `test`.
template <class Test>
bool holds(const fs::path& file, Test&& test) {
  try {
    return test(h5::File::open_read(file));
  } catch (const Error&) {
    return false;  // missing, truncated or not HDF5
  }
}
}  // namespace

std::optional<PatientResult> completed_result(const fs::path& folder, const std::string& patient_id,
                                              const std::string& inputs_key) {
  std::ifstream in(folder / kStatusFile, std::ios::binary);
  std::string header, record;
  if (!in || !std::getline(in, header) || !std::getline(in, record)) return std::nullopt;
  PatientResult r;
  try {
    r = decode_result(split_csv_record(header, "status.csv"), record);
  } catch (const Error&) {
    return std::nullopt;
  }
  if (!r.ok || r.patient_id != patient_id || r.inputs_key != inputs_key) return std::nullopt;
  const auto has = [](const char* object) { return [object](const h5::File& f) { return f.exists(object); }; };
  if (!holds(folder / "model.h5", has("/model")) || !holds(folder / "result.h5", has("/analysis")) ||
      !holds(folder / "sweep.h5", holds_complete_sweep) || !fs::exists(folder / "patient.log"))
    return std::nullopt;
  return r;
}

void remove_leftovers(const fs::path& out_dir, const std::string& patient_id) {
  std::error_code ec;
  const std::string prefix = patient_id + ".tmp-";
  for (const auto& entry : fs::directory_iterator(out_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) == 0) fs::remove_all(entry.path(), ec);
  }
}

void write_status(const fs::path& folder, const PatientResult& result) {
  AtomicPath target(folder / kStatusFile);
  {
    std::ofstream out(target.temp(), std::ios::binary);
    out << csv_record(result_columns(true)) << '\n' << encode_result(result, true) << '\n';
    out.flush();
    if (!out) throw IoError("cannot write " + target.temp().string());
  }
  target.commit();
}

std::string fingerprint(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

}  // namespace coxa::cohort
