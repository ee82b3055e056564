// Models from meshes (docs/physics.md, "Models from meshes"): the spring length of each mesh
// kind against the closed form of concentric spherical layers, the femoral head found on a
// whole-bone mesh, the anatomical frame checks, the spring-length summary, and the real
// Visible Human hip (optional data).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "coxa/config.hpp"
#include "coxa/contact_solver.hpp"
#include "coxa/error.hpp"
#include "coxa/geometry.hpp"
#include "coxa/mesh.hpp"
#include "coxa/prepare.hpp"
#include "coxa/spring_lengths.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

// A right hip in LPS with the head centre at the origin: the socket's pole leans from superior
// toward medial (+x in LPS for a right hip) by `tilt_deg`, so it opens laterally and inferiorly.
Eigen::Vector3d socket_pole(double tilt_deg = 50.0) {
  const double t = tilt_deg * M_PI / 180.0;
  return Eigen::Vector3d(std::sin(t), 0.0, std::cos(t));
}

// One shell of a cartilage layer: the cap of `radius` (its articular side or bone side).
TriangleMesh cap(double radius, double half_angle_deg, int rings, const Eigen::Vector3d& pole) {
  return make_spherical_cap(Eigen::Vector3d::Zero(), radius, pole, half_angle_deg, rings);
}

TriangleMesh joined(const TriangleMesh& a, const TriangleMesh& b) {
  TriangleMesh m = a;
  const auto offset = static_cast<std::int32_t>(a.vertex_count());
  m.vertices_mm.insert(m.vertices_mm.end(), b.vertices_mm.begin(), b.vertices_mm.end());
  for (auto t : b.triangles) m.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  return m;
}

// Concentric cartilage layers: the acetabular layer between radii acetabular_bone (outer) and
// acetabular_articular, the femoral layer between femoral_articular and femoral_bone (inner).
// Each layer is its two spherical sides (the rim band adds nothing the springs see).
MeshPrepareInput layers(double acetabular_bone, double acetabular_articular, double femoral_articular,
                        double femoral_bone, int rings) {
  MeshPrepareInput in;
  const Eigen::Vector3d pole = socket_pole();
  in.acetabulum = joined(cap(acetabular_articular, 80.0, rings, pole), cap(acetabular_bone, 80.0, rings, pole));
  in.femoral_head = joined(cap(femoral_articular, 120.0, 2 * rings, pole), cap(femoral_bone, 120.0, 2 * rings, pole));
  in.kind = MeshKind::cartilage;
  return in;
}

double median_of(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

double max_error(const std::vector<double>& v, double expected) {
  double e = 0;
  for (double x : v) e = std::max(e, std::abs(x - expected));
  return e;
}

// Spring length from the acetabular layer's bone side to the femoral layer's, and the
// articular gap between the layers: R_ab - R_fb and R_aa - R_fa along radial springs, up to the
// flat triangles' sagitta, which falls as the edge squared.
TEST(MeshPrepare, CartilageLayersGiveBoneToBoneLengthAndTheGap) {
  double previous_error = 1e9;  // rings 10, 20, 40: 1.2e-1, 3.1e-2, 7.8e-3 mm
  for (int rings : {10, 20, 40}) {
    const MeshPrepareInput in = layers(27.0, 25.6, 23.3, 21.5, rings);
    PrepareReport report;
    const JointModel model = prepare_from_meshes(in, JointSurfaceConfig{}, &report);
    const JointSurface& s = model.surface;
    ASSERT_GT(s.size(), 100u);
    ASSERT_EQ(s.initial_gap_mm.size(), s.size());
    EXPECT_EQ(model.mesh_kind, "cartilage");
    const double h_error = max_error(s.thickness_mm, 27.0 - 21.5);
    const double g_error = max_error(s.initial_gap_mm, 25.6 - 23.3);
    std::printf("rings %d: %zu springs, max |h - 5.5| %.2e mm, max |g - 2.3| %.2e mm\n", rings,
                s.size(), h_error, g_error);
    // Second order: the error falls by about 4 per halving of the edge (a sagitta).
    EXPECT_LT(h_error, 15.0 / (rings * rings));
    EXPECT_LT(g_error, 15.0 / (rings * rings));
    EXPECT_LT(h_error, previous_error / 3.0);
    previous_error = h_error;
    EXPECT_NEAR(report.acetabular_layer_median_mm, 1.4, 0.02);
    EXPECT_NEAR(report.femoral_layer_median_mm, 1.8, 0.02);
    EXPECT_NEAR(model.head_radius_mm, 23.3, 0.01);  // the femoral layer's articular side
    EXPECT_DOUBLE_EQ(report.overlap_area_pct, 0.0);
  }
}

TEST(MeshPrepare, OverlappingLayersGiveANegativeGapAndTheSameLength) {
  // The femoral articular side (26.0) lies outside the acetabular one (25.6): overlap 0.4 mm.
  const MeshPrepareInput in = layers(27.0, 25.6, 26.0, 21.5, 30);
  PrepareReport report;
  const JointModel model = prepare_from_meshes(in, JointSurfaceConfig{}, &report);
  ASSERT_GT(model.surface.size(), 100u);
  EXPECT_NEAR(median_of(model.surface.initial_gap_mm), -0.4, 0.02);
  EXPECT_NEAR(median_of(model.surface.thickness_mm), 5.5, 0.02);
  EXPECT_GT(report.overlap_area_pct, 99.0);
}

TEST(MeshPrepare, BoneSurfacesGiveTheBoneToBoneDistance) {
  // Subchondral bone: the socket at 25 mm, the head at 22 mm; h = 3 mm.
  MeshPrepareInput in;
  in.acetabulum = cap(25.0, 80.0, 30, socket_pole());
  in.femoral_head = make_spherical_cap(Eigen::Vector3d::Zero(), 22.0, socket_pole(), 150.0, 60);
  in.kind = MeshKind::bone;
  const JointModel model = prepare_from_meshes(in, JointSurfaceConfig{});
  EXPECT_TRUE(model.surface.initial_gap_mm.empty());
  EXPECT_EQ(model.mesh_kind, "bone");
  EXPECT_NEAR(median_of(model.surface.thickness_mm), 3.0, 0.02);
  EXPECT_NEAR(model.head_radius_mm, 22.0, 0.01);
}

TEST(MeshPrepare, BoneHeadIsFoundOnAWholeFemur) {
  // A femur: the head (radius 22, centre at the origin) plus a greater trochanter and a shaft
  // below and lateral of it (spheres of radius 14 and 12 that the fit must ignore).
  MeshPrepareInput in;
  in.acetabulum = cap(25.0, 80.0, 30, socket_pole());
  TriangleMesh femur = make_spherical_cap(Eigen::Vector3d::Zero(), 22.0, socket_pole(), 150.0, 60);
  femur = joined(femur, make_spherical_cap(Eigen::Vector3d(-45, 0, -30), 14.0, Eigen::Vector3d::UnitZ(), 170.0, 30));
  femur = joined(femur, make_spherical_cap(Eigen::Vector3d(-30, 0, -80), 12.0, Eigen::Vector3d::UnitZ(), 170.0, 30));
  in.femoral_head = femur;
  in.kind = MeshKind::bone;
  PrepareReport report;
  const JointModel model = prepare_from_meshes(in, JointSurfaceConfig{}, &report);
  EXPECT_NEAR(model.head_radius_mm, 22.0, 0.02);
  const Eigen::Vector3d head_lps = model.hip_to_patient.topRightCorner<3, 1>();
  EXPECT_LT(head_lps.norm(), 0.02);  // the head centre
  EXPECT_NEAR(median_of(model.surface.thickness_mm), 3.0, 0.02);
}

TEST(MeshPrepare, CartilageKindNeedsAFemoralMesh) {
  MeshPrepareInput in = layers(27.0, 25.6, 23.3, 21.5, 10);
  in.femoral_head.reset();
  in.head_sphere = HeadSphere{Eigen::Vector3d::Zero(), 23.3};
  EXPECT_THROW(prepare_from_meshes(in, JointSurfaceConfig{}), ConfigError);
}

// The opening axis of a cap is minus its pole; inclination and anteversion follow.
TEST(MeshPrepare, OpeningAxisIsTheCapsAxis) {
  const MeshPrepareInput in = layers(27.0, 25.6, 23.3, 21.5, 30);
  PrepareReport report;
  const JointModel model = prepare_from_meshes(in, JointSurfaceConfig{}, &report);
  ASSERT_TRUE(model.acetabular_opening.has_value());
  // Hip frame of a right hip: x lateral = -x LPS; the pole (sin 50, 0, cos 50) in LPS.
  const Eigen::Vector3d expected(std::sin(50 * M_PI / 180), 0.0, -std::cos(50 * M_PI / 180));
  EXPECT_LT((*model.acetabular_opening - expected).norm(), 0.01);
  EXPECT_NEAR(report.inclination_deg, 50.0, 0.5);
  EXPECT_NEAR(report.anteversion_deg, 0.0, 0.5);
}

std::string refusal(MeshPrepareInput in) {
  try {
    prepare_from_meshes(in, JointSurfaceConfig{});
  } catch (const InputError& e) {
    EXPECT_EQ(e.exit_code(), ExitCode::bad_input);
    return e.what();
  }
  return "";
}

void transform(MeshPrepareInput& in, const Eigen::Vector3d& scale) {
  for (auto* m : {&in.acetabulum, &*in.femoral_head})
    for (auto& v : m->vertices_mm) v = v.cwiseProduct(scale);
}

// A mirrored and an upside-down copy of a good hip are refused, each naming its axis.
void expect_mirror_and_flip_refused(const MeshPrepareInput& good) {
  EXPECT_EQ(refusal(good), "");
  MeshPrepareInput mirrored = good;
  transform(mirrored, {-1, 1, 1});
  EXPECT_NE(refusal(mirrored).find("opens medially"), std::string::npos) << refusal(mirrored);
  MeshPrepareInput flipped = good;
  transform(flipped, {1, 1, -1});
  EXPECT_NE(refusal(flipped).find("opens superiorly"), std::string::npos) << refusal(flipped);
}

TEST(MeshPrepare, WrongFramesAreRefusedWithTheAxisThatLooksWrong) {
  const MeshPrepareInput good = layers(27.0, 25.6, 23.3, 21.5, 20);
  expect_mirror_and_flip_refused(good);
  MeshPrepareInput other_side = good;
  other_side.side = Side::left;
  const std::string text = refusal(other_side);
  EXPECT_NE(text.find("--side left --mesh-frame lps"), std::string::npos) << text;
  MeshPrepareInput wrong_frame = good;
  wrong_frame.frame = MeshFrame::ras;  // LPS data said to be RAS: x and y reversed
  EXPECT_NE(refusal(wrong_frame).find("--mesh-frame"), std::string::npos);
}

TEST(MeshPrepare, SpringLengthSummaryCountsTheFloorByArea) {
  JointSurface s;
  // Four unit right triangles (area 0.5 each) with lengths 0.2, 0.4, 2, 3; floor 0.5.
  for (int i = 0; i < 4; ++i) {
    const auto b = static_cast<std::int32_t>(s.vertices_mm.size());
    s.vertices_mm.push_back({2.0 * i, 0, 0});
    s.vertices_mm.push_back({2.0 * i + 1, 0, 0});
    s.vertices_mm.push_back({2.0 * i, 1, 0});
    s.triangles.push_back({b, b + 1, b + 2});
    s.normal.push_back({0, 0, 1});
    s.area_mm2.push_back(0.5);
  }
  s.thickness_mm = {0.2, 3.0, 0.4, 2.0};
  const SpringLengthSummary r = summarize_spring_lengths(s, 0.5);
  EXPECT_EQ(r.springs_on_floor, 2u);
  EXPECT_DOUBLE_EQ(r.area_on_floor_pct, 50.0);
  EXPECT_DOUBLE_EQ(r.percentile_mm[2], 0.4);  // half the area at or below 0.4 mm
  EXPECT_DOUBLE_EQ(r.percentile_mm[4], 3.0);
  ASSERT_TRUE(r.warning.has_value());
  EXPECT_NE(r.warning->find("50.0 %"), std::string::npos);
  s.thickness_mm = {1.0, 3.0, 0.6, 2.0};
  EXPECT_FALSE(summarize_spring_lengths(s, 0.5).warning.has_value());
}

// ---- the Visible Human Female's right hip (optional real data) -----------------------------

MeshPrepareInput vhf(const std::filesystem::path& dir) {
  MeshPrepareInput in;
  in.acetabulum = read_mesh(dir / "VHF_Right_Cartilage_PelvisAcetabulum_smooth.stl");
  in.femoral_head = read_mesh(dir / "VHF_Right_Cartilage_FemurHead_smooth.stl");
  in.frame = MeshFrame::ras;
  in.kind = MeshKind::cartilage;
  return in;
}

TEST(MeshPrepare, RealHipCartilageLayersGiveBoneToBoneLengthAndAPlausiblePressure) {
  COXA_REAL_DATA_OR_SKIP(dir, "visible-human-female-right-hip");
  PrepareReport report;
  const JointModel model = prepare_from_meshes(vhf(dir), JointSurfaceConfig{}, &report);
  const SpringLengthSummary lengths = summarize_spring_lengths(model.surface, 0.5);
  std::printf("VHF right: %zu springs, h p5/p50/p95 %.2f/%.2f/%.2f mm, acetabular %.2f + gap %.2f + "
              "femoral %.2f mm, inclination %.1f, anteversion %.1f deg\n",
              model.surface.size(), lengths.percentile_mm[0], lengths.percentile_mm[2],
              lengths.percentile_mm[4], report.acetabular_layer_median_mm, report.gap_median_mm,
              report.femoral_layer_median_mm, report.inclination_deg, report.anteversion_deg);
  // The provenance's sphere fits: acetabular bone side 27.1 mm, femoral bone side 21.5 mm.
  EXPECT_NEAR(lengths.percentile_mm[2], 27.1 - 21.5, 0.5);
  EXPECT_EQ(lengths.springs_on_floor, 0u);
  // The layers sum to the length, spring by spring.
  EXPECT_NEAR(report.acetabular_layer_median_mm + report.gap_median_mm + report.femoral_layer_median_mm,
              lengths.percentile_mm[2], 0.3);
  Config config;
  const ContactResult r = solve_contact(model, mechanics_params(config, model));
  ASSERT_EQ(r.status, SolveStatus::ok);
  std::printf("VHF right, seed load: peak %.2f MPa, mean %.2f MPa, contact %.0f mm^2\n",
              r.peak_pressure_mpa, r.mean_pressure_mpa, r.contact_area_mm2);
  EXPECT_GT(r.peak_pressure_mpa, 2.0);
  EXPECT_LT(r.peak_pressure_mpa, 10.0);
  EXPECT_GT(r.contact_area_mm2, 1000.0);
  EXPECT_LT(r.contact_area_mm2, 2500.0);
}

TEST(MeshPrepare, RealHipMirroredOrFlippedIsRefused) {
  COXA_REAL_DATA_OR_SKIP(dir, "visible-human-female-right-hip");
  const MeshPrepareInput good = vhf(dir);
  expect_mirror_and_flip_refused(good);
  MeshPrepareInput as_lps = good;
  as_lps.frame = MeshFrame::lps;
  EXPECT_NE(refusal(as_lps).find("--mesh-frame ras"), std::string::npos) << refusal(as_lps);
}

}  // namespace
}  // namespace coxa
