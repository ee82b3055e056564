// The hip frame on the anterior pelvic plane: its axes for a pelvis square to the scanner and a
// turned one, the plane's orientation and plausibility checks, the coverage angles turning with
// the frame on a phantom hip, and what model.h5 and `coxa prepare --json` record of it.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <iterator>

#include "coxa/anterior_pelvic_plane.hpp"
#include "coxa/ct_prepare.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"
#include "coxa/phantom.hpp"
#include "coxa/prepare.hpp"
#include "coxa/segmentation.hpp"
#include "coxa/units.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

Eigen::Matrix3d rotation_x_deg(double deg) {
  return Eigen::AngleAxisd(deg_to_rad(deg), Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d rotation_y_deg(double deg) {
  return Eigen::AngleAxisd(deg_to_rad(deg), Eigen::Vector3d::UnitY()).toRotationMatrix();
}
Eigen::Matrix3d rotation_z_deg(double deg) {
  return Eigen::AngleAxisd(deg_to_rad(deg), Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// An adult's landmarks in a pelvis square to the scanner (the plane is y = const, LPS),
// turned by `turn` about `centre`.
PelvicLandmarks landmarks(const Eigen::Matrix3d& turn = Eigen::Matrix3d::Identity(),
                          const Eigen::Vector3d& centre = Eigen::Vector3d::Zero()) {
  auto place = [&](double x, double z) { return Eigen::Vector3d(centre + turn * Eigen::Vector3d(x, -40, z)); };
  PelvicLandmarks l;
  l.asis_right_mm = place(-120, 85);
  l.asis_left_mm = place(120, 85);
  l.pubic_right_mm = place(-22, -15);
  l.pubic_left_mm = place(22, -15);
  return l;
}

TEST(AppFrame, SquarePelvisGivesThePatientAxesFrame) {
  const Eigen::Vector3d head(-90, 30, 120);
  for (Side side : {Side::right, Side::left}) {
    const Eigen::Matrix4d app = hip_frame_from_anterior_pelvic_plane(head, side, landmarks());
    const Eigen::Matrix4d patient = hip_frame_from_patient_axes(head, side);
    EXPECT_LT((app - patient).norm(), 1e-12) << to_string(side);
  }
}

TEST(AppFrame, TurnedPelvisTurnsTheFrameWithIt) {
  const Eigen::Matrix3d turn = rotation_z_deg(7) * rotation_y_deg(-4) * rotation_x_deg(12);
  const Eigen::Vector3d head(80, 25, 110);
  for (Side side : {Side::right, Side::left}) {
    const Eigen::Matrix4d app = hip_frame_from_anterior_pelvic_plane(head, side, landmarks(turn));
    const Eigen::Matrix3d axes = app.topLeftCorner<3, 3>();
    // The pelvis's own frame turned with it: the patient-axes frame times the turn.
    const Eigen::Matrix3d expected = turn * hip_frame_from_patient_axes(head, side).topLeftCorner<3, 3>();
    EXPECT_LT((axes - expected).norm(), 1e-12) << to_string(side);
    EXPECT_NEAR(axes.determinant(), side == Side::right ? 1.0 : -1.0, 1e-12);
    EXPECT_LT((app.block<3, 1>(0, 3) - head).norm(), 1e-12);  // origin stays at the head
    EXPECT_GT(axes(2, 2), 0.9);                                // z superior
  }
}

TEST(AppFrame, OrientationFollowsItsSignConventions) {
  // Anterior tilt: the ASIS forward of the pubis, the normal tipped inferiorly.
  AppOrientation o = app_orientation(landmarks(rotation_x_deg(10)));
  EXPECT_NEAR(o.tilt_deg, 10, 1e-9);
  EXPECT_NEAR(o.rotation_deg, 0, 1e-9);
  const PelvicLandmarks tilted = landmarks(rotation_x_deg(10));
  EXPECT_LT(tilted.asis_right_mm.y(), tilted.pubic_right_mm.y());  // ASIS more anterior (-y)
  // Turned to the left: the right ASIS forward.
  const PelvicLandmarks turned = landmarks(rotation_z_deg(6) * rotation_x_deg(-5));
  o = app_orientation(turned);
  // The normal (0, -cos 5, sin 5) turned 6 deg about z; the tilt is read in the scanner's
  // sagittal plane, so the turn shortens its -y component.
  const double c5 = std::cos(deg_to_rad(5)), s5 = std::sin(deg_to_rad(5)), c6 = std::cos(deg_to_rad(6));
  EXPECT_NEAR(o.tilt_deg, -rad_to_deg(std::atan2(s5, c5 * c6)), 1e-9);
  EXPECT_NEAR(o.rotation_deg, 6, 1e-9);
  EXPECT_LT(turned.asis_right_mm.y(), turned.asis_left_mm.y());
  EXPECT_NEAR(o.angle_deg, rad_to_deg(std::acos(std::cos(deg_to_rad(6)) * std::cos(deg_to_rad(5)))), 1e-9);
  EXPECT_NEAR(inter_asis_distance_mm(turned), 240, 1e-9);
  EXPECT_NEAR(app_height_mm(turned), 100, 1e-9);
}

TEST(AppFrame, ImplausibleLandmarksAreRejectedWithTheFailedCheck) {
  EXPECT_FALSE(implausible_pelvic_landmarks(landmarks()).has_value());
  EXPECT_FALSE(implausible_pelvic_landmarks(landmarks(rotation_x_deg(25))).has_value());
  PelvicLandmarks narrow = landmarks();
  narrow.asis_right_mm.x() = -40;  // a child's pelvis or a wrong point
  narrow.asis_left_mm.x() = 40;
  auto why = implausible_pelvic_landmarks(narrow);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("80 mm apart"), std::string::npos) << *why;
  PelvicLandmarks off_centre = landmarks();
  off_centre.pubic_right_mm.x() = off_centre.pubic_left_mm.x() = -100;
  why = implausible_pelvic_landmarks(off_centre);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("of the way from the right ASIS"), std::string::npos) << *why;
  why = implausible_pelvic_landmarks(landmarks(rotation_x_deg(50)));
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("coronal plane"), std::string::npos) << *why;
  PelvicLandmarks flat = landmarks();
  flat.pubic_right_mm.z() = flat.pubic_left_mm.z() = 60;
  why = implausible_pelvic_landmarks(flat);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("from the line through both ASIS"), std::string::npos) << *why;
}

// ---- the coverage angles in the frame: a phantom hip measured in a turned APP frame ----

struct PhantomHip {
  HuVolume ct;
  LabelVolume labels;
  PhantomTruth truth;
};

const PhantomHip& phantom_hip() {
  static const PhantomHip hip = [] {
    PhantomHip h;
    PhantomSpec spec;
    spec.lce_deg = 25;
    h.ct = make_phantom(spec, &h.truth);
    h.labels = segment_hip(h.ct, SegmentationOptions{});
    return h;
  }();
  return hip;
}

// What the landmark search would report for a pelvis turned by `turn` around this head.
PelvicLandmarkSearch search_turned(const Eigen::Matrix3d& turn, const Eigen::Vector3d& head) {
  PelvicLandmarkSearch s;
  const Eigen::Vector3d midway = head + turn * Eigen::Vector3d(90, 0, 0);  // right head at -90
  s.landmarks = landmarks(turn, midway);
  s.head_right_mm = head;
  s.head_left_mm = midway + turn * Eigen::Vector3d(90, 0, 0);
  return s;
}

TEST(AppFrame, CoverageAnglesTurnWithTheFrame) {
  const PhantomHip& hip = phantom_hip();
  const Eigen::Vector3d head = hip.truth.head_center_lps;
  const JointModel square = prepare_from_ct(hip.ct, hip.labels, Side::right, JointSurfaceConfig{});
  ASSERT_EQ(square.frame_source, "patient_axes");

  // Tilted 10 deg forward (about the left-right axis): the frame's superior axis leans 10 deg
  // anterior, so the anterior rim, in the sagittal plane, lies 10 deg nearer to it.
  const PelvicLandmarkSearch tilted = search_turned(rotation_x_deg(10), head);
  const JointModel t = prepare_from_ct(hip.ct, hip.labels, Side::right, JointSurfaceConfig{},
                                       nullptr, &tilted);
  ASSERT_EQ(t.frame_source, "anterior_pelvic_plane") << t.frame_fallback_reason;
  EXPECT_NEAR(t.coverage->ace_deg, square.coverage->ace_deg - 10, 1.0);

  // Oblique 8 deg (about the anterior axis, the left ASIS lower): the frame's superior axis
  // leans 8 deg medial for this right hip, so the lateral rim lies 8 deg further from it.
  const PelvicLandmarkSearch oblique = search_turned(rotation_y_deg(8), head);
  const JointModel o = prepare_from_ct(hip.ct, hip.labels, Side::right, JointSurfaceConfig{},
                                       nullptr, &oblique);
  ASSERT_EQ(o.frame_source, "anterior_pelvic_plane") << o.frame_fallback_reason;
  EXPECT_NEAR(o.coverage->lce_deg, square.coverage->lce_deg + 8, 1.0);
  // (Each turn moves the other angle too, by a few degrees: the anteverted rim is not a circle
  // in a plane through the head's axes.) The joint itself is the same in any frame.
  EXPECT_NEAR(o.head_radius_mm, square.head_radius_mm, 1e-9);
  EXPECT_LT((o.hip_to_patient.block<3, 1>(0, 3) - square.hip_to_patient.block<3, 1>(0, 3)).norm(),
            1e-9);
}

// The volume turned by `turn` about `centre`, sampled trilinear (HU) or nearest (labels);
// outside, air and background.
template <typename T>
Volume<T> turned(const Volume<T>& v, const Eigen::Matrix3d& turn, const Eigen::Vector3d& centre,
                 bool nearest) {
  Volume<T> out;
  out.geometry = v.geometry;
  out.data.resize(v.data.size());
  const VolumeGeometry& g = v.geometry;
  const double outside = nearest ? 0.0 : -1000.0;
  const Eigen::Matrix3d back = turn.transpose();
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const Eigen::Vector3d from =
            g.to_index(centre + back * (g.to_lps(Eigen::Vector3d(i, j, k)) - centre));
        auto value_at = [&](const Eigen::Vector3d& ijk) {
          const auto a = static_cast<std::int64_t>(ijk.x()), b = static_cast<std::int64_t>(ijk.y()),
                     c = static_cast<std::int64_t>(ijk.z());
          return g.inside(a, b, c) ? static_cast<double>(v.at(a, b, c)) : outside;
        };
        double value = 0;
        if (nearest) {
          value = value_at(from.array().round());
        } else {
          const Eigen::Vector3d f = from.array().floor();
          for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3d corner = f + Eigen::Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1);
            value += (Eigen::Vector3d::Ones() - (from - corner).cwiseAbs()).prod() * value_at(corner);
          }
        }
        out.at(i, j, k) = static_cast<T>(std::lround(value));
      }
  return out;
}

TEST(AppFrame, TurnedPhantomMeasuredInItsPlaneMatchesTheSquareOne) {
  // The phantom hip turned in the scanner, as a patient may lie tilted, turned and oblique: in
  // the patient axes its coverage angles change; in the frame of its own (turned) anterior
  // pelvic plane they are those of the square phantom. The phantom's construction labels are
  // turned with it, so the segmentation's own variation stays out of the comparison.
  PhantomSpec spec;
  spec.lce_deg = 25;
  PhantomTruth truth;
  const HuVolume ct0 = make_phantom(spec, &truth);
  const LabelVolume labels0 = make_phantom_labels(spec);
  const Eigen::Vector3d head = truth.head_center_lps;
  const JointModel square = prepare_from_ct(ct0, labels0, Side::right, JointSurfaceConfig{});
  const Eigen::Matrix3d turn = rotation_z_deg(5) * rotation_y_deg(-6) * rotation_x_deg(12);
  const HuVolume ct = turned(ct0, turn, head, false);
  const LabelVolume labels = turned(labels0, turn, head, true);
  const JointModel scanner = prepare_from_ct(ct, labels, Side::right, JointSurfaceConfig{});
  const PelvicLandmarkSearch own = search_turned(turn, head);
  const JointModel app = prepare_from_ct(ct, labels, Side::right, JointSurfaceConfig{}, nullptr, &own);
  ASSERT_EQ(app.frame_source, "anterior_pelvic_plane") << app.frame_fallback_reason;
  const Coverage &a = *app.coverage, &q = *square.coverage, &p = *scanner.coverage;
  EXPECT_NEAR(a.lce_deg, q.lce_deg, 1.0);
  EXPECT_NEAR(a.ace_deg, q.ace_deg, 1.0);
  EXPECT_NEAR(a.head_coverage_pct, q.head_coverage_pct, 1.0);
  // (Not the acetabular index: its medial end, fixed at 45 deg medial, lies at the edge of the
  // phantom's fossa and moves a few degrees with any resampling of the volume.)
  // Measured in the scanner's axes, the turn shows.
  EXPECT_GT(std::abs(p.ace_deg - q.ace_deg), 5.0);
  EXPECT_GT(std::abs(p.lce_deg - q.lce_deg), 3.0);
}

TEST(AppFrame, LandmarksAnchoredOnAnotherHeadAreNotUsed) {
  const PhantomHip& hip = phantom_hip();
  PelvicLandmarkSearch s = search_turned(Eigen::Matrix3d::Identity(), hip.truth.head_center_lps);
  s.head_right_mm = hip.truth.head_center_lps + Eigen::Vector3d(0, 0, 30);
  const JointModel m =
      prepare_from_ct(hip.ct, hip.labels, Side::right, JointSurfaceConfig{}, nullptr, &s);
  EXPECT_EQ(m.frame_source, "patient_axes");
  EXPECT_FALSE(m.pelvic_landmarks.has_value());
  EXPECT_NE(m.frame_fallback_reason.find("30 mm from the head fitted"), std::string::npos)
      << m.frame_fallback_reason;
}

TEST(AppFrame, ModelFileRecordsTheLandmarksOrWhyNot) {
  const PhantomHip& hip = phantom_hip();
  const auto dir = test::scratch_dir("app-model-file");
  const PelvicLandmarkSearch found =
      search_turned(rotation_x_deg(-6), hip.truth.head_center_lps);
  PelvicLandmarkSearch missing;
  missing.reason = "the field of view is 120 mm wide across the patient";
  for (const PelvicLandmarkSearch* s : std::vector<const PelvicLandmarkSearch*>{&found, &missing}) {
    const JointModel m =
        prepare_from_ct(hip.ct, hip.labels, Side::right, JointSurfaceConfig{}, nullptr, s);
    const auto path = dir / (s->landmarks ? "found.h5" : "missing.h5");
    {
      h5::File f = h5::File::create(path);
      write_model(f, m);
    }
    const h5::File f = h5::File::open_read(path);
    const JointModel back = read_model(f);
    EXPECT_EQ(back.frame_source, m.frame_source);
    EXPECT_EQ(back.frame_fallback_reason, m.frame_fallback_reason);
    EXPECT_LT((back.hip_to_patient - m.hip_to_patient).norm(), 1e-12);
    if (s->landmarks) {
      EXPECT_EQ(back.frame_source, "anterior_pelvic_plane");
      ASSERT_TRUE(back.pelvic_landmarks.has_value());
      EXPECT_LT((back.pelvic_landmarks->asis_left_mm - s->landmarks->asis_left_mm).norm(), 1e-12);
      EXPECT_LT((back.pelvic_landmarks->pubic_right_mm - s->landmarks->pubic_right_mm).norm(), 1e-12);
      EXPECT_TRUE(f.exists("/model/pelvic_landmarks/asis_right_mm"));
      EXPECT_FALSE(f.attr_string("/model", "frame_fallback_reason").has_value());
    } else {
      EXPECT_EQ(back.frame_source, "patient_axes");
      EXPECT_FALSE(back.pelvic_landmarks.has_value());
      EXPECT_EQ(back.frame_fallback_reason, missing.reason);
      EXPECT_FALSE(f.exists("/model/pelvic_landmarks"));
    }
  }
}

std::string file_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(AppFrame, PrepareOnThePhantomFallsBackToPatientAxesAndSaysWhy) {
  const auto dir = test::scratch_dir("app-cli-phantom");
  ASSERT_EQ(test::run_coxa("phantom --lce 20 --format nifti --out " + (dir / "ct.nii.gz").string()), 0);
  const auto model = dir / "model.h5";
  ASSERT_EQ(test::run_coxa("prepare " + (dir / "ct.nii.gz").string() + " --out " + model.string() +
                               " --json",
                           (dir / "stdout.txt").string()),
            0);
  const std::string json = file_text(dir / "stdout.txt");
  EXPECT_NE(json.find("\"frame_source\": \"patient_axes\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"pelvic_landmarks\": null"), std::string::npos) << json;
  EXPECT_NE(json.find("\"frame_fallback_reason\": \"the field of view is"), std::string::npos) << json;
  const h5::File f = h5::File::open_read(model);
  const auto reason = f.attr_string("/model", "frame_fallback_reason");
  ASSERT_TRUE(reason.has_value());
  EXPECT_NE(reason->find("anterior superior iliac spines"), std::string::npos) << *reason;
  EXPECT_EQ(f.attr_string("/model", "frame_source"), std::optional<std::string>("patient_axes"));
}

}  // namespace
}  // namespace coxa
