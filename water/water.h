// Water from the drainage: lakes where depressions are large and deep enough
// (the smaller ones are filled), an optional sea, and rivers along the
// drainage graph wherever enough ground drains, with beds carved so the water
// sits in a channel.
//
// Everything here is world-wide and sequential (deterministic by construction).
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mesh/heightfield.h"
#include "mesh/tin.h"
#include "roads/spline.h"
#include "terrain/drainage.h"

namespace worldsmith::water {

using Vec2 = roads::Vec2;
using Vec3 = std::array<double, 3>;

struct WaterParams {
  double lake_min_area = 1e4;       // m² of a depression to hold a lake
  double lake_min_depth = 1.0;      // m below its spill level
  std::optional<double> sea_level;  // m; ground below it and open to the world's edge is sea
  double river_min_area = 1e5;      // m² drained where a river starts
  // Hydraulic geometry (Leopold & Maddock 1953) of the bankfull discharge
  // Q = runoff * A: width = a Q^b, depth = c Q^f, velocity = Q / (width depth).
  double runoff = 1.0;  // m³/s per km² drained
  double width_coefficient = 4.0, width_exponent = 0.5;
  double depth_coefficient = 0.35, depth_exponent = 0.4;
  double min_width = 1.0;       // m
  double shore_overlap = 0.25;  // m: a lake's mesh reaches this high up its shore, under the ground
  // Lakes at a declared level (a biotope's water_level): the ground below the
  // level connected to any of `seeds` (sample indices) holds water at it.
  struct Declared {
    std::string source;  // for messages: where the level was declared
    double level = 0.0;
    std::vector<std::uint32_t> seeds;
  };
  std::vector<Declared> declared;
};

struct Lake {
  double level = 0.0;      // m
  double area = 0.0;       // m² of water
  double max_depth = 0.0;  // m
  bool sea = false;
  // Where the ground meets the level (marching squares, world metres): outer
  // rings counter-clockwise, islands clockwise. `surface` is the same at level
  // + shore_overlap: the mesh's outline.
  std::vector<std::vector<Vec2>> outline, surface;
  Vec2 centroid{};
};

struct RiverPoint {
  Vec3 position;                                    // world metres; z is the water surface
  Vec2 tangent;                                     // unit, downstream
  double distance = 0.0;                            // m from the source
  double area = 0.0;                                // m² drained
  double width = 0.0, depth = 0.0, velocity = 0.0;  // m, m, m/s
};

struct River {
  enum class End { edge, lake, sea, river };
  std::vector<RiverPoint> points;  // source to mouth; z never rises
  End end = End::edge;
  int into = -1;  // the lake or river it ends in
  double length = 0.0;
};

const char* end_name(River::End end);

// The area a closed ring encloses (m²), positive when counter-clockwise.
double signed_area(const std::vector<Vec2>& ring);

struct Water {
  std::vector<Lake> lakes;  // the sea, if any, among them
  std::vector<River> rivers;
  std::vector<std::uint8_t> mask;  // per sample (row 0 south): 255 in a lake, the sea or a river
  // The water samples alone, by sample index: the water's height there and,
  // in a river, its downstream direction (unit; 0, 0 in a lake).
  struct Wet {
    std::uint32_t sample;
    float surface;
    std::array<float, 2> flow;
  };
  std::vector<Wet> wet;
  const Wet* at(std::size_t sample) const;  // null where dry
  std::size_t filled_pits = 0;              // depressions too small for a lake, filled to their spill level
  double filled_volume = 0.0;               // m³ of ground added doing so
  double pit_area_outside_water =
      0.0;  // afterwards: fraction of samples > 0.5 m deep in a closed depression, not water
};

// Fills the small pits, finds the lakes (declared ones first, then the large
// deep depressions that lie outside them) and the sea, traces and carves the
// rivers, all into `heights`. InputError naming the declaration when a
// declared lake would run off the world's edge. surface: the drainage of
// `heights` if already made (the erosion's), else made here; it is dropped
// once the rivers are carved, before the last flood.
Water build_water(mesh::Heightfield& heights, const WaterParams& params, terrain::SurfaceDrainage surface = {});

// The lakes' surfaces (flat at their levels, constrained Delaunay of `surface`)
// and the rivers' ribbons (u across 0..1 from the right bank, v downstream in metres).
struct WaterMesh {
  std::string name;  // Lake_<k> or River_<k>
  std::vector<Vec3> positions;
  std::vector<std::array<float, 2>> uvs;
  std::vector<std::array<std::uint32_t, 3>> triangles;  // counter-clockwise from above
};
std::vector<WaterMesh> water_meshes(const Water& water);

}  // namespace worldsmith::water
