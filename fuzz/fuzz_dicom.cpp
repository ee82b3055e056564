// libFuzzer target: a DICOM series folder in which one slice (the second of four) is the
// fuzzer's bytes and the others are valid slices of a tiny phantom written by coxa's own
// writer, so the mutated slice is read in the company of a consistent series (sorting,
// spacing and per-slice checks all see it). The corpus seed is that slice unmutated
// (coxa_fuzz_seeds writes it).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "coxa/ct_io.hpp"
#include "coxa/error.hpp"
#include "fuzz_support.hpp"
#include "fuzz_phantom.hpp"

namespace fs = std::filesystem;

namespace {
constexpr int k_mutated_slice = 1;  // 0-based: IM0002.dcm

const std::vector<std::string>& valid_slices() {
  static const std::vector<std::string> slices = [] {
    const fs::path folder = coxa::fuzz::scratch_dir() / "valid-series";
    fs::remove_all(folder);
    coxa::write_dicom_series(coxa::fuzz::tiny_phantom(), folder);
    std::vector<std::string> out;
    for (int k = 1;; ++k) {
      char name[16];
      std::snprintf(name, sizeof name, "IM%04d.dcm", k);
      if (!fs::exists(folder / name)) break;
      out.push_back(coxa::fuzz::read_bytes(folder / name));
    }
    return out;
  }();
  return slices;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& slices = valid_slices();
  const fs::path folder = coxa::fuzz::scratch_dir() / "series";
  fs::remove_all(folder);
  fs::create_directories(folder);
  for (std::size_t k = 0; k < slices.size(); ++k) {
    const fs::path file = folder / ("IM000" + std::to_string(k + 1) + ".dcm");
    if (static_cast<int>(k) == k_mutated_slice)
      coxa::fuzz::write_bytes(file, data, size);
    else
      coxa::fuzz::write_bytes(file, reinterpret_cast<const std::uint8_t*>(slices[k].data()),
                              slices[k].size());
  }
  try {
    (void)coxa::read_ct(folder);
  } catch (const coxa::Error&) {
  }
  return 0;
}
