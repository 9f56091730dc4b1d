#pragma once

// The conventional flight patterns a reconstruct job is compared with, at
// the same GSD as ours, scored by the same rules (coverage_rules.h):
//   - kNadirGrid: a lawnmower grid of nadir images, 80 % forward / 70 %
//     side overlap, flown at the GSD distance above the model's top;
//   - kObliqueFiveDirection: the same grid flown with a nadir camera and
//     four obliques (heading 0/90/180/270 deg, pitch oblique_pitch_rad) at
//     every station, the "five-direction oblique" survey, its stations
//     padded by the obliques' ground offset so the facades at the border
//     are seen;
//   - kOrbitRings: orbits (facade rings) around the model's footprint at
//     the GSD distance, one ring per vertical step meeting side overlap,
//     camera horizontal-ish towards the facade, plus a nadir grid of the
//     roofs.
// Stations below the safety altitude or closer to the model than the
// clearance are moved up / out, never silently dropped (a dropped one is
// counted in Pattern::removed).
//
// Geometry (d = camera.MaxHeightForGsd(gsd_m), top = the model's highest
// vertex, all measured on the top so the overlaps hold there):
//   - grids: lines along the plan box's longer side, serpentine (every
//     second line flown backwards, the nadir's heading along the line),
//     ceil(extent / spacing) + 1 stations per direction centred on the box
//     (first and last on its border); spacing = (1 - forward) x the
//     footprint's height along the line, (1 - side) x its width across;
//   - nadir grid at top + d;
//   - five-direction: stations at top + d sin|oblique pitch| (the obliques'
//     axis meets the top at slant distance d; the station's nadir is
//     finer), per station the nadir then headings 0, 90, 180, 270 deg; the
//     plan box padded by the obliques' horizontal reach to the top;
//   - orbit rings: around the plan's convex hull pushed out by d cos|orbit
//     pitch| (straight along its edges, arcs round its corners), each
//     camera facing the nearest hull point, so a facade on the hull is at
//     slant distance d; rings from max(safety altitude, d sin|pitch|)
//     above ground_z, stepped by (1 - side) x the footprint height, until
//     one aims at or above the top; ceil(length / ((1 - forward) x
//     footprint width)) stations per ring (at least 4), alternate rings
//     flown the other way round; then the nadir grid of the roofs.
// A pattern raised to the safety altitude, moved or removed stations are
// named in its description. Headings in [0, 2 pi).
// Cost: O(stations x a clearance query) plus O(v log v) for the hull of
// the model's v vertices.
//
// Frame: scene CRS, metres. Pure functions; thread-safe.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/mesh.h"
#include "core/viewpoints/camera.h"
#include "core/visibility/camera_frame.h"
#include "core/visibility/ray_caster.h"

namespace vantage::viewpoints {

enum class PatternKind : uint8_t {
  kNadirGrid = 0,
  kObliqueFiveDirection = 1,
  kOrbitRings = 2,
};
const char* PatternKindName(PatternKind k);  // "nadir_grid", ...

struct PatternParams {
  double gsd_m = 0.015;
  double forward_overlap = 0.8;
  double side_overlap = 0.7;
  double oblique_pitch_rad = -0.7853981633974483;  // -45 deg
  double orbit_pitch_rad = -0.2617993877499535;    // -15 deg
  double safety_altitude_m = 10.0;                 // above ground_z
  double clearance_m = 5.0;
  // InvalidArgument rather than a pattern of more images.
  size_t max_images = 200'000;
};

struct Pattern {
  PatternKind kind = PatternKind::kNadirGrid;
  std::vector<visibility::ViewPose> views;  // in the order flown
  int removed = 0;          // stations that could not be placed safely
  std::string description;  // "12 x 9 grid at 54.8 m above the top, ..."
};

// `model` is the target mesh; `caster` (its Embree scene, not owned) is
// used for the clearance. InvalidArgument for bad params or an empty model.
absl::StatusOr<Pattern> ConventionalPattern(PatternKind kind,
                                            const geometry::TriangleMesh& model,
                                            const visibility::RayCaster& caster,
                                            double ground_z,
                                            const CameraModel& camera,
                                            const PatternParams& params);

}  // namespace vantage::viewpoints
