// Road planning: where a road goes between user points. A grade-limited,
// curvature-aware A* over the heightfield (coarse-to-fine), and the 2023
// thesis's "smart road v2" tile heuristic reproduced for comparison. Both
// return control points for a centripetal CatmullRom; the road's elevation is
// road_profile's business.
#pragma once
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "mesh/heightfield.h"
#include "roads/spline.h"

namespace worldsmith::roads {

// The cost of a path is the sum over its grid edges of
//   sum over the edge's sub-steps k of  len_k * (1 + grade_weight * (grade_k / max_grade)^2) * m_k
// plus, where the heading changes between consecutive edges by an angle a (radians),
//   curvature_weight * a * cell_m
// (scaled by the cell so the price of a zig-zag per metre of road does not depend on the
// grid). m_k = penalty * (1 + (water_penalty - 1) * water fraction) * (reuse_factor on an
// existing road, else 1), taken at the grid node nearest the sub-step. A sub-step steeper
// than max_grade forbids the edge.
struct PlanCosts {
  double max_grade = 0.08;        // hard limit on every sub-step (|dz| / horizontal distance)
  double grade_weight = 10.0;     // at the limit a metre costs 1 + grade_weight metres
  double curvature_weight = 1.0;  // metres of cost per radian of turn per metre of cell
  double water_level = -std::numeric_limits<double>::infinity();  // ground below this is water
  double water_penalty = 10.0;                                    // cost multiplier on the wet part of an edge
  double reuse_factor = 0.5;                                      // cost multiplier along existing roads
  double bridge_cost = 100.0;  // metres of cost for each crossing of `water` (a bridge)
  double cell_m = 0;           // fine planning cell, rounded to whole samples; 0 = automatic
  int mask = 2;                // Galin's neighbourhood mask size: 2 = 16 headings, 3 = 32, 4 = 48, 5 = 80
  int coarse_factor = 0;       // coarse cell = coarse_factor * fine cell; 0 automatic, 1 single level
  double smoothing_m = 16;     // road_profile smoothing used by the final spline check
  // Metres the road keeps from the world's edge (half its deck and verges, and
  // its shoulders): grid nodes nearer than that plus one fine cell (how far the
  // spline may stray from the grid path) are not used. 0 = the whole grid.
  double edge_margin = 0;
};

// penalty: fills one row j (row 0 = south) of per-sample cost multipliers (1
// neutral, positive), or empty. Asked for each row in turn, once per planning
// level: a world's multipliers are never held.
// existing: per-sample mask of existing roads (nonzero = road), or empty.
// water: per-sample mask (nonzero) of water, or empty; the deck lies over it
// within water_reach samples (along both axes: the deck's half-width and a
// sample). The road crosses it on a bridge: a fine-grid node whose box holds
// such a sample is left straight on (no turn), a sub-step touching such a node
// is exempt from the grade limit and costs water_penalty per metre, and each
// entry into water from a dry node costs bridge_cost.
struct PlanInputs {
  const mesh::Heightfield* field = nullptr;
  std::function<void(int j, std::span<float> row)> penalty;
  std::span<const std::uint8_t> existing;
  std::span<const std::uint8_t> water;
  int water_reach = 0;
};

// No path within the grade limit. what() names the grade limit in percent and the
// explored position closest to the goal.
struct PlanError : std::runtime_error {
  PlanError(const std::string& what, Vec2 closest, double distance_to_goal)
      : std::runtime_error(what), closest(closest), distance_to_goal(distance_to_goal) {}
  Vec2 closest;
  double distance_to_goal;
};

// Plans start -> through[1] -> ... -> end (through has at least two points, world metres),
// one leg at a time. Returns control points, through[0] first and through.back() last
// exactly as given (waypoints too), ready for a centripetal CatmullRom.
//
// Search: states (grid node, heading of the last move) over the moves of Galin's mask
// (size 2: (1,0), (2,1), (1,1), (1,2) and their symmetries, 16 headings); a move turns at
// most 45 degrees. A grid of cell c takes box means over c of the field as heights and
// samples each edge every c/2, so an edge across a ridge is not flat. The exact start and
// end join the 3 x 3 grid nodes around them (priced, not grade-limited). With a coarse
// level (automatic when the fine grid exceeds 300 x 300 nodes) the fine search is
// confined to a corridor around the coarse path, widened once, then the whole fine grid
// if that is small enough. Heuristic: distance times the smallest cost per metre
// anywhere (admissible). Ties go to the lower state index: deterministic.
//
// Guarantee: the grid path keeps max_grade on every half-cell sub-step of the box-mean
// grid. The control points are a Douglas-Peucker simplification (tolerance one cell),
// refined until on every spline segment (i) the raw ground grade over one cell along the
// spline exceeds max(max_grade, the grid path's own raw grade there) by at most 10 % of
// max_grade, (ii) road_profile's cut/fill exceeds the grid path's by at most 0.5 m and
// (iii) the spline stays within one cell of the path — or the segment is a single grid
// edge. Ground rougher than the cell (bumps the box means smooth away) can make the
// path's own raw grade, and so the spline's, exceed max_grade: road_profile cuts and
// fills that (check_road measures how much).
// Limits: with 16 headings, ground much steeper than the limit can only be crossed
// along a contour that lines up with a heading (a 30 % plane has no 8 % climb); a larger
// mask helps.
// Throws PlanError when a leg is unreachable, std::invalid_argument when a point lies
// outside the field, two consecutive points coincide, or the inputs are inconsistent.
std::vector<Vec2> plan_astar(const PlanInputs& inputs, std::span<const Vec2> through, const PlanCosts& costs);

// The thesis's "smart road v2" (generateRoadSmartV2): from the start tile, try a random
// point in each unvisited one of the 8 neighbouring tiles; keep the candidates whose
// straight segment from the current point passes the slope check along the road (height
// difference from the current point to every intermediate point over its distance) and
// across it (heights width_m apart, perpendicular), and, while regard_dist holds, that are
// closer to the end; take the candidate closest to the end. After tries/2 fruitless tries
// regard_dist is dropped; after tries the road backs out of the dead end (goBack). Tiles
// are never revisited. The end's tile offers the end itself as its candidate.
// Random points come from splitmix64 of (seed, step, try, neighbour): no shared state.
// Throws PlanError when it backs out to the start with nothing left to try.
struct ThesisOptions {
  double tile_m = 64;
  double max_grade = 0.08;  // the thesis's single slope threshold, along and across
  int tries = 16;
  std::uint64_t seed = 0;
  double width_m = 10;  // road width for the across check
};
std::vector<Vec2> plan_thesis(const mesh::Heightfield& field, Vec2 start, Vec2 end, const ThesisOptions& options);

// What a road through `control_points` (centripetal CatmullRom) asks of the terrain,
// sampled every metre (or every field spacing if finer).
struct RoadCheck {
  double length = 0;     // metres
  double max_grade = 0;  // raw ground grade over `baseline_m`, maximum along the road
  double max_cut = 0;    // metres road_profile lies below the ground, at most
  double max_fill = 0;   // metres it lies above
  double mean_cut_fill = 0;
};
RoadCheck check_road(const mesh::Heightfield& field, std::span<const Vec2> control_points, double baseline_m,
                     double max_grade, double smoothing_m);

}  // namespace worldsmith::roads
