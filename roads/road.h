// A finished road: its centerline with a grade-limited profile, and the deck
// that the road mesh and the terrain meshes share.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mesh/heightfield.h"
#include "roads/spline.h"

namespace worldsmith::roads {

using Vec3 = std::array<double, 3>;  // world metres, X east, Y north, Z up

struct RoadParams {
  std::string name;
  std::string planner;
  double width = 6.0;     // deck, metres
  double shoulder = 6.0;  // terrain blend either side, metres
  double strength = 1.0;  // 0..1: 1 blends over the whole shoulder, 0 leaves a wall at the deck edge
  double cross_fall = 0.025;
  double max_grade = 0.08;
  double smoothing = 40.0;    // metres of moving average on the profile
  double bank = 0.0;          // superelevation in curves at most (fraction); 0 = none
  double bank_radius = 60.0;  // the full bank is reached at this curve radius (metres) and tighter
  double verge = 0.0;         // a shoulder strip of the road mesh either side of the deck, metres
  double verge_fall = 0.04;   // its slope down and away from the deck edge
  // Where water lies under the deck the road crosses on a bridge (roads/bridge.h).
  double bridge_clearance = 2.0;                      // water level to the bridge's underside, metres at least
  double bridge_max_length = 300.0;                   // a longer crossing is refused
  double bridge_thickness = 1.2;                      // deck crown to underside
  double bridge_pier_spacing = 30.0;                  // piers at most this far apart
  double outer() const { return width / 2 + verge; }  // half the road mesh's width
};

// The deck's outline, one closed loop counter-clockwise seen from above: the
// left edge forward, the end cap, the right edge backward, the start cap. It
// is split wherever it crosses a mesh tile line, so every tile gets whole
// segments and neighbours share the crossing vertex.
struct DeckOutline {
  std::vector<Vec3> points;
  // For each point: the cross-section it lies on (a fraction between two
  // sections for points added at tile lines), the side (+1 left edge, -1
  // right edge, 0 the crown at an end, +3 / -3 the deck's left / right edge
  // at an end when the road has verges, 2 on an end cap between), and its
  // place across the road (0 right edge, 0.5 crown, 1 left edge).
  std::vector<double> section;
  std::vector<int> side;
  std::vector<double> across;
  std::vector<char> fixed;  // another road's vertex (a junction): never moved
};

// A triangle mesh in world metres with per-vertex normals and UVs
// (u across the road 0..1 from right to left, v along it in metres).
struct RoadMesh {
  std::vector<Vec3> positions;
  std::vector<std::array<float, 3>> normals;
  std::vector<std::array<float, 2>> uvs;
  std::vector<std::array<std::uint32_t, 3>> triangles;  // counter-clockwise from above
};

struct Road {
  RoadParams params;
  std::vector<Vec2> control_points;
  std::vector<Vec3> centerline;  // every `spacing` metres of arc, z = the road's profile at the crown
  std::vector<Vec2> tangents;    // unit, per centerline point
  std::vector<double>
      superelevation;  // per centerline point: the deck falls this much per metre to the left (negative: right)
  double spacing = 1.0;
  double length = 0.0;                   // metres of arc
  double from = 0.0;                     // where it starts on its spline (a stretch after a bridge), metres
  double ground_max_grade = 0.0;         // the steepest 1-spacing step of the raw ground under the centerline
  double profile_max_grade = 0.0;        // the steepest step of the finished profile (<= max_grade)
  double max_cut = 0.0, max_fill = 0.0;  // metres of terrain removed / added under the crown
  std::vector<int> sections;             // centerline indices of the deck's cross-sections
  DeckOutline outline;
  RoadMesh mesh;
  double deck_error = 0.0;  // largest |deck surface - mesh| at the centerline points
};

// The deck's height at a lateral offset (positive left) from a crown at
// crown_z: the cross fall to both edges, and the superelevation e tilting the
// whole deck towards the inside of a curve.
// Beyond the deck edge the verge falls away by verge_fall.
inline double deck_height(const RoadParams& p, double crown_z, double lateral, double e = 0.0) {
  const double h = p.width / 2, l = std::clamp(lateral, -h, h);
  const double beyond = std::min(std::abs(lateral), p.outer()) - h;
  return crown_z - p.cross_fall * std::abs(l) - e * l - (beyond > 0 ? p.verge_fall * beyond : 0.0);
}

// Lines that split the deck outline: world X of the vertical tile lines and
// world Y of the horizontal ones (the mesh tiling's shared rows and columns).
struct TileLines {
  std::vector<double> x, y;
};

// The part of the spline a road takes (bridges take the rest): arc lengths,
// and the crown heights its ends are pinned to (a bridge's), which the
// profile meets within the grade limit.
struct Stretch {
  double from = 0.0, to = std::numeric_limits<double>::infinity();
  std::optional<double> from_z, to_z;
};

// Builds a road through `control_points` (world metres) over the terrain:
// centripetal Catmull-Rom sampled every `spacing` metres, ground heights
// (bilinear), the grade-limited profile, cross-sections placed where a chord
// would leave the surface by more than `tolerance` metres, the outline split
// at `lines`, and the deck mesh. Throws InputError naming the road if the deck
// leaves the world or turns tighter than its own half-width.
// With spline.ends == guides the first and last points only shape the end
// tangents (the thesis's manual roads) and the road runs between the others.
// With end_on (a road whose deck holds the last point), the road stops at that
// deck's edge: its profile is pulled to the edge's height within the grade
// limit, its end cap is that road's outline between the corners, and that
// road gets the shared corner and crown points and a rebuilt mesh (a T
// junction: no overlap, no gap).
// With a stretch, only that part of the spline (end_on applies when it runs to the end).
Road build_road(const mesh::Heightfield& ground, const RoadParams& params, std::vector<Vec2> control_points,
                const TileLines& lines, double tolerance = 0.02, SplineOptions spline = {}, Road* end_on = nullptr,
                const Stretch& stretch = {});

// Calls fn(i, j) for every field sample under the road's deck triangles, each
// triangle shrunk towards its centre by the fraction `shrink` (so decks that
// only touch share no sample).
void for_each_deck_sample(const Road& road, const mesh::Heightfield& field, double shrink,
                          const std::function<void(int, int)>& fn);
// The same for any mesh of the roads (a bridge's footprint seen from above).
void for_each_sample_under(const RoadMesh& mesh, const mesh::Heightfield& field, double shrink,
                           const std::function<void(int, int)>& fn);

// Whether (x, y) lies on the road's deck (inside its outline).
bool deck_contains(const Road& road, double x, double y);

// Whether (x, y) lies under any triangle of the mesh, seen from above.
bool mesh_covers(const RoadMesh& mesh, double x, double y);

// Drops interior control points (never the first or last) where the spline
// through them turns tighter than min_radius metres, worst first: planned
// paths have corners that a road cannot take.
std::vector<Vec2> ease_tight_turns(std::vector<Vec2> points, double min_radius);

// Onto the outline grid (mesh::kOutlineGrid from the world origin, and from 0
// in height), which Draco keeps exactly.
Vec3 on_outline_grid(const Vec3& p, double ox, double oy);

// Bilinear ground height at world (x, y), clamped to the field.
double ground_height(const mesh::Heightfield& field, double x, double y);

}  // namespace worldsmith::roads
