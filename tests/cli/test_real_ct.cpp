// The real clinical CT (pelvic-reference-ct-002: TCIA's Pelvic-Reference-Data, a radiotherapy
// planning CT of an adult male pelvis, 512 x 512 x 163 at 1 x 1 x 3 mm, couch and contrast in
// view; docs/real-data.md) through the whole path a user takes: both hips prepared by coxa's
// own segmentation, analysed and swept. Skipped, saying so, when the data is absent
// (COXA_DATA_DIR). The expectations are anatomical (an adult hip without known disease), not
// this scan's numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "io/hdf5_file.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The number after "key": in a --json summary (the first occurrence).
double json_number(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return std::nan("");
  return std::stod(json.substr(at + key.size() + 4));
}

struct Hip {
  double radius_mm, lce_deg, ace_deg, x, y, z;
};

Hip prepare_hip(const fs::path& ct, const fs::path& dir, const std::string& side) {
  const fs::path model = dir / (side + ".h5"), json = dir / (side + ".json");
  EXPECT_EQ(test::run_coxa("prepare " + ct.string() + " --side " + side + " --out " +
                               model.string() + " --json",
                           json.string()),
            0)
      << read_text(json);
  const std::string text = read_text(json);
  Hip h{json_number(text, "head_radius_mm"), json_number(text, "lce_deg"),
        json_number(text, "ace_deg"), 0, 0, 0};
  const auto c = text.find("\"head_center_patient_mm\": [");
  if (c != std::string::npos)
    std::sscanf(text.c_str() + c + 27, "%lf, %lf, %lf", &h.x, &h.y, &h.z);
  EXPECT_NE(text.find("\"split_method\": \"graph_cut\""), std::string::npos)
      << "pelvis and femur are joined across the joint space on this scan";
  EXPECT_NE(text.find("\"warnings\": []"), std::string::npos) << text;
  return h;
}

TEST(RealCt, BothHipsPrepareAnalyseAndSweep) {
  COXA_REAL_DATA_OR_SKIP(ct, "pelvic-reference-ct-002/dicom");
  const auto dir = test::scratch_dir("real-ct");
  const Hip right = prepare_hip(ct, dir, "right"), left = prepare_hip(ct, dir, "left");
  // One person's two femoral heads: adult size and about equal.
  for (const Hip& h : {right, left}) {
    EXPECT_GE(h.radius_mm, 19.0);
    EXPECT_LE(h.radius_mm, 30.0);
    EXPECT_GE(h.lce_deg, 15.0);
    EXPECT_LE(h.lce_deg, 50.0);
    // coxa's ACE is the centre-edge angle in the sagittal plane through the head centre, which
    // runs higher than Lequesne's false-profile angle (docs/physics.md): 15-70 degrees.
    EXPECT_GE(h.ace_deg, 15.0);
    EXPECT_LE(h.ace_deg, 70.0);
  }
  EXPECT_NEAR(right.radius_mm, left.radius_mm, 1.5);
  const double apart = std::hypot(right.x - left.x, right.y - left.y, right.z - left.z);
  EXPECT_GE(apart, 150.0);
  EXPECT_LE(apart, 220.0);
  EXPECT_LT(right.x, left.x) << "the right hip lies at -x in LPS";

  for (const std::string side : {"right", "left"}) {
    const fs::path model = dir / (side + ".h5"), json = dir / (side + "-analyze.json");
    ASSERT_EQ(test::run_coxa("analyze " + model.string() + " --out " +
                                 (dir / (side + "-result.h5")).string() + " --json",
                             json.string()),
              0)
        << read_text(json);
    const std::string text = read_text(json);
    EXPECT_NE(text.find("\"status\": \"ok\""), std::string::npos) << text;
    const double peak = json_number(text, "peak_pressure_mpa");
    EXPECT_GE(peak, 1.0) << side;
    EXPECT_LE(peak, 12.0) << side;
  }
  const fs::path sweep_json = dir / "sweep.json";
  ASSERT_EQ(test::run_coxa("sweep " + (dir / "right.h5").string() +
                               " --anterior -10:30:5 --lateral -10:30:5 --out " +
                               (dir / "sweep.h5").string() + " --json",
                           sweep_json.string()),
            0)
      << read_text(sweep_json);
  const std::string sweep = read_text(sweep_json);
  EXPECT_NE(sweep.find("\"optimum\": {\"anterior_deg\""), std::string::npos) << sweep;
  EXPECT_EQ(json_number(sweep, "failed_poses"), 0.0);
}

}  // namespace
}  // namespace coxa
