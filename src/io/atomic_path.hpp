// Writes an output through a temporary name beside the final one and renames it into place
// on commit(), so a reader never sees a half-written file or folder. If commit() is never
// called (an exception, a kill), the destructor removes the temporary: the output is complete
// or absent. Used by every writer (HDF5 files, STL, NIfTI, MetaImage, DICOM series folders).
#pragma once
#include <filesystem>

namespace coxa {

class AtomicPath {
 public:
  explicit AtomicPath(std::filesystem::path final_path);
  ~AtomicPath();
  AtomicPath(const AtomicPath&) = delete;
  AtomicPath& operator=(const AtomicPath&) = delete;
  const std::filesystem::path& temp() const { return temp_; }
  const std::filesystem::path& final_path() const { return final_; }
  void commit();  // rename temp -> final (IoError on failure); an empty final folder is replaced

 private:
  std::filesystem::path final_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

}  // namespace coxa
