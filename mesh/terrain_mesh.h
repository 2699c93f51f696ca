// Crack-free tiled LOD meshes of a heightfield.
#pragma once
#include <functional>
#include <vector>

#include "mesh/tin.h"

namespace worldsmith::mesh {

// A grid of mesh tiles of `tile_quads` quads per side; neighbours share their
// border row or column of samples. The last row and column may be narrower.
struct MeshTiling {
  int width = 0, height = 0;  // samples
  int tile_quads = 0;
  int nx = 0, ny = 0;
  Rect tile(int tx, int ty) const;  // inclusive of both borders, as a half-open Rect
};
MeshTiling mesh_tiling(int width, int height, int tile_quads);

struct LodMesh {
  double error_bound = 0.0;       // what was asked, metres
  std::vector<TileMesh> tiles;    // row-major, tile_y * nx + tile_x
  double max_error() const;       // the largest measured tile error
  std::size_t triangles() const;  // surface triangles, skirts not counted
};

// Blocks until the field's samples of a rectangle are filled in: lets meshing
// start while a heightmap is still being read (rows arrive north first).
using AwaitSamples = std::function<void(const Rect&)>;

// One LOD: every tile edge is simplified once (simplify_profile) and handed to
// both tiles that share it, and the tiles are triangulated in parallel, north
// row first. The result does not depend on the thread count or order.
// skirt_depth 0 = none. With holes (road decks), their outlines are kept in
// every tile and on every shared edge they cross, and the holes are cut out.
// Vertex heights are on `grid` (see HeightGrid).
LodMesh mesh_lod(const Heightfield& field, const MeshTiling& tiling, double max_error, float skirt_depth,
                 const std::function<void(double)>& progress = {}, const AwaitSamples& await = {},
                 const Holes* holes = nullptr, HeightGrid grid = {});

// The normal at any point (x, y in sample units): bilinear between the four
// samples' normals, renormalised.
std::array<float, 3> normal_at(const Heightfield& field, double x, double y);

// A unit normal (X east, Y north, Z up) at a sample, from the full-resolution
// heightfield by central differences (one-sided at the field's edges).
std::array<float, 3> sample_normal(const Heightfield& field, int i, int j);

}  // namespace worldsmith::mesh
