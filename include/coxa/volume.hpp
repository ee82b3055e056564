// 3-D image volumes in DICOM patient coordinates (LPS, mm).
//
// Voxel (i, j, k) — i along a row (columns), j down the rows, k across slices — is stored at
// data[i + nx * (j + ny * k)]. Its centre lies at origin + direction * diag(spacing) * (i,j,k):
// the columns of `direction` are the LPS unit vectors of the i, j, k axes (DICOM's
// ImageOrientationPatient row/column cosines and the slice normal).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace coxa {

struct VolumeGeometry {
  std::array<std::int64_t, 3> dims{0, 0, 0};        // nx, ny, nz
  Eigen::Vector3d spacing_mm{1, 1, 1};              // along i, j, k
  Eigen::Vector3d origin_mm{0, 0, 0};               // LPS centre of voxel (0, 0, 0)
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();  // columns: i, j, k axes in LPS

  std::int64_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }
  std::int64_t index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + dims[0] * (j + dims[1] * k);
  }
  bool inside(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < dims[0] && j < dims[1] && k < dims[2];
  }
  // Continuous index (i, j, k) -> LPS mm, and back.
  Eigen::Vector3d to_lps(const Eigen::Vector3d& ijk) const {
    return origin_mm + direction * spacing_mm.cwiseProduct(ijk);
  }
  Eigen::Vector3d to_index(const Eigen::Vector3d& lps) const {
    return (direction.transpose() * (lps - origin_mm)).cwiseQuotient(spacing_mm);
  }
};

template <typename T>
struct Volume {
  VolumeGeometry geometry;
  std::vector<T> data;  // voxel_count() values

  T& at(std::int64_t i, std::int64_t j, std::int64_t k) { return data[static_cast<std::size_t>(geometry.index(i, j, k))]; }
  const T& at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return data[static_cast<std::size_t>(geometry.index(i, j, k))];
  }
};

// Hounsfield units after the rescale (slope, intercept) have been applied.
using HuVolume = Volume<std::int16_t>;
// Label volumes of the segmentation: 0 background, 1 pelvis, 2 femur (the analysed side).
using LabelVolume = Volume<std::uint8_t>;
enum Label : std::uint8_t { label_background = 0, label_pelvis = 1, label_femur = 2 };

}  // namespace coxa
