// Writes one output file of the report atomically (temporary name, then rename).
#pragma once
#include <filesystem>
#include <string_view>

namespace coxa::report {

void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

}  // namespace coxa::report
