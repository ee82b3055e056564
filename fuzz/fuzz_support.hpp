// Shared by the libFuzzer targets (fuzz/README in docs/limits.md, "Fuzzing and sanitizers"):
// each target writes the fuzzer's bytes where a reader expects a file, calls the reader, and
// accepts only a clean coxa::Error. Anything else (another exception, a crash, an ASan or
// UBSan report, a malloc over libFuzzer's limit) is a finding.
#pragma once
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace coxa::fuzz {

// A per-process scratch folder: parallel fuzzer processes (-jobs) never share files.
inline std::filesystem::path scratch_dir() {
  static const std::filesystem::path dir = [] {
    const char* base = std::getenv("TMPDIR");
    std::filesystem::path d = std::filesystem::path(base && *base ? base : "/tmp") /
                              ("coxa-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void write_bytes(const std::filesystem::path& path, const std::uint8_t* data,
                        std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

inline std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace coxa::fuzz
