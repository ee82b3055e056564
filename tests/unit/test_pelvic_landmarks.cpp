// The anterior pelvic plane's landmarks found on a CT: a synthetic pelvis under known tilts and
// rotations, with distractor bone in front of the plane (a forearm and a hand on the abdomen,
// contrast in the bowel, a calcified vessel, ribs joined to the spine and so to the pelvis) and
// a couch behind, also through `coxa prepare`; the fallbacks on one-hip and cut-off volumes;
// the real full-pelvis CT when it is there, whole and cropped to what a hip CT shows.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <iostream>
#include <random>

#include "coxa/anterior_pelvic_plane.hpp"
#include "coxa/ct_io.hpp"
#include "coxa/find_pelvic_landmarks.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"
#include "coxa/phantom.hpp"
#include "coxa/units.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

// ---- a synthetic pelvis CT ----
//
// The pelvis is built in its own frame: LPS-aligned when square to the scanner, origin midway
// between the hip centres, the anterior pelvic plane at y = 0 (anterior is -y). Both ASIS and
// both pubic tubercles are bone balls whose fronts touch that plane; everything else of the
// pelvis (acetabula around the femoral heads, rods for the ilia, rami and symphysis, sacrum,
// spine, ribs) lies behind it, except the ribs' front ends, which stand 30 mm forward of it but
// 200 mm above the hips. The pelvis and what lies on it are then turned by `turn` about the
// origin, which sits at `origin_lps` in the scanner; the couch stays square to the scanner.

constexpr double kAsisX = 120, kAsisZ = 85, kPubicX = 22, kPubicZ = -15, kBall = 8;
constexpr double kHipX = 90, kHipY = 45, kHeadRadius = 24;

struct Shape {
  std::function<double(const Eigen::Vector3d&)> distance_mm;  // signed, < 0 inside
  Eigen::Vector3d lo, hi;                                     // bounding box, pelvis frame
  double hu;
};

Shape ball(const Eigen::Vector3d& c, double r, double hu) {
  return {[=](const Eigen::Vector3d& p) { return (p - c).norm() - r; },
          c - Eigen::Vector3d::Constant(r), c + Eigen::Vector3d::Constant(r), hu};
}

Shape rod(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r, double hu) {
  return {[=](const Eigen::Vector3d& p) {
            const Eigen::Vector3d ab = b - a;
            const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
            return (p - (a + t * ab)).norm() - r;
          },
          a.cwiseMin(b) - Eigen::Vector3d::Constant(r), a.cwiseMax(b) + Eigen::Vector3d::Constant(r), hu};
}

Shape ellipsoid(const Eigen::Vector3d& c, const Eigen::Vector3d& semi, double hu) {
  return {[=](const Eigen::Vector3d& p) {
            return ((p - c).cwiseQuotient(semi).norm() - 1.0) * semi.minCoeff();
          },
          c - semi, c + semi, hu};
}

// The acetabulum: a spherical shell around the hip centre, open toward `opening`.
Shape socket(const Eigen::Vector3d& c, const Eigen::Vector3d& opening, double hu) {
  const Eigen::Vector3d a = opening.normalized();
  return {[=](const Eigen::Vector3d& p) {
            const Eigen::Vector3d d = p - c;
            const double r = d.norm();
            const double shell = std::max(27.0 - r, r - 38.0);
            return d.dot(a) > 0 ? std::max(shell, d.dot(a)) : shell;
          },
          c - Eigen::Vector3d::Constant(38), c + Eigen::Vector3d::Constant(38), hu};
}

// A femoral head with its cortex, and the neck and shaft below it.
std::vector<Shape> femur(double side /* -1 right, +1 left */) {
  const Eigen::Vector3d c(side * kHipX, kHipY, 0);
  const Eigen::Vector3d neck_end = c + 45.0 * Eigen::Vector3d(side, 0, -1).normalized();
  return {ball(c, kHeadRadius, 1000), ball(c, kHeadRadius - 1.5, 350),
          rod(c, neck_end, 13, 700), rod(neck_end, neck_end + Eigen::Vector3d(0, 0, -190), 14, 900)};
}

std::vector<Shape> pelvis_and_distractors() {
  std::vector<Shape> s;
  for (double side : {-1.0, 1.0}) {
    const Eigen::Vector3d hip(side * kHipX, kHipY, 0);
    const Eigen::Vector3d asis(side * kAsisX, kBall, kAsisZ), pubic(side * kPubicX, kBall, kPubicZ);
    s.push_back(ball(asis, kBall, 800));
    s.push_back(ball(pubic, kBall, 800));
    s.push_back(socket(hip, Eigen::Vector3d(side, -0.5, -0.6), 750));
    s.push_back(rod(hip + Eigen::Vector3d(0, 0, 33), asis + Eigen::Vector3d(0, 4, 0), 5, 700));  // ilium
    s.push_back(rod(asis + Eigen::Vector3d(0, 4, 0), Eigen::Vector3d(side * 75, 110, 125), 5, 700));
    s.push_back(rod(Eigen::Vector3d(side * 75, 110, 125), Eigen::Vector3d(side * 30, 110, 80), 6, 700));
    s.push_back(rod(hip + Eigen::Vector3d(-side * 30, -5, -12), pubic + Eigen::Vector3d(0, 4, 0), 5, 700));
    s.push_back(rod(hip + Eigen::Vector3d(-side * 10, 20, -28), Eigen::Vector3d(side * 55, 75, -75), 6, 700));
    // A rib, joined to the spine; its front end is 30 mm forward of the plane, 200 mm up.
    s.push_back(rod(Eigen::Vector3d(side * 15, 110, 265), Eigen::Vector3d(side * 120, 70, 240), 5, 650));
    s.push_back(rod(Eigen::Vector3d(side * 120, 70, 240), Eigen::Vector3d(side * 105, -30, 205), 5, 650));
    for (Shape& f : femur(side)) s.push_back(std::move(f));
  }
  s.push_back(rod(Eigen::Vector3d(-kPubicX, kBall + 5, kPubicZ), Eigen::Vector3d(kPubicX, kBall + 5, kPubicZ), 5, 700));
  s.push_back(ellipsoid({0, 110, 75}, {45, 18, 50}, 500));     // sacrum
  s.push_back(rod({0, 112, 115}, {0, 112, 300}, 18, 450));     // lumbar spine
  // In front of the plane, on no pelvic bone: a forearm and a hand on the abdomen, contrast
  // in a bowel loop, a calcified vessel.
  s.push_back(ellipsoid({45, -42, 60}, {60, 12, 12}, 900));
  s.push_back(ellipsoid({-12, -32, -35}, {15, 8, 22}, 900));
  s.push_back(ball({-65, -12, 60}, 20, 280));
  s.push_back(ball({-38, -6, 8}, 2.5, 900));
  return s;
}

struct SyntheticPelvis {
  HuVolume ct;
  Eigen::Matrix3d turn;
  Eigen::Vector3d origin_lps;
  Eigen::Vector3d to_lps(const Eigen::Vector3d& p) const { return origin_lps + turn * p; }
  Eigen::Vector3d normal() const { return turn * Eigen::Vector3d(0, -1, 0); }
  // Where the balls' fronts touch the plane.
  PelvicLandmarks truth() const {
    PelvicLandmarks l;
    l.asis_right_mm = to_lps({-kAsisX, 0, kAsisZ});
    l.asis_left_mm = to_lps({kAsisX, 0, kAsisZ});
    l.pubic_right_mm = to_lps({-kPubicX, 0, kPubicZ});
    l.pubic_left_mm = to_lps({kPubicX, 0, kPubicZ});
    return l;
  }
};

// A 1.2 x 1.2 x 2.5 mm CT of the pelvis turned by `turn`: soft tissue in an elliptic body, air
// around it, bone shapes with partial-volume edges, a couch, noise.
SyntheticPelvis make_synthetic_pelvis(const Eigen::Matrix3d& turn) {
  SyntheticPelvis out;
  out.turn = turn;
  out.origin_lps = Eigen::Vector3d(12, 30, 180);
  VolumeGeometry& g = out.ct.geometry;
  g.spacing_mm = {1.2, 1.2, 2.5};
  g.origin_mm = out.origin_lps + Eigen::Vector3d(-195, -110, -150);
  g.dims = {326, 242, 190};
  out.ct.data.assign(static_cast<std::size_t>(g.voxel_count()), -1000);
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const Eigen::Vector3d p = g.to_lps(Eigen::Vector3d(i, j, k)) - out.origin_lps;
        const double body = std::hypot(p.x() / 175.0, (p.y() - 40) / 125.0);
        if (body < 1) out.ct.at(i, j, k) = 40;
        if (p.y() > 175 && p.y() < 180) out.ct.at(i, j, k) = 350;  // the couch
      }
  const double edge_mm = 0.5 * (g.spacing_mm.x() + g.spacing_mm.z());
  const Eigen::Matrix3d back = turn.transpose();
  for (const Shape& s : pelvis_and_distractors()) {
    // The shape's box in the scanner: its corners turned, then the index box around them.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1) ? s.hi.x() : s.lo.x(), (c & 2) ? s.hi.y() : s.lo.y(),
                                   (c & 4) ? s.hi.z() : s.lo.z());
      const Eigen::Vector3d ijk = g.to_index(out.to_lps(corner));
      lo = lo.cwiseMin(ijk);
      hi = hi.cwiseMax(ijk);
    }
    for (std::int64_t k = std::max<std::int64_t>(0, std::floor(lo.z()) - 1);
         k <= std::min<std::int64_t>(g.dims[2] - 1, std::ceil(hi.z()) + 1); ++k)
      for (std::int64_t j = std::max<std::int64_t>(0, std::floor(lo.y()) - 1);
           j <= std::min<std::int64_t>(g.dims[1] - 1, std::ceil(hi.y()) + 1); ++j)
        for (std::int64_t i = std::max<std::int64_t>(0, std::floor(lo.x()) - 1);
             i <= std::min<std::int64_t>(g.dims[0] - 1, std::ceil(hi.x()) + 1); ++i) {
          const Eigen::Vector3d p = back * (g.to_lps(Eigen::Vector3d(i, j, k)) - out.origin_lps);
          // Partial volume: the share of the voxel inside, from the signed distance.
          const double inside = std::clamp(0.5 - s.distance_mm(p) / edge_mm, 0.0, 1.0);
          if (inside <= 0) continue;
          std::int16_t& v = out.ct.at(i, j, k);
          const double mixed = 40 + inside * (s.hu - 40);
          if (mixed > v) v = static_cast<std::int16_t>(std::lround(mixed));
        }
  }
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 15.0);
  for (auto& v : out.ct.data) v = static_cast<std::int16_t>(std::lround(v + noise(rng)));
  return out;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return rad_to_deg(std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)));
}

Eigen::Matrix3d turn_deg(double tilt, double rotation, double obliquity) {
  return (Eigen::AngleAxisd(deg_to_rad(rotation), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(deg_to_rad(obliquity), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(deg_to_rad(tilt), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

void expect_found(double tilt, double rotation, double obliquity) {
  SCOPED_TRACE(testing::Message() << "tilt " << tilt << ", rotation " << rotation
                                  << ", obliquity " << obliquity);
  const SyntheticPelvis pelvis = make_synthetic_pelvis(turn_deg(tilt, rotation, obliquity));
  const PelvicLandmarkSearch s = find_pelvic_landmarks(pelvis.ct);
  ASSERT_TRUE(s.landmarks.has_value()) << s.reason;
  EXPECT_TRUE(s.reason.empty());
  const PelvicLandmarks& found = *s.landmarks;
  const PelvicLandmarks truth = pelvis.truth();
  const double normal_error_deg = angle_deg(app_anterior_normal(found), pelvis.normal());
  EXPECT_LT(normal_error_deg, 1.0);
  std::cout << "[ synthetic ] tilt " << tilt << ", rotation " << rotation << ", obliquity "
            << obliquity << ": normal off by " << normal_error_deg << " deg, "
            << s.iterations << " iterations\n";
  EXPECT_LT((found.asis_right_mm - truth.asis_right_mm).norm(), 3.0);
  EXPECT_LT((found.asis_left_mm - truth.asis_left_mm).norm(), 3.0);
  EXPECT_LT((found.pubic_right_mm - truth.pubic_right_mm).norm(), 3.0);
  EXPECT_LT((found.pubic_left_mm - truth.pubic_left_mm).norm(), 3.0);
  EXPECT_NEAR(inter_asis_distance_mm(found), 2 * kAsisX, 2.0);
  if (obliquity == 0) {
    const AppOrientation o = app_orientation(found);
    EXPECT_NEAR(o.tilt_deg, tilt, 1.0);
    EXPECT_NEAR(o.rotation_deg, rotation, 1.0);
  }
  ASSERT_TRUE(s.head_right_mm && s.head_left_mm);
  EXPECT_LT((*s.head_right_mm - pelvis.to_lps({-kHipX, kHipY, 0})).norm(), 5.0);
  EXPECT_LT((*s.head_left_mm - pelvis.to_lps({kHipX, kHipY, 0})).norm(), 5.0);
}

TEST(PelvicLandmarks, SquarePelvisGivesTheCoronalPlane) { expect_found(0, 0, 0); }

TEST(PelvicLandmarks, TiltedAndTurnedPelvisGivesItsPlane) {
  expect_found(12, 6, 0);    // tilted forward, turned to the left
  expect_found(-9, -5, 4);   // tilted back, turned to the right, oblique
}

TEST(PelvicLandmarks, HipFrameTakesTheFoundPlaneAsItsCoronalPlane) {
  const SyntheticPelvis pelvis = make_synthetic_pelvis(turn_deg(10, -4, 0));
  const PelvicLandmarkSearch s = find_pelvic_landmarks(pelvis.ct);
  ASSERT_TRUE(s.landmarks.has_value()) << s.reason;
  const Eigen::Vector3d head = *s.head_right_mm;
  const Eigen::Matrix3d axes =
      hip_frame_from_anterior_pelvic_plane(head, Side::right, *s.landmarks).topLeftCorner<3, 3>();
  // The pelvis's own axes: lateral (right), anterior, superior.
  EXPECT_LT(angle_deg(axes.col(0), pelvis.turn * Eigen::Vector3d(-1, 0, 0)), 1.0);
  EXPECT_LT(angle_deg(axes.col(1), pelvis.normal()), 1.0);
  EXPECT_LT(angle_deg(axes.col(2), pelvis.turn * Eigen::Vector3d(0, 0, 1)), 1.0);
}

TEST(PelvicLandmarks, PrepareOnAWholePelvisBuildsTheFrameOnItsPlane) {
  // `coxa prepare` end to end: segmentation, landmark search, the model and its --json.
  const SyntheticPelvis pelvis = make_synthetic_pelvis(turn_deg(10, -4, 0));
  const auto dir = test::scratch_dir("app-synthetic-prepare");
  write_nifti(pelvis.ct, dir / "ct.nii.gz");
  const auto model = dir / "model.h5";
  ASSERT_EQ(test::run_coxa("prepare " + (dir / "ct.nii.gz").string() + " --side right --out " +
                               model.string() + " --json",
                           (dir / "stdout.txt").string()),
            0);
  std::ifstream in(dir / "stdout.txt");
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"frame_source\": \"anterior_pelvic_plane\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"asis_right_mm\": ["), std::string::npos) << json;
  EXPECT_NE(json.find("\"tilt_deg\": 10."), std::string::npos) << json;
  EXPECT_NE(json.find("\"frame_fallback_reason\": null"), std::string::npos) << json;
  const h5::File f = h5::File::open_read(model);
  const JointModel m = read_model(f);
  EXPECT_EQ(m.frame_source, "anterior_pelvic_plane");
  ASSERT_TRUE(m.pelvic_landmarks.has_value());
  EXPECT_LT((m.pelvic_landmarks->asis_left_mm - pelvis.truth().asis_left_mm).norm(), 3.0);
  const Eigen::Matrix3d axes = m.hip_to_patient.topLeftCorner<3, 3>();
  EXPECT_LT(angle_deg(axes.col(1), pelvis.normal()), 1.0);
  EXPECT_LT(angle_deg(axes.col(2), pelvis.turn * Eigen::Vector3d::UnitZ()), 1.0);
}

// ---- fallbacks ----

TEST(PelvicLandmarks, OneHipPhantomHasNoLandmarksAndSaysWhy) {
  const PelvicLandmarkSearch s = find_pelvic_landmarks(make_phantom(PhantomSpec{}));
  EXPECT_FALSE(s.landmarks.has_value());
  EXPECT_NE(s.reason.find("field of view is 120 mm wide"), std::string::npos) << s.reason;
}

TEST(PelvicLandmarks, WideOneHipPhantomHasNoSecondHead) {
  // Wide enough for both ASIS, but holding one hip.
  PhantomSpec spec;
  spec.nx = spec.ny = 280;
  spec.nz = 140;
  const PelvicLandmarkSearch s = find_pelvic_landmarks(make_phantom(spec));
  EXPECT_FALSE(s.landmarks.has_value());
  EXPECT_NE(s.reason.find("no two femoral heads"), std::string::npos) << s.reason;
}

TEST(PelvicLandmarks, PelvisCutBelowTheHipsHasNoPubicLandmarks) {
  // The synthetic pelvis with everything below the hip centres cut away by the field of view.
  SyntheticPelvis pelvis = make_synthetic_pelvis(Eigen::Matrix3d::Identity());
  HuVolume& ct = pelvis.ct;
  const std::int64_t k0 = static_cast<std::int64_t>(
      std::ceil(ct.geometry.to_index(pelvis.origin_lps + Eigen::Vector3d(0, 0, 5)).z()));
  HuVolume cut;
  cut.geometry = ct.geometry;
  cut.geometry.dims[2] = ct.geometry.dims[2] - k0;
  cut.geometry.origin_mm = ct.geometry.to_lps(Eigen::Vector3d(0, 0, static_cast<double>(k0)));
  cut.data.assign(ct.data.begin() + static_cast<std::ptrdiff_t>(ct.geometry.index(0, 0, k0)), ct.data.end());
  const PelvicLandmarkSearch s = find_pelvic_landmarks(cut);
  EXPECT_FALSE(s.landmarks.has_value());
  EXPECT_FALSE(s.reason.empty());
  std::cout << "[ cut ] " << s.reason << "\n";
}

// ---- the real full-pelvis CT ----

TEST(PelvicLandmarks, RealPelvisCtHasBothAsisAndPubicPoints) {
  COXA_REAL_DATA_OR_SKIP(dicom, "pelvic-reference-ct-002/dicom");
  const CtImage ct = read_ct(dicom);
  const PelvicLandmarkSearch s = find_pelvic_landmarks(ct.hu);
  ASSERT_TRUE(s.landmarks.has_value()) << s.reason;
  const PelvicLandmarks& l = *s.landmarks;
  const AppOrientation o = app_orientation(l);
  const double width = inter_asis_distance_mm(l);
  auto at = [](const Eigen::Vector3d& p) {
    return testing::Message() << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  };
  std::cout << "[ real CT ] ASIS right " << at(l.asis_right_mm) << " left " << at(l.asis_left_mm)
            << ", pubic right " << at(l.pubic_right_mm) << " left " << at(l.pubic_left_mm)
            << " LPS mm; inter-ASIS " << width << " mm, height " << app_height_mm(l)
            << " mm, tilt " << o.tilt_deg << " deg, rotation " << o.rotation_deg << " deg, "
            << s.iterations << " iterations\n";
  // An adult's pelvis, supine.
  EXPECT_GT(width, 190);
  EXPECT_LT(width, 290);
  EXPECT_LT(std::abs(o.tilt_deg), 20);
  EXPECT_LT(std::abs(o.rotation_deg), 15);
  // The spines lie lateral of and well above the hips, the pubic points between them and at
  // about the hips' level.
  ASSERT_TRUE(s.head_right_mm && s.head_left_mm);
  const double hip_z = 0.5 * (s.head_right_mm->z() + s.head_left_mm->z());
  EXPECT_LT(l.asis_right_mm.x(), s.head_right_mm->x());
  EXPECT_GT(l.asis_left_mm.x(), s.head_left_mm->x());
  for (const Eigen::Vector3d& asis : {l.asis_right_mm, l.asis_left_mm}) EXPECT_GT(asis.z(), hip_z + 40);
  for (const Eigen::Vector3d& pubic : {l.pubic_right_mm, l.pubic_left_mm}) {
    EXPECT_GT(pubic.x(), s.head_right_mm->x() + 40);
    EXPECT_LT(pubic.x(), s.head_left_mm->x() - 40);
    EXPECT_NEAR(pubic.z(), hip_z, 40);
    // In front of the hips.
    EXPECT_LT(pubic.y(), std::min(s.head_right_mm->y(), s.head_left_mm->y()) - 20);
  }
}

// The CT cut to the voxels between the LPS corners lo_mm and hi_mm (clipped to the volume).
HuVolume real_crop(const HuVolume& ct, const Eigen::Vector3d& lo_mm, const Eigen::Vector3d& hi_mm) {
  const VolumeGeometry& g = ct.geometry;
  std::array<std::int64_t, 3> lo{}, n{};
  const Eigen::Vector3d a = g.to_index(lo_mm), b = g.to_index(hi_mm);
  for (int ax = 0; ax < 3; ++ax) {
    const auto u = static_cast<std::size_t>(ax);
    lo[u] = std::clamp<std::int64_t>(std::lround(std::min(a[ax], b[ax])), 0, g.dims[u] - 1);
    const auto hi = std::clamp<std::int64_t>(std::lround(std::max(a[ax], b[ax])), 0, g.dims[u] - 1);
    n[u] = hi - lo[u] + 1;
  }
  HuVolume out;
  out.geometry = g;
  out.geometry.dims = n;
  out.geometry.origin_mm = g.to_lps(Eigen::Vector3d(static_cast<double>(lo[0]), static_cast<double>(lo[1]),
                                                    static_cast<double>(lo[2])));
  out.data.resize(static_cast<std::size_t>(out.geometry.voxel_count()));
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i) out.at(i, j, k) = ct.at(lo[0] + i, lo[1] + j, lo[2] + k);
  return out;
}

TEST(PelvicLandmarks, RealPelvisCtCutToAHipCtFallsBack) {
  COXA_REAL_DATA_OR_SKIP(dicom, "pelvic-reference-ct-002/dicom");
  const CtImage ct = read_ct(dicom);
  const PelvicLandmarkSearch whole = find_pelvic_landmarks(ct.hu);
  ASSERT_TRUE(whole.landmarks && whole.head_right_mm) << whole.reason;
  const Eigen::Vector3d right_hip = *whole.head_right_mm;
  const Eigen::Vector3d big = Eigen::Vector3d::Constant(1e4);
  // The right hip alone, as a hip CT shows it: 100 mm either side of the head centre.
  const PelvicLandmarkSearch one_hip = find_pelvic_landmarks(
      real_crop(ct.hu, right_hip - Eigen::Vector3d(100, 100, 100), right_hip + Eigen::Vector3d(100, 100, 100)));
  EXPECT_FALSE(one_hip.landmarks.has_value());
  EXPECT_NE(one_hip.reason.find("no two femoral heads"), std::string::npos) << one_hip.reason;
  // Both hips, but cut 40 mm above them: the ASIS are out of view.
  const PelvicLandmarkSearch low = find_pelvic_landmarks(
      real_crop(ct.hu, -big, Eigen::Vector3d(1e4, 1e4, right_hip.z() + 40)));
  EXPECT_FALSE(low.landmarks.has_value());
  EXPECT_NE(low.reason.find("ASIS"), std::string::npos) << low.reason;
  std::cout << "[ real CT, cut ] one hip: " << one_hip.reason << "; cut above the hips: " << low.reason
            << "\n";
}

}  // namespace
}  // namespace coxa
