// Error-bounded triangulated irregular networks (TINs) of heightfield tiles.
#pragma once
#include <array>
#include <cstdint>
#include <cmath>
#include <functional>
#include <span>
#include <vector>

#include "mesh/heightfield.h"

namespace worldsmith::mesh {

// A TIN vertex, in sample units of the whole field (column x, row y) with its
// height in metres: on a sample (integer x, y) or on a hole's outline. Skirt
// vertices hang `drop` metres below theirs.
struct TinVertex {
  double x = 0.0, y = 0.0;
  float z = 0.0f;
  float drop = 0.0f;
  bool on_sample() const { return x == double(int(x)) && y == double(int(y)); }
  bool operator==(const TinVertex&) const = default;
};

// A polygon with holes as triangles: closed rings (first point not repeated)
// in any orientation, a point inside where it is inside an odd number of rings.
// CGAL's constrained Delaunay triangulation of the ring edges; the triangles
// are counter-clockwise seen from +z. Rings must not cross (else std::invalid_argument).
struct PolygonMesh {
  std::vector<std::array<double, 2>> points;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};
PolygonMesh triangulate_polygon(std::span<const std::vector<std::array<double, 2>>> rings);

// Whether (x, y) lies inside a closed loop (non-zero winding number).
bool inside_loop(std::span<const std::array<double, 3>> loop, double x, double y);

// Holes cut out of the terrain (road decks): closed loops, counter-clockwise,
// in sample units of the whole field with heights in metres. Every loop is
// split where it crosses a tile line, so a tile sees whole segments and the
// two tiles of a line share each crossing vertex.
struct Holes {
  std::vector<std::vector<std::array<double, 3>>> loops;
  std::vector<std::array<double, 4>> boxes;  // per loop: x0, y0, x1, y1
  explicit Holes(std::vector<std::vector<std::array<double, 3>>> loops = {});
  bool empty() const { return loops.empty(); }
  // Inside some loop (non-zero winding), considering only the loops whose box meets `near`.
  bool inside(double x, double y, const std::vector<std::size_t>& near) const;
  std::vector<std::size_t> near(double x0, double y0, double x1, double y1) const;
};

// Hole outline vertices lie on this grid (metres from the world origin, and
// from 0 in height) so that Draco, quantising on a finer or equal power of
// two, decodes terrain and road seam vertices to the same points.
inline constexpr double kOutlineGrid = 1.0 / 256.0;

// A point kept on a tile side: its offset from the side's start in samples
// (whole for samples, fractional where a hole's outline crosses) and height.
struct BorderPoint {
  double t = 0.0;
  float z = 0.0f;
  bool operator==(const BorderPoint&) const = default;
};

using Triangle = std::array<std::uint32_t, 3>;

struct TileMesh {
  int tile_x = 0, tile_y = 0;
  Rect samples;                     // the samples covered; border rows and columns are shared with neighbours
  double max_error = 0.0;           // true largest |height - surface| over `samples`, metres
  std::vector<TinVertex> vertices;  // surface vertices sorted by (y, x), then skirt vertices
  std::vector<Triangle> triangles;  // counter-clockwise seen from above; surface first, then skirts
  std::size_t surface_vertices = 0, surface_triangles = 0;
  bool has_holes = false;  // some triangles were cut away for a hole
};

// The points kept on each side of a tile, ascending, both ends included.
// South and north run west to east, west and east run south to north.
// Neighbours pass the same vector for the side they share, so their edges
// match vertex for vertex.
struct TileBorders {
  std::vector<BorderPoint> south, north, west, east;
};

// The grid vertex heights are written on (a file's position grid), so that the
// errors measured while meshing are those of the file: each kept vertex gets
// its sample's height rounded to a multiple of step, and every error is
// measured from those rounded heights to the true samples. step 0: no grid.
struct HeightGrid {
  double step = 0.0;
  float snap(float z) const { return step > 0.0 ? float(std::round(double(z) / step) * step) : z; }
};

// The samples of a height profile that are kept so that linear interpolation
// between kept samples (their heights on `grid`) stays within max_error of
// every sample (ends kept). Greedy: always split at the sample of largest error.
std::vector<int> simplify_profile(std::span<const float> heights, double max_error, HeightGrid grid = {});

// One tile side: `heights` are its samples; `crossings` the points where hole
// outlines cross it (offset, height; ascending), which are always kept;
// `in_hole(t)` says whether an offset lies inside a hole. Stretches inside a
// hole keep no samples; the rest is simplified as above, between the kept
// points. Returns the kept points and, in *error, the largest error over the
// samples outside holes.
// Kept samples' heights are on `grid` (crossings are kept as given).
std::vector<BorderPoint> simplify_side(std::span<const float> heights, std::span<const BorderPoint> crossings,
                                       const std::function<bool(double)>& in_hole, double max_error,
                                       double* error = nullptr, HeightGrid grid = {});

// Greedy-insertion triangulation of one tile (Garland & Heckbert): starting
// from the border vertices, the interior sample of largest vertical error is
// inserted into a CGAL constrained Delaunay triangulation until every sample
// of the tile is within max_error. Deterministic: ties go to the lower sample
// index. `samples` is inclusive of both border rows/columns (half-open Rect).
// With holes, their outline segments inside the tile are constraints, the
// triangles inside a hole are removed, and samples there are not counted.
// Inserted vertices' heights are on `grid` (the borders' come as given).
TileMesh triangulate_tile(const Heightfield& field, Rect samples, const TileBorders& borders, double max_error,
                          const Holes* holes = nullptr, HeightGrid grid = {});

// Adds a skirt of `depth` metres below the tile's boundary, facing outwards.
void add_skirt(TileMesh& tile, float depth);

// The largest |height - surface| over every sample covered by the triangles,
// whose vertices are given in world metres (X east, Y north, Z up). Samples
// outside every triangle are not counted; vertical (skirt) triangles cover none.
double max_vertical_error(const Heightfield& field, std::span<const std::array<double, 3>> positions,
                          std::span<const Triangle> triangles);

// Does a measured error meet a bound? To the rounding of the measure's own
// arithmetic (1e-12 relative): the mesher and a file's check evaluate the same
// planes in different coordinates, and integer heights meet integer bounds exactly.
inline bool within_error_bound(double error, double bound) { return error <= bound * (1.0 + 1e-12); }

}  // namespace worldsmith::mesh
