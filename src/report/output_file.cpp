#include "report/output_file.hpp"

#include <fmt/format.h>

#include <fstream>

#include "io/atomic_path.hpp"
#include "coxa/error.hpp"

namespace coxa::report {

void write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  AtomicPath target(path);
  {
    std::ofstream out(target.temp(), std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError(fmt::format("cannot write {}", path.string()));
  }
  target.commit();
}

}  // namespace coxa::report
