// Internal building blocks of find_pelvic_landmarks: the skeleton's bone components, the
// femoral heads found by sphere votes, and the tangent-plane iteration.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "coxa/volume.hpp"
#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

// The CT's bone (HU >= threshold) as 6-connected components on the whole grid.
struct BoneComponents {
  Grid grid;
  Runs runs;
  Labelling labels;
  std::vector<ComponentStats> stats;
};
BoneComponents label_bone(const Context& ctx);

// 1 on the voxels of the components flagged in `keep` (one flag per component), else 0.
std::vector<std::uint8_t> paint_components(const BoneComponents& bone,
                                           const std::vector<std::uint8_t>& keep, int threads);



// ---- femoral heads (femoral_head_votes.cpp) ----

struct SphereVotePeak {
  Eigen::Vector3d center_mm{0, 0, 0};  // LPS
  double votes = 0;
};
// Every boundary voxel of `mask` votes for the centres of the spheres of femoral-head size it
// could lie on, both along its HU gradient (the head's convex surface) and against it (the
// acetabulum's concave one); the peaks of the votes, strongest first.
std::vector<SphereVotePeak> sphere_vote_peaks(const Context& ctx,
                                              const std::vector<std::uint8_t>& mask);

struct FemoralHeadPair {
  bool found = false;
  std::string why;  // when not found
  Eigen::Vector3d right_mm{0, 0, 0}, left_mm{0, 0, 0};
};
// The share of directions within 45 deg of superior in which bone lies 32-50 mm from `c`: an
// acetabular roof over a femoral head centred there.
double acetabular_roof_fraction(const HuVolume& ct, double threshold_hu, const Eigen::Vector3d& c);

// The share of the ball of 15 mm about `c` at or above the bone threshold.
double bone_fraction_within(const HuVolume& ct, double threshold_hu, const Eigen::Vector3d& c);

// The two peaks that can be the two hips of one pelvis: each under an acetabular roof, about as
// strong (votes times roof fraction times the bone share of the ball about the centre),
// 140-230 mm apart, about level and across the body.
FemoralHeadPair pick_femoral_head_pair(const HuVolume& ct, double threshold_hu,
                                       const std::vector<SphereVotePeak>& peaks);

// ---- the tangent plane (anterior_tangent_plane.cpp) ----

// The four search regions' candidate voxels, LPS mm.
enum Region { asis_right = 0, asis_left = 1, pubic_right = 2, pubic_left = 3 };
using RegionPoints = std::array<std::vector<Eigen::Vector3d>, 4>;

struct TangentPlane {
  bool converged = false;
  int iterations = 0;
  std::array<Eigen::Vector3d, 4> contact_mm;  // by Region, refined to the bone's edge
  Eigen::Vector3d normal{0, -1, 0};           // anterior, LPS
};
// Starting from `start_normal`, takes in each region the bone point farthest along the
// normal (its edge found to sub-voxel along the normal), refits the plane through both ASIS
// points and the midpoint of the two pubic points, and repeats until the normal settles.
TangentPlane anterior_tangent_plane(const HuVolume& ct, double threshold_hu,
                                    const RegionPoints& regions,
                                    const Eigen::Vector3d& start_normal);

}  // namespace coxa::seg
