#include "report/output_file.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <fstream>

#include "io/atomic_path.hpp"
#include "io/disk_space.hpp"
#include "coxa/error.hpp"

namespace coxa::report {

void write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  AtomicPath target(path);
  {
    std::ofstream out(target.temp(), std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      const int saved_errno = errno;  // of the failed write or close
      if (auto full = out_of_space_text(path, saved_errno))
        throw IoError(fmt::format("cannot write {}: {}", path.string(), *full));
      throw IoError(fmt::format("cannot write {}", path.string()));
    }
  }
  target.commit();
}

}  // namespace coxa::report
