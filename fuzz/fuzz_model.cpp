// libFuzzer target: the model-file reader. The bytes become a .h5 file, which is opened and
// read_model'd as `coxa analyze` and `coxa sweep` do.
#include <cstddef>
#include <cstdint>

#include "coxa/error.hpp"
#include "fuzz_support.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = coxa::fuzz::scratch_dir() / "input.h5";
  coxa::fuzz::write_bytes(path, data, size);
  try {
    const coxa::h5::File file = coxa::h5::File::open_read(path);
    (void)coxa::read_model(file);
  } catch (const coxa::Error&) {
  }
  return 0;
}
