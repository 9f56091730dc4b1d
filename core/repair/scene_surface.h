#pragma once

// The scene surface of the `repair` pipeline: the obstacle/occlusion mesh
// of paper 000 sec. 2.3 (visibility test: occlusion and the resampled
// surface points) and its dilation by the safety distance for the
// collision checks of sec. 2.5, plus the LiDAR normals the inclined-roof
// cells of sec. 2.2 are oriented from.
//
// Two methods (SurfaceParams::method):
// - dsm (default): airborne LiDAR is 2.5D, so the scene is the max-height
//   raster of the returns (height_field.h) meshed with vertical walls at
//   steps, and the obstacle surface is its exact dilation by a ball of the
//   safety distance: conservative under overhangs (a bridge or canopy is a
//   solid down to the ground), milliseconds instead of seconds.
// - poisson (the paper's): normals by plane fits (PCL, k = normal_k),
//   Poisson reconstruction, trimmed to cells with data; dilation: the
//   trimmed mesh's vertices pushed out along their normals by the safety
//   distance and reconstructed again.
//
// LAS classes: noise (7 low noise, 18 high noise) is ignored by both;
// every other class, ground (2) included, is a surface: the terrain is an
// obstacle and a sampled surface like any roof.
//
// Frame: scene CRS, metres. Thread safety: reentrant.

#include <Eigen/Core>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/common/params.h"
#include "core/common/progress.h"
#include "core/geometry/mesh.h"
#include "core/geometry/point_cloud.h"
#include "core/repair/point_normals.h"

namespace vantage::repair {

struct SurfaceParams {
  enum class Method { kDsm, kPoisson };
  Method method = Method::kDsm;
  // Neighbours of a LiDAR normal's plane fit (both methods: the Poisson
  // input and the inclined-roof cells).
  int normal_k = 12;
  // A near-vertical normal points to the lower side of the height field
  // this far away on either side, metres.
  double normal_wall_probe_m = 2.0;
  // dsm: cell of the scene raster, metres. 1 m: at AHN densities (10-20
  // returns/m^2) nearly every cell has returns, so little is guessed by
  // the fill (at 0.5 m a fifth to a third of the cells are empty), while
  // a 1 x 3 m dormer is still three cells; and the mesh stays small
  // (2 triangles/m^2: 2.2 M for a 1 km^2 district instead of 8.5 M, which
  // is most of the surface stage's time, in Embree's build). For scale:
  // Poisson depth 8 is 0.4 m cells on the 100 m Delft crop, 4 m on 1 km^2.
  double dsm_cell_m = 1.0;
  // dsm: cell of the dilated raster, metres. The obstacle surface needs no
  // detail finer than the scene's (it is the safety distance off it); the
  // dilation is conservative at any cell (height_field.h).
  double dilated_cell_m = 1.0;
  // dsm: neighbouring cells whose heights differ by more than this are
  // separate surfaces (a wall between them), metres; within it the scene
  // mesh follows the slope.
  double wall_jump_m = 1.0;
  // poisson: octree depth of both reconstructions.
  int poisson_depth = 8;
  // poisson: Poisson closes an open scene with a bubble far from the data;
  // keep only triangles over trim_cell_m cells near points, within
  // trim_margin_m of the height range of the 3 x 3 cells around them.
  double trim_cell_m = 2.0;
  double trim_margin_m = 2.0;

  template <typename V>
  void VisitParams(V& v) {
    params::VisitEnum(v, "surface_method", method, kMethodChoices,
                      {.help = "scene surface: dsm (max-height raster, exact "
                               "ball dilation) or poisson (paper 000 sec. "
                               "2.3)"});
    v.Int("normal_k", normal_k,
          {.min = 3, .max = 100, .help = "neighbours per LiDAR normal fit"});
    v.Double("normal_wall_probe_m", normal_wall_probe_m,
             {.unit = "m",
              .min = 0.1,
              .max = 20,
              .help = "wall normals face the lower side this far away"});
    v.Double(
        "dsm_cell_m", dsm_cell_m,
        {.unit = "m", .min = 0.1, .max = 10, .help = "dsm: scene raster cell"});
    v.Double("dilated_cell_m", dilated_cell_m,
             {.unit = "m",
              .min = 0.1,
              .max = 10,
              .help = "dsm: dilated (obstacle) raster cell"});
    v.Double("wall_jump_m", wall_jump_m,
             {.unit = "m",
              .min = 0.01,
              .max = 100,
              .help = "dsm: height step between cells meshed as a wall"});
    v.Int("poisson_depth", poisson_depth,
          {.min = 6,
           .max = 11,
           .help = "poisson: reconstruction depth of the scene"});
    v.Double("trim_cell_m", trim_cell_m,
             {.unit = "m",
              .min = 0.1,
              .max = 50,
              .help = "poisson: trim triangles outside cells with data"});
    v.Double("trim_margin_m", trim_margin_m,
             {.unit = "m",
              .min = 0,
              .max = 50,
              .help = "poisson: trim triangles this far outside the cells' "
                      "height range"});
  }

  static constexpr params::Choice<Method> kMethodChoices[] = {
      {"dsm", Method::kDsm}, {"poisson", Method::kPoisson}};
};

struct SceneSurface {
  // Outward normals (counter-clockwise seen from outside): what
  // visibility::SampleSurface takes as the surface samples' normals.
  geometry::TriangleMesh scene;
  // The scene grown by the safety distance, for collision checks.
  geometry::TriangleMesh dilated;
  // LiDAR normals for the inclined-roof cells, per cloud point index
  // (refers to the cloud: the cloud must outlive it).
  PointNormals normals;
};

// InvalidArgument for fewer than 16 usable (non-noise) points or a bad
// parameter; Cancelled (polled in every stage, Poisson included: see
// pcl_adapter::PoissonSurface); Internal if PCL fails.
absl::StatusOr<SceneSurface> BuildSceneSurface(
    const geometry::PointCloud& cloud, const SurfaceParams& params,
    double safety_distance_m, const CancelToken& cancel,
    ProgressSink& progress);

// The obstacle surface alone: what BuildSceneSurface returns as `dilated`,
// equal to it (the same code), without the scene mesh and the LiDAR
// normals the visibility test needs. For routing over a district whose
// visibility was planned elsewhere (docs/district.md: the fan-in); dsm
// only builds the dilated raster, poisson needs the whole surface. Errors
// as BuildSceneSurface.
absl::StatusOr<geometry::TriangleMesh> BuildObstacleSurface(
    const geometry::PointCloud& cloud, const SurfaceParams& params,
    double safety_distance_m, const CancelToken& cancel,
    ProgressSink& progress);

// True for the LAS noise classes the surface ignores (7, 18).
bool IsNoiseClass(uint8_t cls);

// Keeps the triangles of `mesh` whose centroid lies over a cell (size
// `cell_m`) of the 3 x 3 cells around a cell with points, within
// `margin_m` of those cells' height range (the neighbourhood keeps walls,
// whose triangles fall just beside the cells of the wall points), and only
// the vertices those triangles use (re-indexed), so nothing of the cut-away
// bubble survives into a later stage.
geometry::TriangleMesh TrimToData(const geometry::TriangleMesh& mesh,
                                  const std::vector<Eigen::Vector3d>& points,
                                  double cell_m, double margin_m);

// Orients each connected component's triangles outward, assuming each
// component is consistently oriented (as marching cubes output is): a
// closed component (every edge shared by two triangles) by the sign of its
// volume, an open one (a 2.5D scene seen from above) so that its
// area-weighted normal points up; an open component that is nearly
// vertical (|sum n_z A| < 0.1 sum A, a lone wall) follows the mesh's
// majority. Returns the number of triangles flipped.
size_t OrientOutward(geometry::TriangleMesh& mesh);

}  // namespace vantage::repair
