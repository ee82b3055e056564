// libFuzzer target: read_ct on one file, NIfTI-1 (COXA_FUZZ_CT_NIFTI) or MetaImage .mha.
// A NIfTI input that starts with the gzip magic is given the .nii.gz name, so the mutator
// reaches both the plain and the compressed path from one corpus.
#include <cstddef>
#include <cstdint>

#include "coxa/ct_io.hpp"
#include "coxa/error.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
#ifdef COXA_FUZZ_CT_NIFTI
  const bool gz = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
  const auto path = coxa::fuzz::scratch_dir() / (gz ? "input.nii.gz" : "input.nii");
#else
  const auto path = coxa::fuzz::scratch_dir() / "input.mha";
#endif
  coxa::fuzz::write_bytes(path, data, size);
  try {
    (void)coxa::read_ct(path);
  } catch (const coxa::Error&) {
    // A clean refusal: what the reader must do with bad bytes.
  }
  return 0;
}
