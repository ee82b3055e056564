// RAII wrappers over the HDF5 C API (hdf5_file.hpp). Every failure becomes an IoError (write)
// or an InputError (read) that names the file and the object, plus HDF5's own innermost
// message where it has one, because HDF5's automatic stderr printing is switched off.
#include "io/hdf5_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <limits>
#include <mutex>
#include <system_error>
#include <type_traits>
#include <vector>

#include "coxa/error.hpp"
#include "io/disk_space.hpp"

namespace coxa::h5 {

static_assert(std::is_same_v<hid_t, std::int64_t>, "Handle stores hid_t as int64 (HDF5 >= 1.10)");
static_assert(std::is_same_v<hsize, hsize_t>, "h5::hsize must match hsize_t");

namespace {

void ensure_init() {
  // Why: HDF5 prints a stack trace to stderr for every failed call by default, including the
  // probes (H5Lexists on a missing path) that are part of normal operation here.
  static const bool done = [] {
    // Why: a file whose writes failed (disk full) cannot be closed; HDF5's atexit shutdown
    // then retries the close and segfaults (issue #16). Every coxa File is closed by RAII
    // before exit, so the shutdown has nothing left to flush.
    H5dont_atexit();
    H5open();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

herr_t innermost_message(unsigned n, const H5E_error2_t* err, void* out) {
  if (n == 0 && err->desc != nullptr) *static_cast<std::string*>(out) = err->desc;
  return 0;
}

// HDF5's description of the most recent failure ("" if none), e.g. "unable to open file".
std::string hdf5_detail() {
  std::string msg;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_message, &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg.empty() ? std::string() : " (HDF5: " + msg + ")";
}

std::string in_file(const std::filesystem::path& file) {
  return "HDF5 file '" + file.string() + "': ";
}

// Files whose writes failed (issue #16: a full disk). HDF5 cannot close an object of such a
// file: closing a dataset whose chunks did not reach the disk retries the flush inside the
// library's free-space manager and crashes (H5Dclose -> H5MF_alloc -> H5SL_search, signal 11).
// So their handles are left open (leaked) rather than closed; the temporary file is removed
// by its AtomicPath and the process exits with the write error. Other files close as usual.
std::atomic<bool> any_failed_file{false};
std::mutex failed_files_mutex;
std::vector<std::string> failed_files;

void mark_failed(const std::filesystem::path& file) {
  std::lock_guard<std::mutex> lock(failed_files_mutex);
  failed_files.push_back(file.string());
  any_failed_file = true;
}

// True when `id` (a file, group, dataset or attribute) belongs to a file whose writes failed.
bool of_failed_file(hid_t id) {
  if (!any_failed_file) return false;
  const H5I_type_t type = H5Iget_type(id);
  if (type != H5I_FILE && type != H5I_GROUP && type != H5I_DATASET && type != H5I_ATTR) return false;
  char name[4096];
  const ssize_t n = H5Fget_name(id, name, sizeof name);
  if (n <= 0 || static_cast<std::size_t>(n) >= sizeof name) return false;
  std::lock_guard<std::mutex> lock(failed_files_mutex);
  return std::find(failed_files.begin(), failed_files.end(), std::string(name, static_cast<std::size_t>(n))) !=
         failed_files.end();
}

[[noreturn]] void write_error(const std::filesystem::path& file, const std::string& what) {
  const int saved_errno = errno;  // HDF5 keeps the errno of the failed write(2), if any
  const std::string detail = hdf5_detail();
  mark_failed(file);
  // A full disk shows up as anything from "inflate() failed" to "file write failed": say so.
  if (auto full = out_of_space_text(file, saved_errno))
    throw IoError("cannot write " + in_file(file) + *full + "; " + what + detail);
  throw IoError("cannot write " + in_file(file) + what + detail);
}

[[noreturn]] void read_error(const std::filesystem::path& file, const std::string& what) {
  throw InputError(in_file(file) + what + hdf5_detail());
}

std::string quoted(const std::string& object_path) { return "'" + object_path + "'"; }

std::string shape_text(const std::vector<hsize>& dims) {
  if (dims.empty()) return "scalar";
  std::string s = "(";
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (i) s += ',';
    s += std::to_string(dims[i]);
  }
  return s + ")";
}

hsize element_count(const std::vector<hsize>& dims) {
  hsize n = 1;
  for (hsize d : dims) n *= d;
  return n;
}

// Memory (native) and file (fixed little-endian, portable) types of each element type.
template <typename T>
struct TypeOf;
template <>
struct TypeOf<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
};
template <>
struct TypeOf<float> {
  static hid_t mem() { return H5T_NATIVE_FLOAT; }
  static hid_t file() { return H5T_IEEE_F32LE; }
};
template <>
struct TypeOf<std::int32_t> {
  static hid_t mem() { return H5T_NATIVE_INT32; }
  static hid_t file() { return H5T_STD_I32LE; }
};
template <>
struct TypeOf<std::uint8_t> {
  static hid_t mem() { return H5T_NATIVE_UINT8; }
  static hid_t file() { return H5T_STD_U8LE; }
};
template <>
struct TypeOf<std::int8_t> {
  static hid_t mem() { return H5T_NATIVE_INT8; }
  static hid_t file() { return H5T_STD_I8LE; }
};

Handle make_space(const std::vector<hsize>& dims) {
  if (dims.empty()) return Handle(H5Screate(H5S_SCALAR));
  return Handle(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
}

// Fixed-length UTF-8 string type of exactly the text's length (HDF5 allows no size 0).
Handle string_type(const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1));
  if (!type.valid() || H5Tset_size(type.get(), std::max<std::size_t>(1, value.size())) < 0 ||
      H5Tset_strpad(type.get(), H5T_STR_NULLTERM) < 0 || H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0)
    return Handle();
  return type;
}

Handle link_create_plist() {
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  if (lcpl.valid()) H5Pset_create_intermediate_group(lcpl.get(), 1);
  return lcpl;
}

// Reads one string through `read(memtype, buffer)` (H5Aread or H5Dread), accepting both
// fixed-length strings (coxa) and variable-length ones (h5py's default). Empty on failure.
template <typename ReadFn>
std::optional<std::string> read_string_value(hid_t file_type, hid_t space, ReadFn read) {
  if (H5Tget_class(file_type) != H5T_STRING) return std::nullopt;
  if (H5Sget_simple_extent_npoints(space) != 1) return std::nullopt;
  Handle mem(H5Tcopy(H5T_C_S1));
  if (!mem.valid()) return std::nullopt;
  H5Tset_cset(mem.get(), H5Tget_cset(file_type));
  if (H5Tis_variable_str(file_type) > 0) {
    H5Tset_size(mem.get(), H5T_VARIABLE);
    char* text = nullptr;
    if (read(mem.get(), static_cast<void*>(&text)) < 0) return std::nullopt;
    std::string value = text ? text : "";
    H5free_memory(text);
    return value;
  }
  const std::size_t size = H5Tget_size(file_type);
  if (size == 0) return std::nullopt;
  // One spare byte so HDF5 can always null-terminate, whatever the file's padding.
  H5Tset_size(mem.get(), size + 1);
  H5Tset_strpad(mem.get(), H5T_STR_NULLTERM);
  std::vector<char> buffer(size + 1, '\0');
  if (read(mem.get(), static_cast<void*>(buffer.data())) < 0) return std::nullopt;
  return std::string(buffer.data(), strnlen(buffer.data(), buffer.size()));
}

// Reads a numeric attribute or dataset element-wise as int64, from any integer type or an
// enum over one (h5py stores numpy bool as an int8 enum). Empty if not integral.
template <typename ReadFn>
std::optional<std::vector<std::int64_t>> read_integers(hid_t file_type, std::size_t count,
                                                       ReadFn read) {
  std::vector<std::int64_t> out(count);
  const H5T_class_t cls = H5Tget_class(file_type);
  if (cls == H5T_INTEGER) {
    if (count > 0 && read(H5T_NATIVE_INT64, static_cast<void*>(out.data())) < 0)
      return std::nullopt;
    return out;
  }
  if (cls != H5T_ENUM) return std::nullopt;
  Handle base(H5Tget_super(file_type));
  Handle native(H5Tget_native_type(file_type, H5T_DIR_ASCEND));
  if (!base.valid() || !native.valid()) return std::nullopt;
  const std::size_t size = H5Tget_size(native.get());
  const bool is_signed = H5Tget_sign(base.get()) == H5T_SGN_2;
  if (size != 1 && size != 2 && size != 4 && size != 8) return std::nullopt;
  std::vector<unsigned char> raw(count * size);
  if (count > 0 && read(native.get(), static_cast<void*>(raw.data())) < 0) return std::nullopt;
  for (std::size_t i = 0; i < count; ++i) {
    std::uint64_t u = 0;
    std::memcpy(&u, raw.data() + i * size, size);  // assumes a little-endian host
    if (is_signed && size < 8 && (u >> (8 * size - 1)) & 1) u |= ~std::uint64_t{0} << (8 * size);
    out[i] = static_cast<std::int64_t>(u);
  }
  return out;
}

std::vector<hsize> dims_of(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize> dims(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return dims;
}

}  // namespace

// ---- Handle ----------------------------------------------------------------------------

Handle::Handle(std::int64_t id) : id_(id < 0 ? -1 : id) {}

Handle::Handle(Handle&& other) noexcept : id_(other.id_) { other.id_ = -1; }

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    Handle old(std::move(*this));  // closes the current id on scope exit
    id_ = other.id_;
    other.id_ = -1;
  }
  return *this;
}

Handle::~Handle() {
  if (id_ < 0 || H5Iis_valid(id_) <= 0) return;
  if (of_failed_file(id_)) return;  // cannot be closed: see mark_failed
  switch (H5Iget_type(id_)) {
    case H5I_FILE:
      H5Fclose(id_);
      break;
    case H5I_GROUP:
      H5Gclose(id_);
      break;
    case H5I_DATASET:
      H5Dclose(id_);
      break;
    case H5I_DATASPACE:
      H5Sclose(id_);
      break;
    case H5I_DATATYPE:
      H5Tclose(id_);
      break;
    case H5I_ATTR:
      H5Aclose(id_);
      break;
    case H5I_GENPROP_LST:
      H5Pclose(id_);
      break;
    default:
      H5Idec_ref(id_);
      break;
  }
}

// ---- File: opening -----------------------------------------------------------------------

namespace {

Handle file_access_plist() {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  // Why: the 1.8 object format is read by every current HDF5 (h5py, HDFView, ParaView) and,
  // unlike the earliest one, stores attributes over 64 KiB (a long config_toml).
  if (fapl.valid()) H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18);
  return fapl;
}

}  // namespace

File File::create(const std::filesystem::path& path) {
  ensure_init();
  Handle fapl = file_access_plist();
  Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()));
  if (!f.valid()) write_error(path, "the file cannot be created");
  return File(std::move(f), path);
}

File File::open_read(const std::filesystem::path& path) {
  ensure_init();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw InputError(in_file(path) + "the file does not exist");
  if (std::filesystem::is_directory(path, ec))
    throw InputError(in_file(path) + "is a directory, not an HDF5 file");
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw InputError(in_file(path) + "is not an HDF5 file (or cannot be read)");
  }
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) read_error(path, "the file cannot be opened for reading");
  return File(std::move(f), path);
}

File File::open_write(const std::filesystem::path& path) {
  ensure_init();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw IoError("cannot write " + in_file(path) + "the file does not exist");
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
  if (!f.valid()) write_error(path, "the file cannot be opened for writing");
  return File(std::move(f), path);
}

void File::flush() {
  if (handle_.valid() && H5Fflush(handle_.get(), H5F_SCOPE_LOCAL) < 0)
    write_error(path_, "flushing to disk failed");
}

void File::close() {
  if (!handle_.valid()) return;
  // Flush first so a write error (disk full) is reported; the close itself cannot report.
  unsigned intent = 0;
  const bool writable = H5Fget_intent(handle_.get(), &intent) >= 0 && (intent & H5F_ACC_RDWR);
  const bool flushed = !writable || H5Fflush(handle_.get(), H5F_SCOPE_LOCAL) >= 0;
  Handle closing(std::move(handle_));
  if (!flushed) write_error(path_, "flushing to disk failed");
}

// ---- File: groups and existence -----------------------------------------------------------

bool File::exists(const std::string& object_path) const {
  if (!handle_.valid() || object_path.empty()) return false;
  if (object_path == "/") return true;
  // H5Lexists fails (rather than answering false) when a parent is missing: walk down.
  std::size_t pos = object_path[0] == '/' ? 1 : 0;
  while (pos < object_path.size()) {
    std::size_t next = object_path.find('/', pos);
    if (next == std::string::npos) next = object_path.size();
    if (next > pos) {
      const std::string prefix = object_path.substr(0, next);
      if (H5Lexists(handle_.get(), prefix.c_str(), H5P_DEFAULT) <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
    }
    pos = next + 1;
  }
  // The last link may dangle (a soft link to nothing): the object must exist too.
  const htri_t ok = H5Oexists_by_name(handle_.get(), object_path.c_str(), H5P_DEFAULT);
  H5Eclear2(H5E_DEFAULT);
  return ok > 0;
}

void File::create_group(const std::string& group_path) {
  if (exists(group_path)) {
    H5O_info_t info;
    if (H5Oget_info_by_name2(handle_.get(), group_path.c_str(), &info, H5O_INFO_BASIC,
                             H5P_DEFAULT) < 0 ||
        info.type != H5O_TYPE_GROUP)
      write_error(path_, quoted(group_path) + " exists and is not a group");
    return;
  }
  Handle lcpl = link_create_plist();
  Handle g(H5Gcreate2(handle_.get(), group_path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!g.valid()) write_error(path_, "group " + quoted(group_path) + " cannot be created");
}

// ---- File: writing ---------------------------------------------------------------------------

namespace {

H5O_type_t object_type(const File& file, hid_t fid, const std::string& path) {
  H5O_info_t info;
  if (!file.exists(path) ||
      H5Oget_info_by_name2(fid, path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0)
    return H5O_TYPE_UNKNOWN;
  return info.type;
}

// Removes an existing dataset so a rewrite (a rerun into the same file) replaces it; a group
// in the way is refused rather than deleted with everything below it.
void unlink_if_present(const File& file, hid_t fid, const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash != std::string::npos && slash > 0) {
    const std::string parent = path.substr(0, slash);
    const H5O_type_t type = object_type(file, fid, parent);
    if (type != H5O_TYPE_UNKNOWN && type != H5O_TYPE_GROUP)
      write_error(file.path(), "dataset " + quoted(path) + " cannot be created: " + quoted(parent) +
                                   " is not a group");
  }
  const H5O_type_t type = object_type(file, fid, path);
  if (type == H5O_TYPE_UNKNOWN) return;
  if (type != H5O_TYPE_DATASET)
    write_error(file.path(), "dataset " + quoted(path) + " cannot replace the group there");
  if (H5Ldelete(fid, path.c_str(), H5P_DEFAULT) < 0)
    write_error(file.path(), "the existing " + quoted(path) + " cannot be replaced");
}

// Dataset creation properties: chunked (each chunk dimension clamped to the data's, which
// fixed-size datasets require), byte-shuffled and deflated when chunk is non-empty.
Handle dataset_create_plist(const std::filesystem::path& file, const std::string& path,
                            const std::vector<hsize>& dims, const Storage& storage) {
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (!dcpl.valid()) write_error(file, "dataset " + quoted(path) + ": no property list");
  const bool empty = std::find(dims.begin(), dims.end(), hsize{0}) != dims.end();
  if (storage.chunk.empty() || dims.empty() || empty) return dcpl;
  if (storage.chunk.size() != dims.size())
    write_error(file, "dataset " + quoted(path) + ": chunk " + shape_text(storage.chunk) +
                          " does not match the rank of shape " + shape_text(dims));
  std::vector<hsize> chunk(dims.size());
  for (std::size_t i = 0; i < dims.size(); ++i)
    chunk[i] = std::clamp<hsize>(storage.chunk[i], 1, dims[i]);
  if (H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) < 0 ||
      H5Pset_shuffle(dcpl.get()) < 0 ||
      H5Pset_deflate(dcpl.get(), static_cast<unsigned>(std::clamp(storage.deflate_level, 0, 9))) <
          0)
    write_error(file, "dataset " + quoted(path) + ": chunked compression cannot be set up");
  return dcpl;
}

Handle create_dataset(const File& file, hid_t fid, const std::string& path, hid_t file_type,
                      const std::vector<hsize>& dims, const Storage& storage) {
  unlink_if_present(file, fid, path);
  Handle space = make_space(dims);
  Handle dcpl = dataset_create_plist(file.path(), path, dims, storage);
  Handle lcpl = link_create_plist();
  if (!space.valid() || !lcpl.valid())
    write_error(file.path(), "dataset " + quoted(path) + ": no dataspace for " + shape_text(dims));
  Handle ds(
      H5Dcreate2(fid, path.c_str(), file_type, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT));
  if (!ds.valid()) write_error(file.path(), "dataset " + quoted(path) + " cannot be created");
  return ds;
}

template <typename T>
void write_array(File& file, hid_t fid, const std::string& path, const std::vector<T>& data,
                 const std::vector<hsize>& dims, const std::string& units, const Storage& storage) {
  if (data.size() != element_count(dims))
    write_error(file.path(), "dataset " + quoted(path) + " of shape " + shape_text(dims) +
                                 " given " + std::to_string(data.size()) + " values");
  Handle ds = create_dataset(file, fid, path, TypeOf<T>::file(), dims, storage);
  if (!data.empty() &&
      H5Dwrite(ds.get(), TypeOf<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
    write_error(file.path(), "dataset " + quoted(path) + " cannot be written");
  ds = Handle();
  file.set_attr(path, "units", units);
}

}  // namespace

void File::write(const std::string& path, const std::vector<double>& data,
                 const std::vector<hsize>& dims, const std::string& units, const Storage& s) {
  write_array(*this, handle_.get(), path, data, dims, units, s);
}
void File::write(const std::string& path, const std::vector<float>& data,
                 const std::vector<hsize>& dims, const std::string& units, const Storage& s) {
  write_array(*this, handle_.get(), path, data, dims, units, s);
}
void File::write(const std::string& path, const std::vector<std::int32_t>& data,
                 const std::vector<hsize>& dims, const std::string& units, const Storage& s) {
  write_array(*this, handle_.get(), path, data, dims, units, s);
}
void File::write(const std::string& path, const std::vector<std::uint8_t>& data,
                 const std::vector<hsize>& dims, const std::string& units, const Storage& s) {
  write_array(*this, handle_.get(), path, data, dims, units, s);
}
void File::write(const std::string& path, const std::vector<std::int8_t>& data,
                 const std::vector<hsize>& dims, const std::string& units, const Storage& s) {
  write_array(*this, handle_.get(), path, data, dims, units, s);
}

void File::write_scalar(const std::string& path, double value, const std::string& units) {
  write(path, std::vector<double>{value}, {}, units);
}
void File::write_scalar(const std::string& path, std::int32_t value, const std::string& units) {
  write(path, std::vector<std::int32_t>{value}, {}, units);
}

void File::write_string(const std::string& path, const std::string& value) {
  Handle type = string_type(value);
  if (!type.valid()) write_error(path_, "dataset " + quoted(path) + ": no string type");
  Handle ds = create_dataset(*this, handle_.get(), path, type.get(), {}, {});
  if (H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, value.c_str()) < 0)
    write_error(path_, "dataset " + quoted(path) + " cannot be written");
  ds = Handle();
  set_attr(path, "units", std::string());  // every dataset carries units; a string has none
}

namespace {

// Why: the (na, nl) sweep datasets are filled chunk by chunk like the float fields, so every
// element type shares the creation defaults and the bounds checks of one slab write.
template <typename T>
void create_slab_dataset(File& file, hid_t fid, const std::string& path,
                         const std::vector<hsize>& dims, const std::string& units,
                         const Storage& storage) {
  Storage chunked = storage;
  if (chunked.chunk.empty()) {
    // Why: a default of one row along the last axis per chunk, the unit write_slab fills.
    chunked.chunk.assign(dims.size(), 1);
    if (!dims.empty()) chunked.chunk.back() = dims.back();
  }
  create_dataset(file, fid, path, TypeOf<T>::file(), dims, chunked);
  file.set_attr(path, "units", units);
}

template <typename T>
void write_slab_of(const File& file, hid_t fid, const std::string& path, const std::vector<T>& data,
                   const std::vector<hsize>& offset, const std::vector<hsize>& count) {
  const std::filesystem::path& fpath = file.path();
  const std::string what = "dataset " + quoted(path);
  Handle ds(H5Dopen2(fid, path.c_str(), H5P_DEFAULT));
  if (!ds.valid()) write_error(fpath, what + " cannot be opened for a slab write");
  Handle file_space(H5Dget_space(ds.get()));
  const std::vector<hsize> dims = dims_of(file_space.get());
  if (offset.size() != dims.size() || count.size() != dims.size())
    write_error(fpath, what + " of shape " + shape_text(dims) + ": slab offset/count rank " +
                           std::to_string(offset.size()) + "/" + std::to_string(count.size()));
  for (std::size_t i = 0; i < dims.size(); ++i)
    if (offset[i] + count[i] > dims[i])
      write_error(fpath, what + " of shape " + shape_text(dims) + ": slab at " +
                             shape_text(offset) + " of " + shape_text(count) + " overruns it");
  if (data.size() != element_count(count))
    write_error(fpath, what + ": slab " + shape_text(count) + " given " +
                           std::to_string(data.size()) + " values");
  if (data.empty()) return;
  Handle mem_space = make_space(count);
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, offset.data(), nullptr, count.data(),
                          nullptr) < 0 ||
      H5Dwrite(ds.get(), TypeOf<T>::mem(), mem_space.get(), file_space.get(), H5P_DEFAULT,
               data.data()) < 0)
    write_error(fpath, what + ": slab at " + shape_text(offset) + " cannot be written");
}

}  // namespace

void File::create_f32(const std::string& path, const std::vector<hsize>& dims,
                      const std::string& units, const Storage& storage) {
  create_slab_dataset<float>(*this, handle_.get(), path, dims, units, storage);
}
void File::create_f64(const std::string& path, const std::vector<hsize>& dims,
                      const std::string& units, const Storage& storage) {
  create_slab_dataset<double>(*this, handle_.get(), path, dims, units, storage);
}
void File::create_i32(const std::string& path, const std::vector<hsize>& dims,
                      const std::string& units, const Storage& storage) {
  create_slab_dataset<std::int32_t>(*this, handle_.get(), path, dims, units, storage);
}

void File::write_slab(const std::string& path, const std::vector<float>& data,
                      const std::vector<hsize>& offset, const std::vector<hsize>& count) {
  write_slab_of(*this, handle_.get(), path, data, offset, count);
}
void File::write_slab(const std::string& path, const std::vector<double>& data,
                      const std::vector<hsize>& offset, const std::vector<hsize>& count) {
  write_slab_of(*this, handle_.get(), path, data, offset, count);
}
void File::write_slab(const std::string& path, const std::vector<std::int32_t>& data,
                      const std::vector<hsize>& offset, const std::vector<hsize>& count) {
  write_slab_of(*this, handle_.get(), path, data, offset, count);
}

// ---- File: attributes ------------------------------------------------------------------------

namespace {

template <typename WriteFn>
void write_attr(const File& file, hid_t fid, const std::string& object_path,
                const std::string& name, hid_t type, WriteFn write) {
  const std::string what = "attribute '" + name + "' on " + quoted(object_path);
  Handle obj(H5Oopen(fid, object_path.c_str(), H5P_DEFAULT));
  if (!obj.valid()) write_error(file.path(), what + ": the object does not exist");
  if (H5Aexists(obj.get(), name.c_str()) > 0 && H5Adelete(obj.get(), name.c_str()) < 0)
    write_error(file.path(), what + " cannot be replaced");
  Handle space(H5Screate(H5S_SCALAR));
  Handle attr(H5Acreate2(obj.get(), name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid() || write(attr.get()) < 0) write_error(file.path(), what + " cannot be written");
}

// Opens an attribute for reading; invalid Handle if the object or the attribute is absent.
Handle open_attr(hid_t fid, const File& file, const std::string& object_path,
                 const std::string& name) {
  if (!file.exists(object_path)) return Handle();
  Handle obj(H5Oopen(fid, object_path.c_str(), H5P_DEFAULT));
  if (!obj.valid() || H5Aexists(obj.get(), name.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return Handle();
  }
  return Handle(H5Aopen(obj.get(), name.c_str(), H5P_DEFAULT));
}

}  // namespace

void File::set_attr(const std::string& object_path, const std::string& name,
                    const std::string& value) {
  Handle type = string_type(value);
  write_attr(*this, handle_.get(), object_path, name, type.get(),
             [&](hid_t a) { return H5Awrite(a, type.get(), value.c_str()); });
}

void File::set_attr(const std::string& object_path, const std::string& name, double value) {
  write_attr(*this, handle_.get(), object_path, name, H5T_IEEE_F64LE,
             [&](hid_t a) { return H5Awrite(a, H5T_NATIVE_DOUBLE, &value); });
}

void File::set_attr(const std::string& object_path, const std::string& name, std::int64_t value) {
  write_attr(*this, handle_.get(), object_path, name, H5T_STD_I64LE,
             [&](hid_t a) { return H5Awrite(a, H5T_NATIVE_INT64, &value); });
}

std::optional<std::string> File::attr_string(const std::string& object_path,
                                             const std::string& name) const {
  Handle attr = open_attr(handle_.get(), *this, object_path, name);
  if (!attr.valid()) return std::nullopt;
  Handle type(H5Aget_type(attr.get()));
  Handle space(H5Aget_space(attr.get()));
  auto value = read_string_value(
      type.get(), space.get(), [&](hid_t mem, void* buf) { return H5Aread(attr.get(), mem, buf); });
  if (!value)
    read_error(path_,
               "attribute '" + name + "' on " + quoted(object_path) + " is not a single string");
  return value;
}

std::optional<double> File::attr_double(const std::string& object_path,
                                        const std::string& name) const {
  Handle attr = open_attr(handle_.get(), *this, object_path, name);
  if (!attr.valid()) return std::nullopt;
  Handle type(H5Aget_type(attr.get()));
  Handle space(H5Aget_space(attr.get()));
  const H5T_class_t cls = H5Tget_class(type.get());
  double value = 0;
  if ((cls != H5T_FLOAT && cls != H5T_INTEGER) || H5Sget_simple_extent_npoints(space.get()) != 1 ||
      H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &value) < 0)
    read_error(path_,
               "attribute '" + name + "' on " + quoted(object_path) + " is not a single number");
  return value;
}

// ---- File: reading ---------------------------------------------------------------------------

namespace {

struct OpenDataset {
  Handle ds, type, space;
  std::vector<hsize> dims;
  std::size_t count = 0;
};

OpenDataset open_dataset(const File& file, hid_t fid, const std::string& path) {
  if (!file.exists(path)) read_error(file.path(), "dataset " + quoted(path) + " is missing");
  OpenDataset d;
  d.ds = Handle(H5Dopen2(fid, path.c_str(), H5P_DEFAULT));
  if (!d.ds.valid()) read_error(file.path(), quoted(path) + " is not a dataset");
  d.type = Handle(H5Dget_type(d.ds.get()));
  d.space = Handle(H5Dget_space(d.ds.get()));
  if (!d.type.valid() || !d.space.valid())
    read_error(file.path(), "dataset " + quoted(path) + " cannot be inspected");
  if (H5Sget_simple_extent_type(d.space.get()) == H5S_NULL)
    read_error(file.path(), "dataset " + quoted(path) + " holds no data (null dataspace)");
  d.dims = dims_of(d.space.get());
  d.count = static_cast<std::size_t>(element_count(d.dims));
  return d;
}

std::string class_name(hid_t type) {
  switch (H5Tget_class(type)) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "floating point";
    case H5T_STRING:
      return "string";
    case H5T_ENUM:
      return "enum";
    case H5T_COMPOUND:
      return "compound";
    default:
      return "another type";
  }
}

template <typename T>
Array<T> read_bounded_integers(const File& file, hid_t fid, const std::string& path) {
  OpenDataset d = open_dataset(file, fid, path);
  // A dataset stored as T's own integer type (size and sign) holds no value outside T's range:
  // read it as T, without the int64 copy and its check (a CT's label volume is tens of MB, which
  // the copy made eight times larger: the sweep's setup spent a third of its time here).
  if (H5Tget_class(d.type.get()) == H5T_INTEGER && H5Tget_size(d.type.get()) == sizeof(T) &&
      (H5Tget_sign(d.type.get()) == H5T_SGN_2) == std::numeric_limits<T>::is_signed) {
    Array<T> same{std::vector<T>(d.count), d.dims};
    if (d.count > 0 &&
        H5Dread(d.ds.get(), TypeOf<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, same.data.data()) < 0)
      read_error(file.path(), "dataset " + quoted(path) + " cannot be read");
    return same;
  }
  auto values = read_integers(d.type.get(), d.count, [&](hid_t mem, void* buf) {
    return H5Dread(d.ds.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
  });
  if (!values)
    read_error(file.path(), "dataset " + quoted(path) + " has type " + class_name(d.type.get()) +
                                "; expected integer");
  Array<T> out{std::vector<T>(d.count), d.dims};
  constexpr auto lo = static_cast<std::int64_t>(std::numeric_limits<T>::min());
  constexpr auto hi = static_cast<std::int64_t>(std::numeric_limits<T>::max());
  for (std::size_t i = 0; i < d.count; ++i) {
    const std::int64_t v = (*values)[i];
    if (v < lo || v > hi)
      read_error(file.path(), "dataset " + quoted(path) + " element " + std::to_string(i) + " = " +
                                  std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                                  std::to_string(hi) + "]");
    out.data[i] = static_cast<T>(v);
  }
  return out;
}

}  // namespace

Array<double> File::read_f64(const std::string& path) const {
  OpenDataset d = open_dataset(*this, handle_.get(), path);
  const H5T_class_t cls = H5Tget_class(d.type.get());
  // Integers are accepted too: a hand-made file (h5py) easily stores 24 rather than 24.0.
  if (cls != H5T_FLOAT && cls != H5T_INTEGER)
    read_error(path_, "dataset " + quoted(path) + " has type " + class_name(d.type.get()) +
                          "; expected floating point");
  Array<double> out{std::vector<double>(d.count), d.dims};
  if (d.count > 0 &&
      H5Dread(d.ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data.data()) < 0)
    read_error(path_, "dataset " + quoted(path) + " cannot be read");
  return out;
}

Array<std::int32_t> File::read_i32(const std::string& path) const {
  return read_bounded_integers<std::int32_t>(*this, handle_.get(), path);
}

Array<std::uint8_t> File::read_u8(const std::string& path) const {
  return read_bounded_integers<std::uint8_t>(*this, handle_.get(), path);
}

std::string File::read_string(const std::string& path) const {
  OpenDataset d = open_dataset(*this, handle_.get(), path);
  auto value = read_string_value(d.type.get(), d.space.get(), [&](hid_t mem, void* buf) {
    return H5Dread(d.ds.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
  });
  if (!value)
    read_error(path_, "dataset " + quoted(path) + " of type " + class_name(d.type.get()) +
                          " and shape " + shape_text(d.dims) + " is not a single string");
  return *value;
}

double File::read_scalar_f64(const std::string& path) const {
  Array<double> a = read_f64(path);
  if (a.data.size() != 1)
    read_error(path_, "dataset " + quoted(path) + " has shape " + shape_text(a.dims) +
                          "; expected a scalar");
  return a.data[0];
}

// ---- AtomicPath ------------------------------------------------------------------------------

}  // namespace coxa::h5
