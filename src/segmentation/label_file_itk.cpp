// Label files through ITK's image IO: NIfTI, NRRD (Slicer's .seg.nrrd included) and MetaImage.
// The only file of coxa that includes ITK's headers for reading (they are slow to compile and
// must stay out of coxa_core). ITK reports every format in LPS, coxa's frame: it flips NIfTI's
// RAS itself and turns a NRRD's "list" axis (Slicer's 4-D layers) into pixel components.
//
// The IO object is chosen by the file's extension rather than by ITK's factory probing, so
// that only the three documented formats are ever read and an unsupported file gets a message
// naming the extensions that are.
#include <itkImageIOBase.h>
#include <itkMetaDataObject.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>

#include <fmt/format.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cctype>
#include <cmath>

#include "coxa/error.hpp"
#include "segmentation/label_import_detail.hpp"

namespace coxa::labelfile {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& path, const std::string& message) {
  throw InputError(describe(path) + ": " + message);
}

bool ends_with(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

struct Format {
  std::string name;
  itk::ImageIOBase::Pointer io;
};

Format format_for(const fs::path& path) {
  std::string file = path.filename().string();
  std::transform(file.begin(), file.end(), file.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ends_with(file, ".nii") || ends_with(file, ".nii.gz"))
    return {"nifti", itk::NiftiImageIO::New().GetPointer()};
  if (ends_with(file, ".nrrd") || ends_with(file, ".nhdr"))
    return {"nrrd", itk::NrrdImageIO::New().GetPointer()};
  if (ends_with(file, ".mha") || ends_with(file, ".mhd"))
    return {"metaimage", itk::MetaImageIO::New().GetPointer()};
  fail(path, "the file name's extension is not a supported label format; expected .nii, "
             ".nii.gz, .nrrd, .nhdr, .seg.nrrd, .mha or .mhd");
}

ComponentType component_type(const fs::path& path, itk::ImageIOBase& io) {
  using C = itk::IOComponentEnum;
  switch (io.GetComponentType()) {
    case C::UCHAR: return ComponentType::u8;
    case C::CHAR: return ComponentType::i8;
    case C::USHORT: return ComponentType::u16;
    case C::SHORT: return ComponentType::i16;
    case C::UINT: return ComponentType::u32;
    case C::INT: return ComponentType::i32;
    case C::ULONG: return sizeof(unsigned long) == 8 ? ComponentType::u64 : ComponentType::u32;
    case C::LONG: return sizeof(long) == 8 ? ComponentType::i64 : ComponentType::i32;
    case C::ULONGLONG: return ComponentType::u64;
    case C::LONGLONG: return ComponentType::i64;
    case C::FLOAT: return ComponentType::f32;
    case C::DOUBLE: return ComponentType::f64;
    default:
      fail(path, "voxel type " + itk::ImageIOBase::GetComponentTypeAsString(io.GetComponentType()) +
                     " is not supported; expected an integer or floating-point label volume");
  }
}

// Dimensions, spacing, origin and direction of the first three axes; further axes must have
// length 1 (a NIfTI's dim[4] = 1).
VolumeGeometry read_geometry(const fs::path& path, itk::ImageIOBase& io) {
  const unsigned ndim = io.GetNumberOfDimensions();
  if (ndim < 3)
    fail(path, fmt::format("the image has {} dimensions; expected a 3-D label volume", ndim));
  for (unsigned a = 3; a < ndim; ++a)
    if (io.GetDimensions(a) > 1)
      fail(path, fmt::format("dimension {} has {} samples; expected a 3-D label volume (3D "
                             "Slicer's layers are read from a NRRD's \"list\" axis)",
                             a + 1, io.GetDimensions(a)));
  VolumeGeometry g;
  for (unsigned a = 0; a < 3; ++a) {
    const auto n = static_cast<std::int64_t>(io.GetDimensions(a));
    if (n < 1) fail(path, fmt::format("axis {} has {} voxels; expected at least 1", a, n));
    g.dims[a] = n;
    g.spacing_mm[a] = io.GetSpacing(a);
    g.origin_mm[a] = io.GetOrigin(a);
    const std::vector<double> column = io.GetDirection(a);
    for (unsigned r = 0; r < 3; ++r) g.direction(r, a) = r < column.size() ? column[r] : 0.0;
    if (!std::isfinite(g.spacing_mm[a]) || g.spacing_mm[a] <= 0)
      fail(path, fmt::format("the voxel spacing along axis {} is {} mm; expected a positive "
                             "spacing", a, g.spacing_mm[a]));
  }
  if (!g.origin_mm.allFinite() || !g.direction.allFinite())
    fail(path, "the origin or direction holds non-finite values; expected a valid geometry");
  const double error =
      (g.direction.transpose() * g.direction - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  // Why 1e-3: float storage and rounded header text leave ~1e-7; a real shear is far larger.
  if (error > 1e-3)
    fail(path, fmt::format("the image axes are not perpendicular (|D^T D - I| = {:.3g}); "
                           "expected an orthogonal voxel grid without shear", error));
  // Snap to the nearest orthonormal matrix so that to_index() inverts to_lps() exactly.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(g.direction, Eigen::ComputeFullU | Eigen::ComputeFullV);
  g.direction = svd.matrixU() * svd.matrixV().transpose();
  return g;
}

// Only Slicer's segment keys are kept: nothing else of the header reaches coxa.
std::map<std::string, std::string> segment_keys(const itk::MetaDataDictionary& dictionary) {
  std::map<std::string, std::string> keys;
  for (const std::string& key : dictionary.GetKeys()) {
    if (key.rfind("Segment", 0) != 0) continue;
    const bool wanted = ends_with(key, "_Name") || ends_with(key, "_ID") ||
                        ends_with(key, "_LabelValue") || ends_with(key, "_Layer");
    std::string value;
    if (wanted && itk::ExposeMetaData<std::string>(dictionary, key, value)) keys[key] = value;
  }
  return keys;
}

}  // namespace

RawLabelFile read_label_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) fail(path, "does not exist or is not a file");
  Format format = format_for(path);
  itk::ImageIOBase& io = *format.io;
  RawLabelFile raw;
  raw.format = format.name;
  try {
    io.SetFileName(path.string());
    if (!io.CanReadFile(path.string().c_str()))
      fail(path, fmt::format("is not a readable {} file", format.name));
    io.ReadImageInformation();
    raw.geometry = read_geometry(path, io);
    raw.type = component_type(path, io);
    const auto components = static_cast<std::int64_t>(io.GetNumberOfComponents());
    if (components < 1 || components > kMaxLayers)
      fail(path, fmt::format("each voxel has {} components (layers); expected 1 to {}",
                             components, kMaxLayers));
    raw.components = static_cast<int>(components);
    const std::int64_t voxels = raw.geometry.voxel_count();
    const auto& d = raw.geometry.dims;
    if (voxels > kMaxVoxels)
      fail(path, fmt::format("the header claims {} x {} x {} voxels; expected at most 2^31 (a "
                             "corrupt header?)", d[0], d[1], d[2]));
    const std::int64_t bytes =
        voxels * components * static_cast<std::int64_t>(bytes_of(raw.type));
    if (bytes > kMaxBytes || static_cast<std::int64_t>(io.GetImageSizeInBytes()) != bytes)
      fail(path, fmt::format("the voxels take {} bytes ({} x {} x {} voxels, {} layers of {}); "
                             "expected at most 4 GiB", bytes, d[0], d[1], d[2], components,
                             name_of(raw.type)));
    raw.segment_keys = segment_keys(io.GetMetaDataDictionary());
    raw.bytes.resize(static_cast<std::size_t>(bytes));
    // Why: ImageIOBase::Read reads the IO region only (ImageFileReader would set it); NIfTI
    // and MetaImage read nothing without one.
    itk::ImageIORegion region(io.GetNumberOfDimensions());
    for (unsigned a = 0; a < io.GetNumberOfDimensions(); ++a) {
      region.SetIndex(a, 0);
      region.SetSize(a, io.GetDimensions(a));
    }
    io.SetIORegion(region);
    io.Read(raw.bytes.data());
  } catch (const itk::ExceptionObject& e) {
    fail(path, std::string("cannot be read: ") + e.GetDescription());
  }
  return raw;
}

}  // namespace coxa::labelfile
