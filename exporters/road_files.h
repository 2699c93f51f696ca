// The roads' files: meshes/roads.glb and roads/roads.json.
#pragma once
#include <span>
#include <string>

#include "mesh/heightfield.h"
#include "roads/bridge.h"
#include "roads/road.h"

namespace worldsmith::exporters {

// How far apart a decoded road vertex and its terrain partner may be: Draco
// dequantises in float (without Draco they are the same bits).
inline constexpr double kSeamTolerance = 1e-5;

struct RoadsGlb {
  std::string bytes;
  std::size_t triangles = 0;
  double position_step = 0.0;  // the positions' grid (Draco's, mesh::kOutlineGrid), with or without Draco
  double max_offset = 0.0;     // largest distance of a decoded vertex from its own, metres
};

// One node `Road_<name>` per road, at its deck's north-west corner below its
// lowest point, on the outline grid, so that the decoded deck outline lands
// exactly on the terrain tiles' seam vertices. Every mesh is decoded again and compared
// with its own vertices before the file is made; a difference is a runtime error.
// draco false: plain accessors of exactly what Draco decodes from the other file.
RoadsGlb roads_glb(std::span<const roads::Road> roads, const mesh::Heightfield& field, bool draco,
                   const std::string& generator);

// meshes/bridges.glb: one node `Bridge_<road>_<n>` per bridge, placed as the
// roads' nodes are; closed solids (deck with parapets, piers), concrete.
RoadsGlb bridges_glb(std::span<const roads::Bridge> bridges, const mesh::Heightfield& field, bool draco,
                     const std::string& generator);

// roads/roads.json: per road its name, planner, limits, control points and
// centerline ([x, y, z] world metres, about every metre), and what was
// measured; per bridge its road, start and end crown, length, water level and
// clearance (the underside over the water).
std::string roads_json(std::span<const roads::Road> roads, std::span<const roads::Bridge> bridges);

}  // namespace worldsmith::exporters
