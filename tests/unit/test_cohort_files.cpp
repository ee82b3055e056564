// The cohort's files without running patients: manifest parsing and its refusals, the CSV
// dialect, result records that survive a round trip, the summary in CSV and HDF5.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>

#include "cohort/csv.hpp"
#include "cohort/manifest.hpp"
#include "cohort/patient_folder.hpp"
#include "cohort/patient_result.hpp"
#include "cohort/summary_file.hpp"
#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

namespace fs = std::filesystem;
using namespace coxa::cohort;

fs::path scratch(const std::string& name) {
  return test::scratch_dir("cohort-files-" + name + "-" + std::to_string(::getpid()));
}

fs::path write_manifest(const fs::path& dir, const std::string& text) {
  const auto path = dir / "manifest.csv";
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string refusal(const fs::path& manifest) {
  try {
    read_manifest(manifest);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(CohortCsv, QuotedFieldsRoundTrip) {
  const std::vector<std::string> fields = {"a", "b,c", "say \"hi\"", "", " edge "};
  EXPECT_EQ(split_csv_record(csv_record(fields), "t"), fields);
  EXPECT_EQ(split_csv_record(" x , y ,z", "t"), (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_THROW(split_csv_record("a,\"b", "t"), ConfigError);
}

TEST(CohortManifest, ReadsRowsOverridesAndRelativePaths) {
  const auto dir = scratch("read");
  const auto path = write_manifest(
      dir,
      "patient_id,ct,side,body_mass_kg,sweep.anterior_deg,springs.model\r\n"
      "P01,cts/p01.nii.gz,right,60,\"[0,10,10]\",\n"
      "\n"
      "P-02,/abs/p02,left,82.5,,normal\n");
  const Manifest m = read_manifest(path);
  ASSERT_EQ(m.rows.size(), 2u);
  EXPECT_EQ(m.rows[0].patient_id, "P01");
  EXPECT_EQ(m.rows[0].ct, dir / "cts/p01.nii.gz");
  EXPECT_EQ(m.rows[0].overrides, (std::vector<std::string>{"sweep.anterior_deg=[0,10,10]"}));
  EXPECT_EQ(m.rows[1].ct, fs::path("/abs/p02"));
  EXPECT_EQ(m.rows[1].side, "left");
  EXPECT_EQ(m.rows[1].body_mass_kg, "82.5");
  EXPECT_EQ(m.rows[1].overrides, (std::vector<std::string>{"springs.model=normal"}));
  EXPECT_EQ(m.rows[1].index, 1u);
  EXPECT_EQ(m.rows[1].line, 4u);
}

TEST(CohortManifest, RefusalsNameTheColumnOrTheRow) {
  const auto dir = scratch("refuse");
  EXPECT_NE(refusal(write_manifest(dir, "patient_id,ct,side\nP1,a,right\n")).find("body_mass_kg"),
            std::string::npos);
  EXPECT_NE(refusal(write_manifest(dir, "patient_id,ct,side,body_mass_kg,colour\nP1,a,right,60,red\n"))
                .find("colour"),
            std::string::npos);
  const std::string dup =
      refusal(write_manifest(dir, "patient_id,ct,side,body_mass_kg\nP1,a,right,60\nP1,b,left,70\n"));
  EXPECT_NE(dup.find("line 3"), std::string::npos) << dup;
  EXPECT_NE(dup.find("line 2"), std::string::npos) << dup;
  for (const char* id : {"../x", "a/b", "..", "", ".hidden", "a b", "cohort_summary.csv", "P1.tmp-1-2"}) {
    const std::string why = refusal(write_manifest(
        dir, std::string("patient_id,ct,side,body_mass_kg\nP0,a,right,60\n\"") + id + "\",a,right,60\n"));
    EXPECT_NE(why.find("line 3"), std::string::npos) << id << ": " << why;
  }
  EXPECT_NE(refusal(write_manifest(dir, "patient_id,ct,side,body_mass_kg\nP1,a,right\n")).find("fields"),
            std::string::npos);
  EXPECT_NE(refusal(write_manifest(dir, "patient_id,ct,side,body_mass_kg\n")).find("no patient"),
            std::string::npos);
  EXPECT_NE(refusal(dir / "absent.csv").find("cannot read"), std::string::npos);
}

PatientResult sample_result(const std::string& id, bool ok) {
  PatientResult r = empty_result(id);
  r.ok = ok;
  r.side = "left";
  r.body_mass_kg = 72.5;
  if (ok) {
    r.lce_deg_before = 10.123456789012345;
    r.lce_deg_after = 1.0 / 3.0;
    r.baseline_peak_mpa = 3.25;
    r.optimal_peak_mpa = 2.5e-3;
    r.poses = 9;
    r.backend = "cpu";
    r.prepare_seconds = 1.5;
  } else {
    r.error = "prepare: bad, \"quoted\" reason";
    r.error_code = 3;
  }
  r.inputs_key = fingerprint(id);
  return r;
}

TEST(CohortResult, RecordsRoundTripExactly) {
  for (bool ok : {true, false}) {
    const PatientResult r = sample_result("P1", ok);
    const PatientResult back = decode_result(result_columns(true), encode_result(r, true));
    EXPECT_EQ(encode_result(back, true), encode_result(r, true));
    if (ok) {
      EXPECT_EQ(back.lce_deg_before, r.lce_deg_before);  // bit for bit
      EXPECT_EQ(back.lce_deg_after, r.lce_deg_after);
    } else {
      EXPECT_TRUE(std::isnan(back.lce_deg_before));
    }
    EXPECT_EQ(back.ok, ok);
    EXPECT_EQ(back.error, r.error);
    EXPECT_TRUE(std::isnan(back.ace_deg_before));
  }
  EXPECT_TRUE(is_timing_column("sweep_seconds"));
  EXPECT_FALSE(is_timing_column("lce_deg_before"));
  EXPECT_NE(fingerprint("a"), fingerprint("b"));
}

TEST(CohortSummary, CsvAndHdf5HoldEveryRowInOrder) {
  const auto dir = scratch("summary");
  const std::vector<PatientResult> rows = {sample_result("B", true), sample_result("A", false)};
  write_summary(dir, "cohort_summary", rows, "schema = 1\n", "cpu");
  const auto back = read_summary_csv(dir / "cohort_summary.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].patient_id, "B");
  EXPECT_EQ(back[1].error, rows[1].error);
  const h5::File f = h5::File::open_read(dir / "cohort_summary.h5");
  EXPECT_EQ(f.read_strings("/cohort/patient_id"), (std::vector<std::string>{"B", "A"}));
  EXPECT_EQ(f.read_strings("/cohort/error")[1], rows[1].error);
  EXPECT_EQ(f.read_i32("/cohort/status").data, (std::vector<std::int32_t>{0, 1}));
  const auto lce = f.read_f64("/cohort/lce_deg_before");
  EXPECT_EQ(lce.data[0], rows[0].lce_deg_before);
  EXPECT_TRUE(std::isnan(lce.data[1]));
  EXPECT_EQ(f.attr_string("/cohort/baseline_peak_mpa", "units").value_or(""), "MPa");
  EXPECT_EQ(f.attr_string("/", "command").value_or(""), "cohort");
  for (const auto& entry : fs::directory_iterator(dir))
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
}

TEST(CohortFolder, StatusWithoutValidFilesIsNotComplete) {
  const auto dir = scratch("folder");
  const auto folder = dir / "P1";
  fs::create_directories(folder);
  const PatientResult r = sample_result("P1", true);
  write_status(folder, r);
  EXPECT_FALSE(completed_result(folder, "P1", r.inputs_key).has_value());  // no h5 files
  fs::create_directories(dir / "P1.tmp-1-2");
  fs::create_directories(dir / "P10.tmp-1-2");
  remove_leftovers(dir, "P1");
  EXPECT_FALSE(fs::exists(dir / "P1.tmp-1-2"));
  EXPECT_TRUE(fs::exists(dir / "P10.tmp-1-2"));  // another patient's
}

}  // namespace
}  // namespace coxa
