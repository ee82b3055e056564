// libFuzzer target: read_mesh on one file whose extension is COXA_FUZZ_MESH_EXT (".stl",
// ".ply" or ".obj"; one executable per format, so each corpus stays one format).
#include <cstddef>
#include <cstdint>

#include "coxa/error.hpp"
#include "coxa/mesh.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = coxa::fuzz::scratch_dir() / ("input" COXA_FUZZ_MESH_EXT);
  coxa::fuzz::write_bytes(path, data, size);
  try {
    (void)coxa::read_mesh(path);
  } catch (const coxa::Error&) {
  }
  return 0;
}
