// Error-bounded triangulated irregular networks (TINs) of heightfield tiles.
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "mesh/heightfield.h"

namespace worldsmith::mesh {

// A TIN vertex stands on a heightfield sample; skirt vertices hang `drop`
// metres below theirs.
struct TinVertex {
  int i = 0, j = 0;
  float drop = 0.0f;
  bool operator==(const TinVertex&) const = default;
};

using Triangle = std::array<std::uint32_t, 3>;

struct TileMesh {
  int tile_x = 0, tile_y = 0;
  Rect samples;             // the samples covered; border rows and columns are shared with neighbours
  double max_error = 0.0;   // true largest |height - surface| over `samples`, metres
  std::vector<TinVertex> vertices;  // surface vertices sorted by (j, i), then skirt vertices
  std::vector<Triangle> triangles;  // counter-clockwise seen from above; surface first, then skirts
  std::size_t surface_vertices = 0, surface_triangles = 0;
};

// Offsets (from the start of the side) of the samples kept on each side of a
// tile, ascending, both ends included. South and north run west to east, west
// and east run south to north. Neighbours pass the same vector for the side
// they share, so their edges match vertex for vertex.
struct TileBorders {
  std::vector<int> south, north, west, east;
};

// The samples of a height profile that are kept so that linear interpolation
// between kept samples stays within max_error of every sample (ends kept).
// Greedy: always split at the sample of largest error.
std::vector<int> simplify_profile(std::span<const float> heights, double max_error);

// Greedy-insertion triangulation of one tile (Garland & Heckbert): starting
// from the border vertices, the interior sample of largest vertical error is
// inserted into a CGAL constrained Delaunay triangulation until every sample
// of the tile is within max_error. Deterministic: ties go to the lower sample
// index. `samples` is inclusive of both border rows/columns (half-open Rect).
TileMesh triangulate_tile(const Heightfield& field, Rect samples, const TileBorders& borders, double max_error);

// Adds a skirt of `depth` metres below the tile's boundary, facing outwards.
void add_skirt(TileMesh& tile, float depth);

// The largest |height - surface| over every sample covered by the triangles,
// whose vertices are given in world metres (X east, Y north, Z up). Samples
// outside every triangle are not counted; vertical (skirt) triangles cover none.
double max_vertical_error(const Heightfield& field, std::span<const std::array<double, 3>> positions,
                          std::span<const Triangle> triangles);

}  // namespace worldsmith::mesh
