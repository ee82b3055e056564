// Free space on the filesystem of an output, and the one wording of "the disk is full":
// writers call out_of_space_text() when a write fails, so ENOSPC reads the same everywhere
// (docs/limits.md, part B), and require_free_bytes() before a write whose size is known.
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace coxa {

// Below this many free bytes a failed write is blamed on a full disk even when the library
// that failed (HDF5, zlib) lost errno: no output coxa writes fits in less.
inline constexpr std::uint64_t kFullDiskSlackBytes = 1u << 20;

// Bytes an unprivileged writer may still use on the filesystem holding `path` (the nearest
// existing ancestor is asked); empty when statvfs fails.
std::optional<std::uint64_t> free_bytes(const std::filesystem::path& path);

// "no space left on the device holding 'DIR' (N bytes free)" when `saved_errno` is ENOSPC or
// EDQUOT or the filesystem has less than kFullDiskSlackBytes free; empty otherwise.
std::optional<std::string> out_of_space_text(const std::filesystem::path& path, int saved_errno);

// IoError "no space left ..." naming `what`, the bytes needed and the bytes free, when the
// filesystem of `path` has fewer than `bytes` free (+ kFullDiskSlackBytes of margin).
void require_free_bytes(const std::filesystem::path& path, std::uint64_t bytes,
                        const std::string& what);

}  // namespace coxa
