// The mesh stage: a heightfield into error-bounded, crack-free LOD GLBs.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "exporters/terrain_gltf.h"
#include "mesh/heightfield.h"
#include "mesh/terrain_mesh.h"

namespace worldsmith::pipeline {

// One LOD level: a maximum vertical error in metres, or a triangle budget.
struct LodRequest {
  std::optional<double> max_error;
  std::optional<std::size_t> max_triangles;
};

struct TerrainMeshOptions {
  std::vector<LodRequest> lods;  // LOD0 first
  int tile_quads = 512;
  float skirt_depth = 0.0f;  // metres, 0 = no skirts
  bool draco = true;
  const mesh::Holes* holes = nullptr;  // road decks cut out of every LOD
  // The terrain material's base colour texture for LOD k (PNG bytes), or none.
  std::function<std::vector<std::uint8_t>(int lod)> base_color_png;
};

struct MeshedLod {
  LodRequest request;
  exporters::TerrainLodGlb glb;  // error_bound: the bound that was met (for a budget, the one found)
};

// The LOD chain derived from the relief: 2^round(log2(relief / 1000)) metres
// (at least 1 cm), times 4 per level, four levels.
std::vector<LodRequest> default_lods(const mesh::Heightfield& field);

// The quads per mesh tile for a world: the largest multiple of a UE landscape
// component (components_quads) of at most 512 quads.
int default_tile_quads(int component_quads);

// Every LOD in order; each meshed from the heightfield with its own bound
// (never from the previous LOD). Throws InputError for an impossible budget.
// `await`: see mesh::AwaitSamples; for a field still being filled in.
std::vector<MeshedLod> build_terrain_meshes(const mesh::Heightfield& field, const TerrainMeshOptions& options,
                                            const std::string& generator,
                                            const std::function<void(double)>& progress = {},
                                            const mesh::AwaitSamples& await = {});

}  // namespace worldsmith::pipeline
