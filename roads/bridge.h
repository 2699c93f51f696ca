// Bridges: where water lies under a road's deck the road crosses on a bridge
// between two stretches of ground road; the terrain under it is left as it is.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "mesh/heightfield.h"
#include "roads/road.h"

namespace worldsmith::roads {

// The highest water surface within `radius` metres of (x, y), or none where dry.
using WaterProbe = std::function<std::optional<double>(double x, double y, double radius)>;

// A crossing, by arc length along the road's spline.
struct BridgeSpan {
  double from = 0, to = 0;      // the abutments: dry, and the shoulders clear of water
  double from_z = 0, to_z = 0;  // crown heights there
  double water_level = 0;       // the highest water under the deck
};

// Where a road needs bridges, and its profile with every bridge at its height.
struct BridgePlan {
  std::vector<BridgeSpan> spans;
  double spacing = 1;         // of `crown`
  std::vector<double> crown;  // along the whole spline, from its start
  // The bridge deck's crown: straight between the abutments, raised to the
  // profile where that is higher (the clearance over the water).
  double deck_z(const BridgeSpan& span, double s) const;
};

// The spline sampled as build_road samples it: wherever the deck (its outer
// half-width plus one sample) lies over water, a bridge, reaching on until
// the shoulders (strength x shoulder) are clear of water too. Bridges less
// than max(20 m, four road widths) apart become one. The crown over each
// bridge is at least bridge_clearance + bridge_thickness above its water, and
// the profile ramps to it within the grade limit.
// Throws InputError naming the road when its start or end lies over water or
// a bridge would be longer than bridge_max_length.
BridgePlan plan_bridges(const mesh::Heightfield& ground, const RoadParams& params,
                        const std::vector<Vec2>& control_points, SplineOptions spline, const WaterProbe& water);

struct Bridge {
  std::string road;  // the road spec's name
  int number = 1;    // of the road's bridges, from its start
  std::string name() const { return "Bridge_" + road + "_" + std::to_string(number); }  // its glTF node, in messages
  BridgeSpan span;
  Vec3 start{}, end{};   // the crown at the abutments
  double length = 0;     // metres of arc
  double clearance = 0;  // least height of the underside over the water level
  int piers = 0;
  // Closed solids, outward normals: the deck with its parapets, sides and
  // underside, and each pier. u across the deck 0..1 from the right edge, v
  // metres along the road (as the road meshes).
  RoadMesh mesh;
};

// Parapets along both edges, outside the road's outer width.
inline constexpr double kParapetHeight = 1.0, kParapetWidth = 0.3;

// The bridge of plan.spans[index] between the end cap of `before` and the
// start cap of `after` (the stretches of the same spline that end and start at
// its abutments): its deck surface runs from one cap to the other through
// their very vertices. Piers stand at most bridge_pier_spacing apart, down to
// a metre below the ground, where the ground is more than half a metre below
// the underside.
Bridge build_bridge(const mesh::Heightfield& ground, const RoadParams& params, const std::vector<Vec2>& control_points,
                    SplineOptions spline, const BridgePlan& plan, std::size_t index, const Road& before,
                    const Road& after);

// A road over the ground and any water: its stretches (each as build_road
// builds it, stretch k > 0 of the spec road named "<name>#<k + 1>", counted on
// in `parts` across calls for the same road) and the bridges between them.
// The last stretch ends on end_on. Without a probe, or water, one stretch.
struct BridgedRoad {
  std::vector<Road> stretches;
  std::vector<Bridge> bridges;
};
struct RoadParts {
  int stretches = 0, bridges = 0;
};
BridgedRoad build_bridged_road(const mesh::Heightfield& ground, const RoadParams& params,
                               const std::vector<Vec2>& control_points, const TileLines& lines, SplineOptions spline,
                               Road* end_on, const WaterProbe* water, RoadParts& parts);

}  // namespace worldsmith::roads
