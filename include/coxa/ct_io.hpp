// Reading and writing CT volumes: DICOM series (GDCM), NIfTI-1 (.nii, .nii.gz), MetaImage
// (.mha, .mhd + raw). Everything is returned in LPS patient coordinates with HU values.
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "coxa/volume.hpp"

namespace coxa {

// What a CT carries besides voxels. The identifying fields are read only when the caller
// asks (keep_identifying = true) and are never written to coxa outputs unless asked.
struct CtMetadata {
  std::string format;        // "dicom" | "nifti" | "metaimage"
  std::string modality;      // "CT" (DICOM); "" when the format has no such field
  std::string series_uid, study_uid, frame_of_reference_uid;
  std::string series_description;
  double slice_thickness_mm = 0;   // 0 when unknown
  double rescale_slope = 1, rescale_intercept = 0;
  // Identifying fields: empty unless keep_identifying was set.
  std::string patient_name, patient_id, patient_birth_date, institution_name;
};

struct CtImage {
  HuVolume hu;
  CtMetadata metadata;
};

struct CtReadOptions {
  std::optional<std::string> series_uid;  // pick one series of a folder holding several
  bool keep_identifying = false;
};

// Reads a DICOM series folder, a .nii / .nii.gz or a .mha / .mhd file (chosen by what the path
// is). Throws InputError (exit code 3) naming the file and the problem for: a missing or
// unreadable path; a truncated or corrupt file; a folder with no DICOM image, or with several
// series (the message lists their UIDs, descriptions and slice counts, and says to pick one
// with --series), or a chosen UID that is not there; a modality other than CT; missing slices
// (a gap in slice positions larger than 1.5 x the median step); spacing that varies by more
// than 1 % ("slice spacing varies from 0.8 to 2.4 mm; expected uniform within 1%"); slices
// whose orientation differs; gantry tilt (slice positions not along the slice normal, or a
// non-zero GantryDetectorTilt); a volume smaller than 2 x 2 x 2.
CtImage read_ct(const std::filesystem::path& input, const CtReadOptions& options = {});

// The fields a writer puts into a synthetic series (phantoms, tests).
struct DicomWriteOptions {
  std::string patient_name = "PHANTOM^COXA";
  std::string patient_id = "COXA-PHANTOM";
  std::string patient_birth_date;       // "" = omitted
  std::string institution_name;         // "" = omitted
  std::string series_description = "coxa phantom";
  std::string study_uid, series_uid;    // "" = generated (GDCM UID generator)
  std::string modality = "CT";
  double rescale_slope = 1.0, rescale_intercept = -1024.0;  // stored = (HU - b) / m, uint16
  double gantry_tilt_deg = 0.0;         // written as GantryDetectorTilt (tests of refusal)
};

// One file per slice (IM0001.dcm ...) into `folder` (created), CT Image Storage, with
// modality, pixel spacing, slice thickness, image position/orientation, rescale
// slope/intercept, study/series/frame-of-reference UIDs, instance numbers. Written to a temp
// folder and renamed into place.
void write_dicom_series(const HuVolume& volume, const std::filesystem::path& folder,
                        const DicomWriteOptions& options = {});

// NIfTI-1 single file, int16 HU, sform and qform set from the LPS geometry (NIfTI is RAS);
// gzip-compressed when the name ends in .gz. Written to a temp name and renamed.
void write_nifti(const HuVolume& volume, const std::filesystem::path& path);

// MetaImage (.mha, one file, uncompressed MET_SHORT). Written to a temp name and renamed.
void write_metaimage(const HuVolume& volume, const std::filesystem::path& path);

}  // namespace coxa
