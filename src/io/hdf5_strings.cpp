// h5::File::write_strings / read_strings: 1-D variable-length string datasets (the cohort
// summary's text columns). Kept apart from hdf5_file.cpp, which holds the numeric types.
#include <hdf5.h>

#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"

namespace coxa::h5 {

namespace {
Handle vlen_string_type() {
  Handle type(H5Tcopy(H5T_C_S1));
  if (!type.valid() || H5Tset_size(type.get(), H5T_VARIABLE) < 0 ||
      H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0)
    return Handle();
  return type;
}
}  // namespace

void File::write_strings(const std::string& path, const std::vector<std::string>& values) {
  const auto fail = [&](const std::string& what) {
    throw IoError("cannot write HDF5 file '" + path_.string() + "': dataset '" + path + "' " + what);
  };
  if (exists(path)) fail("already exists");
  const auto slash = path.find_last_of('/');
  if (slash != std::string::npos && slash > 0) create_group(path.substr(0, slash));
  Handle type = vlen_string_type();
  const hsize n = values.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  if (!type.valid() || !space.valid()) fail("has no type or dataspace");
  Handle ds(H5Dcreate2(handle_.get(), path.c_str(), type.get(), space.get(), H5P_DEFAULT,
                       H5P_DEFAULT, H5P_DEFAULT));
  if (!ds.valid()) fail("cannot be created");
  std::vector<const char*> pointers;
  for (const auto& v : values) pointers.push_back(v.c_str());
  if (n > 0 && H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()) < 0)
    fail("cannot be written");
  ds = Handle();
  set_attr(path, "units", std::string());  // every dataset carries units; text has none
}

std::vector<std::string> File::read_strings(const std::string& path) const {
  const auto fail = [&](const std::string& what) {
    throw InputError("HDF5 file '" + path_.string() + "': dataset '" + path + "' " + what);
  };
  if (!exists(path)) fail("is missing");
  Handle ds(H5Dopen2(handle_.get(), path.c_str(), H5P_DEFAULT));
  if (!ds.valid()) fail("cannot be opened");
  Handle file_type(H5Dget_type(ds.get()));
  Handle space(H5Dget_space(ds.get()));
  if (H5Tget_class(file_type.get()) != H5T_STRING || !H5Tis_variable_str(file_type.get()) ||
      H5Sget_simple_extent_ndims(space.get()) != 1)
    fail("is not a 1-D array of variable-length strings");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  std::vector<char*> pointers(static_cast<std::size_t>(n), nullptr);
  Handle type = vlen_string_type();
  if (n > 0 && H5Dread(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()) < 0)
    fail("cannot be read");
  std::vector<std::string> values;
  for (char* p : pointers) values.emplace_back(p ? p : "");
#if H5_VERSION_GE(1, 12, 0)
  if (n > 0) H5Treclaim(type.get(), space.get(), H5P_DEFAULT, pointers.data());
#else
  if (n > 0) H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, pointers.data());
#endif
  return values;
}

}  // namespace coxa::h5
