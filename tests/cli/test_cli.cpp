// The coxa executable: documented exit codes, and no output file after a refusal.
#include <gtest/gtest.h>

#include <fstream>

#include "io/hdf5_file.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

namespace fs = std::filesystem;

fs::path write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// A valid hemisphere STL and its prepare command line.
struct Fixture {
  fs::path dir, stl;
};
Fixture hemisphere_fixture(const std::string& name) {
  Fixture f;
  f.dir = test::scratch_dir(name);
  f.stl = f.dir / "hemisphere.stl";
  write_stl(make_spherical_cap(Eigen::Vector3d::Zero(), 25, Eigen::Vector3d::UnitZ(), 90, 12),
            f.stl);
  return f;
}

std::string prepare_args(const fs::path& mesh, const fs::path& out) {
  return "prepare --acetabulum " + mesh.string() + " --head-sphere 0,0,0,21 --mesh-kind bone --out " + out.string();
}

// The demo runs the seed's study and prints what the seed reports.
TEST(Cli, DemoRunsTheSeedStudyAndWritesItsFiles) {
  const auto dir = test::scratch_dir("demo");
  const auto log = dir / "stdout.txt";
  ASSERT_EQ(test::run_coxa("demo --threads 2 --out " + dir.string(), log.string()), 0);
  EXPECT_TRUE(fs::exists(dir / "model.h5"));
  EXPECT_TRUE(fs::exists(dir / "result.h5"));
  EXPECT_TRUE(fs::exists(dir / "sweep.h5"));
  const h5::File f = h5::File::open_read(dir / "result.h5");
  const double pre = f.read_scalar_f64("/analysis/peak_pressure_mpa");
  EXPECT_GT(pre, 0.5);
  EXPECT_EQ(f.read_i32("/analysis/status").data.at(0), 0);
  EXPECT_TRUE(f.attr_string("/", "config_toml").has_value());
  // The sweep's baseline is the pre-operative analysis; the optimum lowers the peak.
  const h5::File s = h5::File::open_read(dir / "sweep.h5");
  EXPECT_NEAR(*s.attr_double("/sweep/baseline", "peak_pressure_mpa"), pre, 1e-12 * pre);
  EXPECT_LT(*s.attr_double("/sweep/optimum", "peak_pressure_mpa"), 0.75 * pre);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* line : {"pre-operative", "optimal rotation", "post-op peak", "low-pressure zone",
                           "LCE", "before", "after"})
    EXPECT_NE(text.find(line), std::string::npos) << line << " in\n" << text;
}

TEST(Cli, BadMeshFilesExitThreeAndWriteNothing) {
  const auto dir = test::scratch_dir("bad-mesh");
  std::vector<fs::path> bad;
  bad.push_back(write_text(dir / "empty.stl", ""));
  // A binary STL header promising 100 triangles followed by 50 bytes.
  std::string truncated(80, ' ');
  const std::uint32_t count = 100;
  truncated.append(reinterpret_cast<const char*>(&count), 4);
  truncated.append(50, '\0');
  bad.push_back(write_text(dir / "truncated.stl", truncated));
  bad.push_back(write_text(dir / "nan.stl",
                           "solid x\nfacet normal 0 0 1\nouter loop\nvertex nan 0 0\nvertex 1 0 0\n"
                           "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n"));
  bad.push_back(write_text(dir / "degenerate.stl",
                           "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                           "vertex 2 0 0\nendloop\nendfacet\nendsolid x\n"));
  bad.push_back(write_text(dir / "garbage.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n"));
  for (const auto& mesh : bad) {
    const auto out = dir / (mesh.stem().string() + ".h5");
    EXPECT_EQ(test::run_coxa(prepare_args(mesh, out)), 3) << mesh;
    EXPECT_FALSE(fs::exists(out)) << mesh;
    for (const auto& entry : fs::directory_iterator(dir))
      EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

TEST(Cli, MeshThatMissesTheHeadExitsThree) {
  const Fixture f = hemisphere_fixture("miss");
  const auto out = f.dir / "model.h5";
  // The head far away from the socket: no triangle has the head within max_gap_mm.
  EXPECT_EQ(test::run_coxa("prepare --acetabulum " + f.stl.string() +
                           " --head-sphere 200,0,0,21 --mesh-kind bone --out " + out.string()),
            3);
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, BadConfigExitsTwoAndWritesNothing) {
  const Fixture f = hemisphere_fixture("bad-config");
  const auto model = f.dir / "model.h5";
  ASSERT_EQ(test::run_coxa(prepare_args(f.stl, model)), 0);
  const std::vector<std::string> bad_sets = {
      "material.poisson_ratio=0.5", "material.thickness=0", "material.thickness=-2",
      "material.youngs_modulus_mpa=nan", "material.no_such_key=1", "springs.model=magic"};
  for (const auto& set : bad_sets) {
    const auto out = f.dir / "result.h5";
    const auto log = f.dir / "log.txt";
    EXPECT_EQ(test::run_coxa("analyze " + model.string() + " --out " + out.string() + " --set " +
                                 set,
                             log.string()),
              2)
        << set;
    EXPECT_FALSE(fs::exists(out)) << set;
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string key = set.substr(0, set.find('='));
    EXPECT_NE(text.find(key.substr(key.find('.') + 1)), std::string::npos) << text;
  }
  const auto config = write_text(f.dir / "broken.toml", "[material\nyoungs_modulus_mpa = 3\n");
  EXPECT_EQ(test::run_coxa("analyze " + model.string() + " --out " + (f.dir / "r.h5").string() +
                           " --config " + config.string()),
            2);
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(test::run_coxa("no-such-command"), 2);
  EXPECT_EQ(test::run_coxa("prepare --head-sphere 0,0,0,21"), 2);  // missing --acetabulum/--out
  const Fixture f = hemisphere_fixture("usage");
  EXPECT_EQ(test::run_coxa("prepare --acetabulum " + f.stl.string() +
                           " --head-sphere 0,0,21 --mesh-kind bone --out " + (f.dir / "m.h5").string()),
            2);
  EXPECT_EQ(test::run_coxa("--help"), 0);
}

TEST(Cli, PoseWithoutAnswerExitsFour) {
  const Fixture f = hemisphere_fixture("no-answer");
  const auto model = f.dir / "model.h5";
  ASSERT_EQ(test::run_coxa(prepare_args(f.stl, model)), 0);
  // Normal springs on a sphere with rotations free: a zero-stiffness mode.
  const auto out = f.dir / "result.h5";
  EXPECT_EQ(test::run_coxa("analyze " + model.string() + " --out " + out.string() +
                           " --set springs.model=normal"),
            4);
  // The result file records why.
  const h5::File file = h5::File::open_read(out);
  EXPECT_EQ(file.read_i32("/analysis/status").data.at(0), 2);
  // Pulling the joint apart: no contact.
  EXPECT_EQ(test::run_coxa("analyze " + model.string() + " --out " + out.string() +
                           " --set load.preset=custom --set load.multiple_of_body_weight=1"
                           " --set 'load.direction=[0,0,1]'"),
            4);
}

TEST(Cli, BadModelFileExitsThree) {
  const auto dir = test::scratch_dir("bad-model");
  const auto fake = write_text(dir / "model.h5", "not an hdf5 file");
  EXPECT_EQ(test::run_coxa("analyze " + fake.string() + " --out " + (dir / "r.h5").string()), 3);
  EXPECT_FALSE(fs::exists(dir / "r.h5"));
}

}  // namespace
}  // namespace coxa
