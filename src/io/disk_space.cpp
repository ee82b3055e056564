#include "io/disk_space.hpp"

#include <sys/statvfs.h>

#include <cerrno>

#include "coxa/error.hpp"

namespace coxa {

namespace {

std::filesystem::path existing_ancestor(std::filesystem::path p) {
  std::error_code ec;
  if (p.empty()) p = ".";
  while (!std::filesystem::exists(p, ec) && p.has_parent_path() && p.parent_path() != p)
    p = p.parent_path();
  if (!std::filesystem::exists(p, ec)) p = ".";
  // The folder an output goes into, not the (temp) file itself.
  if (!std::filesystem::is_directory(p, ec) && p.has_parent_path()) p = p.parent_path();
  return p.empty() ? std::filesystem::path(".") : p;
}

}  // namespace

std::optional<std::uint64_t> free_bytes(const std::filesystem::path& path) {
  struct statvfs s {};
  if (statvfs(existing_ancestor(path).c_str(), &s) != 0) return std::nullopt;
  return static_cast<std::uint64_t>(s.f_bavail) * static_cast<std::uint64_t>(s.f_frsize);
}

std::optional<std::string> out_of_space_text(const std::filesystem::path& path, int saved_errno) {
  const auto free = free_bytes(path);
  const bool full = saved_errno == ENOSPC || saved_errno == EDQUOT ||
                    (free && *free < kFullDiskSlackBytes);
  if (!full) return std::nullopt;
  std::string text = "no space left on the device holding '" + existing_ancestor(path).string() + "'";
  if (free) text += " (" + std::to_string(*free) + " bytes free)";
  return text;
}

void require_free_bytes(const std::filesystem::path& path, std::uint64_t bytes,
                        const std::string& what) {
  const auto free = free_bytes(path);
  if (!free || *free >= bytes + kFullDiskSlackBytes) return;
  throw IoError("no space left on the device holding '" + existing_ancestor(path).string() +
                "' for " + what + ": about " + std::to_string(bytes) + " bytes needed (plus " +
                std::to_string(kFullDiskSlackBytes) + " of margin), " + std::to_string(*free) +
                " bytes free");
}

}  // namespace coxa
