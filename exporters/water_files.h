// The water's files: meshes/water.glb and water/water.json (UE5's Water plugin).
#pragma once
#include <string>

#include "water/water.h"

namespace worldsmith::exporters {

struct WaterGlb {
  std::string bytes;
  std::size_t triangles = 0;
};

// One node per lake (Lake_<k>, Sea_<k>) and per river (River_<k>), each at the
// north-west corner of its mesh below its lowest point, with a water material.
WaterGlb water_glb(const water::Water& water, bool draco, const std::string& generator);

// water/water.json: per river its spline points (UE centimetres, the frame of
// scatter/instances.json) with width, depth and velocity; per lake its level
// and closed outline; the sea as an ocean. Polylines are thinned to within
// `tolerance` metres (Douglas-Peucker) so UE's splines stay light.
std::string water_json(const water::Water& water, double tolerance = 0.5);

}  // namespace worldsmith::exporters
