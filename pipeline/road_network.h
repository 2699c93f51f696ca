// The roads stage: plan every road of the spec, carve the terrain, and keep
// what the meshes, the exports and scatter need.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "mesh/tin.h"
#include "pipeline/spec.h"
#include "terrain/terrain.h"
#include "roads/bridge.h"
#include "roads/carve.h"
#include "roads/road.h"

namespace worldsmith::pipeline {

struct RoadNetwork {
  std::vector<roads::Road> roads;  // in spec order; a road bridged over water is a stretch each side
  std::vector<roads::Bridge> bridges;
  std::vector<std::uint8_t> under_bridges;  // per sample: under a bridge or one sample from it; empty without bridges
  roads::RoadDistance distance;             // signed distance from the nearest deck edge
  std::vector<std::uint8_t> mask;           // road coverage per sample (row 0 = south)
  mesh::Holes holes;                        // the decks, in sample units, for the terrain meshes
  bool empty() const { return roads.empty(); }
};

// Plans the roads in spec order (a road planned later sees the earlier ones
// as existing roads), builds their decks split at the mesh tile lines of
// `tile_quads`, and carves terrain.heights. InputError (naming the road) when
// a road cannot be planned within its grade limit or its deck cannot be built.
// water (may be null): a road point in a lake or the sea is refused; where a
// road's deck would lie over water it crosses on a bridge (the A* planner
// prices a bridge at bridge_cost and each metre of it at water_penalty).
RoadNetwork build_road_network(const WorldSpec& spec, terrain::Terrain& terrain, int tile_quads,
                               const water::Water* water = nullptr, const std::function<void(double)>& progress = {});

}  // namespace worldsmith::pipeline
