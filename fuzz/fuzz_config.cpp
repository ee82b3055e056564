// libFuzzer target: the TOML config loader (load_config on a file, no overrides).
#include <cstddef>
#include <cstdint>

#include "coxa/config.hpp"
#include "coxa/error.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = coxa::fuzz::scratch_dir() / "input.toml";
  coxa::fuzz::write_bytes(path, data, size);
  try {
    (void)coxa::load_config(path, {});
  } catch (const coxa::Error&) {
  }
  return 0;
}
