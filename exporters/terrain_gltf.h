// Terrain LOD meshes as glTF: one GLB per LOD, one node per tile.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "mesh/terrain_mesh.h"

namespace worldsmith::exporters {

// Draco's position grid for an error budget: the largest power of two <= budget / 64.
double draco_position_step(double max_error);
// The grid a LOD's positions are written on (with or without Draco: both files
// hold the same positions): Draco's, or the road outlines' if finer when the
// LOD has roads, and never coarser than the sample spacing.
double position_grid(double max_error, bool roads, double spacing);

// What the mesher is asked so that what a consumer decodes meets max_error.
// When the samples' x and y lie on the position grid (a spacing that is a
// multiple of it), vertex heights are put on the grid while meshing and the
// errors it measures are the file's: the bound itself. Otherwise (non-dyadic
// spacings) half a step of margin absorbs the quantisation.
struct MesherBound {
  double max_error = 0.0;
  mesh::HeightGrid grid;
};
MesherBound mesher_bound(double max_error, double spacing, bool roads);

struct TileStats {
  int x = 0, y = 0;  // y counts from the north, like the landscape tiles
  std::size_t triangles = 0;
  double max_error = 0.0;  // measured on the decoded positions, metres
};

struct TerrainLodGlb {
  std::string bytes;
  double error_bound = 0.0;
  double max_error = 0.0;      // measured on the decoded positions
  double position_step = 0.0;  // the positions' grid (Draco's), with or without Draco
  std::size_t triangles = 0;   // surface triangles (skirts not counted)
  std::vector<TileStats> tiles;
};

// Builds `meshes/terrain_lod<K>.glb`'s bytes: node `Tile_x<i>_y<j>_LOD<K>` per
// tile, positions relative to the node's translation (the tile's north-west
// corner at the LOD's base height), normals from the full-resolution
// heightfield, UVs 0..1 over the world (v = 0 at the north edge). The decoded positions are measured
// against the heightfield; a broken bound is a runtime error, never a file.
// draco false: plain accessors holding exactly what a Draco decoder gets from
// the file with draco true (the same vertices, order and bits).
// base_color_png (may be empty): the terrain material's base colour texture over those UVs.
TerrainLodGlb terrain_lod_glb(const mesh::Heightfield& field, const mesh::LodMesh& lod, int level, double error_bound,
                              bool draco, const std::string& generator, std::vector<std::uint8_t> base_color_png = {});

}  // namespace worldsmith::exporters
