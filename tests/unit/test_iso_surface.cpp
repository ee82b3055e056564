// The marching-tetrahedra iso-surface against analytic spheres: vertex radii, area and
// enclosed volume against the closed forms (converging under refinement), closedness and
// orientation, the label mask, the volume geometry, and the refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "coxa/error.hpp"
#include "coxa/iso_surface.hpp"
#include "coxa/mesh_measures.hpp"

namespace coxa {
namespace {

constexpr double pi = std::numbers::pi;

// A cube volume of n voxels a side at `spacing_mm`, holding the signed distance R - |x - c| (mm,
// positive inside) of a sphere about a centre that is deliberately off the voxel grid.
struct SphereVolume {
  FloatVolume field;
  Eigen::Vector3d center;
  double radius = 0;
};

SphereVolume sphere_volume(double radius_mm, double spacing_mm,
                           const Eigen::Matrix3d& direction = Eigen::Matrix3d::Identity()) {
  SphereVolume s;
  s.radius = radius_mm;
  const auto n = static_cast<std::int64_t>(std::ceil(2 * radius_mm / spacing_mm)) + 6;
  VolumeGeometry& g = s.field.geometry;
  g.dims = {n, n, n};
  g.spacing_mm = Eigen::Vector3d::Constant(spacing_mm);
  g.origin_mm = Eigen::Vector3d(-40.0, 12.5, 100.0);
  g.direction = direction;
  s.center = g.to_lps(Eigen::Vector3d::Constant(0.5 * static_cast<double>(n - 1)) +
                      Eigen::Vector3d(0.31, -0.17, 0.23));
  s.field.data.resize(static_cast<std::size_t>(g.voxel_count()));
  for (std::int64_t k = 0; k < n; ++k)
    for (std::int64_t j = 0; j < n; ++j)
      for (std::int64_t i = 0; i < n; ++i) {
        const Eigen::Vector3d p = g.to_lps(Eigen::Vector3d(double(i), double(j), double(k)));
        s.field.at(i, j, k) = static_cast<float>(radius_mm - (p - s.center).norm());
      }
  return s;
}

double max_radius_error_mm(const TriangleMesh& m, const Eigen::Vector3d& c, double r) {
  double worst = 0;
  for (const auto& v : m.vertices_mm) worst = std::max(worst, std::abs((v - c).norm() - r));
  return worst;
}

TEST(IsoSurface, SphereIsClosedOutwardAndWithinAVoxelTwentiethOfTheRadius) {
  const double spacing = 0.75, radius = 12.0;  // 16 voxels
  const SphereVolume s = sphere_volume(radius, spacing);
  const TriangleMesh m = extract_iso_surface(s.field, 0.0);
  ASSERT_GT(m.triangle_count(), 1000u);
  EXPECT_LT(max_radius_error_mm(m, s.center, radius), 0.05 * spacing);
  EXPECT_EQ(mesh_bad_edge_count(m), 0u);  // closed, consistently oriented
  const double v_true = 4.0 / 3.0 * pi * radius * radius * radius;
  const double v = mesh_enclosed_volume_mm3(m);
  EXPECT_GT(v, 0);  // outward
  EXPECT_NEAR(v, v_true, 0.01 * v_true);
  const double a_true = 4 * pi * radius * radius;
  EXPECT_NEAR(mesh_area_mm2(m), a_true, 0.01 * a_true);
}

TEST(IsoSurface, AreaAndVolumeErrorsShrinkUnderRefinement) {
  const double radius = 8.0;
  const double a_true = 4 * pi * radius * radius, v_true = 4.0 / 3.0 * pi * std::pow(radius, 3);
  double last_area_err = 1e9, last_vol_err = 1e9;
  for (double spacing : {1.6, 0.8, 0.4, 0.2}) {
    const SphereVolume s = sphere_volume(radius, spacing);
    const TriangleMesh m = extract_iso_surface(s.field, 0.0);
    const double area_err = std::abs(mesh_area_mm2(m) / a_true - 1);
    const double vol_err = std::abs(mesh_enclosed_volume_mm3(m) / v_true - 1);
    std::cout << "spacing " << spacing << " mm: " << m.triangle_count() << " triangles, area error "
              << 100 * area_err << " %, volume error " << 100 * vol_err << " %, max radius error "
              << max_radius_error_mm(m, s.center, radius) / spacing << " voxel\n";
    EXPECT_EQ(mesh_bad_edge_count(m), 0u) << spacing;
    EXPECT_LT(area_err, last_area_err) << spacing;
    EXPECT_LT(vol_err, last_vol_err) << spacing;
    last_area_err = area_err;
    last_vol_err = vol_err;
  }
  EXPECT_LT(last_area_err, 0.002);
  EXPECT_LT(last_vol_err, 0.002);
}

TEST(IsoSurface, FollowsTheVolumeGeometryAndStaysOutwardUnderAMirroringDirection) {
  // Oblique axes, one of them reversed (det -1): the mesh is still the sphere about the same
  // LPS centre, and still wound outward.
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Matrix3d direction = rot;
  direction.col(1) *= -1;
  const double spacing = 0.5, radius = 6.0;
  const SphereVolume s = sphere_volume(radius, spacing, direction);
  const TriangleMesh m = extract_iso_surface(s.field, 0.0);
  EXPECT_LT(max_radius_error_mm(m, s.center, radius), 0.05 * spacing);
  EXPECT_EQ(mesh_bad_edge_count(m), 0u);
  const double v_true = 4.0 / 3.0 * pi * std::pow(radius, 3);
  EXPECT_NEAR(mesh_enclosed_volume_mm3(m), v_true, 0.01 * v_true);
}

TEST(IsoSurface, TheMaskSeparatesTwoBodiesThatTouchInTheField) {
  // Two spheres of radius 5 mm whose centres are 9 mm apart: at iso 0 of the union's field
  // they overlap; the labels (split by the plane half way) give each its own closed surface,
  // closed on the cut plane, together enclosing the union's volume.
  const double spacing = 0.5, r = 5.0;
  FloatVolume f;
  const std::int64_t nx = 50, ny = 30, nz = 30;
  f.geometry.dims = {nx, ny, nz};
  f.geometry.spacing_mm = Eigen::Vector3d::Constant(spacing);
  const Eigen::Vector3d c1(7.1, 7.2, 7.3), c2(16.1, 7.2, 7.3);
  LabelVolume labels;
  labels.geometry = f.geometry;
  f.data.resize(nx * ny * nz);
  labels.data.resize(nx * ny * nz);
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        const Eigen::Vector3d p = f.geometry.to_lps(Eigen::Vector3d(double(i), double(j), double(k)));
        f.at(i, j, k) = static_cast<float>(std::max(r - (p - c1).norm(), r - (p - c2).norm()));
        labels.at(i, j, k) = p.x() < 11.6 ? 1 : 2;
      }
  const TriangleMesh whole = extract_iso_surface(f, 0.0);
  const TriangleMesh one = extract_iso_surface(f, 0.0, {&labels, 1});
  const TriangleMesh two = extract_iso_surface(f, 0.0, {&labels, 2});
  EXPECT_EQ(mesh_bad_edge_count(one), 0u);
  EXPECT_EQ(mesh_bad_edge_count(two), 0u);
  // Each stays on its side of the plane where the masked surfaces close (11.75 mm).
  for (const auto& v : one.vertices_mm) EXPECT_LT(v.x(), 11.75 + 1e-9);
  for (const auto& v : two.vertices_mm) EXPECT_GT(v.x(), 11.75 - 1e-9);
  // The union's exact volume: two balls less their lens (cap height h = r - d/2 each side).
  const double d = 9.0, h = r - d / 2;
  const double v_true = 2 * (4.0 / 3.0 * pi * r * r * r) - 2 * (pi * h * h * (3 * r - h) / 3);
  EXPECT_NEAR(mesh_enclosed_volume_mm3(whole), v_true, 0.01 * v_true);
  // The labels split the voxels at a plane between voxel centres (x = 11.5 and 12.0 mm), and the
  // masked surfaces close half way (11.75 mm): together they enclose the union within 1 %.
  EXPECT_NEAR(mesh_enclosed_volume_mm3(one) + mesh_enclosed_volume_mm3(two), v_true, 0.01 * v_true);
}

TEST(IsoSurface, ARegionTouchingTheBorderIsClosedAndAnEmptyOneGivesNoTriangles) {
  const SphereVolume s = sphere_volume(6.0, 1.0);
  FloatVolume all_in = s.field;
  for (float& v : all_in.data) v = 1.0f;  // every voxel inside: a box closed at the border
  const TriangleMesh box = extract_iso_surface(all_in, 0.0);
  EXPECT_EQ(mesh_bad_edge_count(box), 0u);
  // It closes half way to the first voxel outside: a cube of n voxels a side, less the slivers
  // that the tetrahedra's diagonal faces cut off along its 12 edges (well under 1 %).
  const double side = static_cast<double>(s.field.geometry.dims[0]);
  EXPECT_NEAR(mesh_enclosed_volume_mm3(box), side * side * side, 0.01 * side * side * side);
  EXPECT_LE(mesh_enclosed_volume_mm3(box), side * side * side * (1 + 1e-12));
  EXPECT_EQ(extract_iso_surface(s.field, 100.0).triangle_count(), 0u);
}

TEST(IsoSurface, RefusesAMaskOfOtherDimsAndANonFiniteIsoValue) {
  const SphereVolume s = sphere_volume(4.0, 1.0);
  LabelVolume wrong;
  wrong.geometry.dims = {3, 3, 3};
  wrong.data.resize(27);
  try {
    extract_iso_surface(s.field, 0.0, {&wrong, 1});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mask is 3 x 3 x 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(extract_iso_surface(s.field, std::nan("")), InputError);
}

}  // namespace
}  // namespace coxa
