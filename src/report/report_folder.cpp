#include "report/report_folder.hpp"

#include "coxa/error.hpp"

namespace coxa::report {

namespace fs = std::filesystem;

StagedFolder::StagedFolder(const fs::path& target) : temp_(target) {
  std::error_code ec;
  const auto status = fs::status(temp_.final_path(), ec);
  if (fs::exists(status) && !fs::is_directory(status))
    throw IoError("report folder '" + temp_.final_path().string() +
                  "' exists and is not a folder; expected a new or existing folder");
  if (temp_.final_path().has_parent_path()) fs::create_directories(temp_.final_path().parent_path());
  fs::create_directories(temp_.temp(), ec);
  if (ec)
    throw IoError("cannot create the report's staging folder '" + temp_.temp().string() +
                  "': " + ec.message());
}

fs::path StagedFolder::published(const fs::path& staged) const {
  return temp_.final_path() / staged.lexically_relative(temp_.temp());
}

void StagedFolder::publish(const std::string& last_file) {
  std::error_code ec;
  if (!fs::exists(temp_.final_path(), ec) || fs::is_empty(temp_.final_path(), ec)) {
    temp_.commit();
    return;
  }
  auto move_in = [&](const fs::path& from) {
    std::error_code mv;
    fs::rename(from, temp_.final_path() / from.filename(), mv);
    if (mv)
      throw IoError("cannot move '" + from.string() + "' into the report folder '" +
                    temp_.final_path().string() + "': " + mv.message());
  };
  for (const auto& entry : fs::directory_iterator(temp_.temp()))
    if (entry.path().filename() != last_file) move_in(entry.path());
  if (fs::exists(temp_.temp() / last_file)) move_in(temp_.temp() / last_file);
  // The emptied staging folder is removed by the AtomicPath's destructor.
}

}  // namespace coxa::report
