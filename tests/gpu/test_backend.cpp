// Backend selection: cpu always works; cuda either works (GPU present) or says clearly why not;
// auto falls back to the CPU. On machines without a GPU the GPU half is reported as skipped.
#include <gtest/gtest.h>

#include "coxa/backend.hpp"
#include "coxa/error.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

TEST(Backend, CpuBatchEqualsSingleSolves) {
  AnalyticHip hip;
  hip.rings = 12;
  const JointModel model = prepare_from_meshes(analytic_hip_input(hip), JointSurfaceConfig{});
  std::vector<MechanicsParams> params;
  for (double mass : {50.0, 60.0, 80.0, 120.0}) {
    Config c;
    c.load.body_mass_kg = mass;
    params.push_back(mechanics_params(c, model));
  }
  auto backend = make_backend("cpu", 2);
  EXPECT_EQ(backend->name(), "cpu");
  const auto batch = backend->solve_batch(model, params);
  ASSERT_EQ(batch.size(), params.size());
  for (std::size_t i = 0; i < params.size(); ++i) {
    const ContactResult single = solve_contact(model, params[i]);
    ASSERT_EQ(batch[i].status, SolveStatus::ok);
    EXPECT_EQ(batch[i].pressure_mpa, single.pressure_mpa);  // same code, bit for bit
  }
  // Linear in the load while the contact set is the same: 2x mass -> 2x peak.
  EXPECT_NEAR(batch[3].peak_pressure_mpa / batch[1].peak_pressure_mpa, 2.0, 0.05);
}

TEST(Backend, UnknownNameIsAConfigError) {
  EXPECT_THROW(make_backend("tpu"), ConfigError);
}

TEST(Backend, AutoFallsBackToCpuWithoutAGpu) {
  auto backend = make_backend("auto");
  if (cuda_backend_available()) EXPECT_EQ(backend->name(), "cuda");
  else EXPECT_EQ(backend->name(), "cpu");
}

TEST(Backend, CudaWithoutDeviceOrBuildSaysWhy) {
  if (cuda_backend_available()) GTEST_SKIP() << "a CUDA device is present; nothing to refuse";
  try {
    make_backend("cuda");
    FAIL() << "cuda backend created without CUDA";
  } catch (const BackendUnavailable& e) {
    const std::string what = e.what();
#ifdef COXA_WITH_CUDA
    EXPECT_NE(what.find("no CUDA device"), std::string::npos) << what;
#else
    EXPECT_NE(what.find("built without CUDA"), std::string::npos) << what;
#endif
    EXPECT_NE(what.find("--backend cpu"), std::string::npos) << what;
  }
  EXPECT_FALSE(cuda_backend_unavailable_reason().empty());
}

TEST(Backend, CudaDeviceIsNamedWhenPresent) {
  if (!cuda_backend_available())
    GTEST_SKIP() << "no CUDA device: " << cuda_backend_unavailable_reason();
  auto backend = make_backend("cuda");
  EXPECT_EQ(backend->name(), "cuda");
  EXPECT_FALSE(backend->device().empty());
}

}  // namespace
}  // namespace coxa
