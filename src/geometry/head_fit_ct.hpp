// The femoral head sphere from a segmented CT, robust to the neck and the fovea.
#pragma once
#include "coxa/geometry.hpp"
#include "coxa/volume.hpp"
#include "geometry/ct_probe.hpp"

namespace coxa::geometry {

// RANSAC on the femur's boundary voxels near its top (inliers within ~1 voxel of a sphere of
// 12-40 mm radius), then a trimmed least-squares fit to sub-voxel edge points found along
// rays from that centre. Throws InputError if no head-sized sphere is found.
SphereFit fit_femoral_head(const LabelVolume& labels, const CtProbe& probe,
                           std::size_t* surface_points = nullptr);

}  // namespace coxa::geometry
