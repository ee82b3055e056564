// The limits every CT reader checks from the header, before any voxel is allocated: the one
// home of the image bounds (docs/limits.md, "Part C"). A header beyond them is refused with
// InputError (exit 3) naming the quantity, its value and the allowed range.
#pragma once

#include <cstdint>

namespace coxa::imaging {

// Voxel spacing per axis. Why 0.05 mm: below clinical micro-CT of a whole hip (0.1 mm would
// already be 30 GB for a pelvis); why 10 mm: a thicker slice cannot show a femoral head
// (~45 mm across) with the few voxels the segmentation needs. Spacings of 1e-6 mm or 1e4 mm
// only come from a unit error or a corrupt header.
constexpr double kMinSpacingMm = 0.05;
constexpr double kMaxSpacingMm = 10.0;

// Voxels along one axis. Why 16384: a CT slice is 512 or 1024 pixels square (2048 at most),
// a whole-body series at 0.5 mm has ~4000 slices; DICOM's 65535 x 65535 is a corrupt header.
constexpr std::int64_t kMaxDimension = 16384;

// Voxels in all. Why 2^31: 4 GiB of int16 HU, 16 times a large hip CT (512^2 x 2000 slices
// is 2^29), and the segmentation's label and distance volumes come on top of it.
constexpr std::int64_t kMaxVoxels = std::int64_t{1} << 31;

}  // namespace coxa::imaging
