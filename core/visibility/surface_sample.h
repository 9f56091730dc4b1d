#pragma once

// Surface samples of a target mesh for view planning (papers 001 sec.
// 2.1 and 002 sec. 2.1: Poisson-disk samples at about the GSD).

#include <Eigen/Core>
#include <cstdint>

namespace vantage::visibility {

enum class SampleState : uint8_t {
  kTarget = 0,       // to be covered
  kDownward = 1,     // faces down (an overhang's underside, a soffit):
                     // marked, never a coverage target
  kUnreachable = 2,  // no admissible candidate view sees it (a courtyard
                     // too narrow, a wall against a neighbour): marked
  kComplete = 3,     // already complete in a prior flight (001 sec. 2.1)
};

struct SurfaceSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // scene CRS, metres
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   // unit, outward
  int32_t facet = -1;  // triangle index in the sampled mesh
  SampleState state = SampleState::kTarget;
};

}  // namespace vantage::visibility
