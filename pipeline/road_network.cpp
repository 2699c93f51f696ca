#include "pipeline/road_network.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mesh/distance.h"
#include "mesh/error.h"
#include "terrain/noise.h"
#include "roads/bridge.h"
#include "roads/plan.h"
#include "tables/fields.h"

namespace worldsmith::pipeline {

namespace {

const char* planner_name(RoadPlanner p) {
  switch (p) {
    case RoadPlanner::astar:
      return "astar";
    case RoadPlanner::thesis:
      return "thesis";
    default:
      return "manual";
  }
}

// Cost multipliers for the biotopes a road avoids, by their blend weights, a
// row at a time (the planner's box means read them once per level).
std::function<void(int, std::span<float>)> avoid_penalty(const RoadSpec& r, const terrain::Terrain& t) {
  if (r.avoid.empty()) return {};
  return [&r, &t](int j, std::span<float> row) {
    const std::size_t first = std::size_t(j) * row.size();
    for (std::size_t i = 0; i < row.size(); ++i) {
      double m = 1.0;
      for (const auto& [b, mult] : r.avoid) m += (mult - 1.0) * t.layers[std::size_t(b)][first + i] / 255.0;
      row[i] = float(m);
    }
  };
}

// The highest water surface within a radius of a point (a disc of samples).
roads::WaterProbe water_probe(const mesh::Heightfield& f, const water::Water& water) {
  return [&f, &water](double x, double y, double radius) -> std::optional<double> {
    const double h = f.spacing(), r = radius / h;
    const double ci = (x - f.origin_x()) / h, cj = (y - f.origin_y()) / h;
    std::optional<double> best;
    for (int j = std::max(0, int(std::ceil(cj - r))); j <= std::min(f.height() - 1, int(std::floor(cj + r))); ++j)
      for (int i = std::max(0, int(std::ceil(ci - r))); i <= std::min(f.width() - 1, int(std::floor(ci + r))); ++i) {
        if ((i - ci) * (i - ci) + (j - cj) * (j - cj) > r * r) continue;
        const std::size_t s = std::size_t(j) * std::size_t(f.width()) + std::size_t(i);
        if (!water.mask[s]) continue;
        if (const auto* w = water.at(s); w && (!best || w->surface > *best)) best = w->surface;
      }
    return best;
  };
}

// Refuses a road point that lies in a lake or the sea, naming both.
void check_dry(const RoadSpec& r, std::size_t index, const std::string& source, const mesh::Heightfield& f,
               const water::Water& water) {
  for (std::size_t k = 0; k < r.points.size(); ++k) {
    const auto& q = r.points[k];
    const double z = f.data()[f.nearest(q[0], q[1])];
    for (std::size_t l = 0; l < water.lakes.size(); ++l) {
      const auto& lake = water.lakes[l];
      bool inside = false;
      for (const auto& ring : lake.outline)  // even-odd over the rings: islands are dry
        for (std::size_t a = 0, b = ring.size() - 1; a < ring.size(); b = a++)
          if ((ring[a][1] > q[1]) != (ring[b][1] > q[1]) &&
              q[0] < ring[b][0] + (q[1] - ring[b][1]) * (ring[a][0] - ring[b][0]) / (ring[a][1] - ring[b][1]))
            inside = !inside;
      if (inside && z < lake.level)
        throw InputError(source + ": /roads/" + std::to_string(index) + "/points/" + std::to_string(k) + ": (" +
                         tables::doc_number(q[0]) + ", " + tables::doc_number(q[1]) + ") lies in " +
                         (lake.sea ? "the sea" : "Lake_") + (lake.sea ? "" : std::to_string(l)) + " (water level " +
                         tables::doc_number(std::round(lake.level * 100) / 100) + " m, ground " +
                         tables::doc_number(std::round(z * 100) / 100) + " m); move it to dry ground");
    }
  }
}

// The manual planner: the user's points, with the thesis's randomised end
// tangents when asked: end guides (the neighbour reflected through the end)
// displaced by up to tangent_jitter metres in a direction hashed from the seed.
std::vector<roads::Vec2> manual_points(const RoadSpec& r, std::size_t index) {
  std::vector<roads::Vec2> p(r.points.begin(), r.points.end());
  if (r.tangent_jitter <= 0.0) return p;
  auto guide = [&](const roads::Vec2& end, const roads::Vec2& next, std::uint32_t which) {
    const std::uint32_t h = terrain::hash3(std::uint32_t(r.seed), std::uint32_t(index), which);
    const double angle = double(h) / 4294967296.0 * 2.0 * 3.14159265358979323846;
    const double len = r.tangent_jitter *
                       double(terrain::hash3(std::uint32_t(r.seed), std::uint32_t(index), which + 2)) / 4294967296.0;
    return roads::Vec2{2 * end[0] - next[0] + len * std::cos(angle), 2 * end[1] - next[1] + len * std::sin(angle)};
  };
  p.insert(p.begin(), guide(p[0], p[1], 0));
  p.push_back(guide(p.back(), p[p.size() - 2], 1));
  return p;
}

// Marks a road's deck in the mask of existing roads.
void mark_existing(const roads::Road& road, const mesh::Heightfield& f, std::vector<std::uint8_t>& existing) {
  roads::for_each_deck_sample(
      road, f, 0.0, [&](int x, int y) { existing[std::size_t(y) * std::size_t(f.width()) + std::size_t(x)] = 1; });
}

// The road's control points cut where its spline runs across an earlier
// road's deck (not at its own ends, which are T junctions): each crossing
// ends one piece in the middle of that deck and starts the next there.
// Control points within a road width of a cut are left out, so the pieces
// arrive without kinks.
std::vector<std::vector<roads::Vec2>> split_at_crossings(const std::vector<roads::Vec2>& points,
                                                         const roads::SplineOptions& options,
                                                         const std::vector<roads::Road>& earlier, double width) {
  if (earlier.empty()) return {points};
  const roads::CatmullRom spline(points, options);
  const auto samples = spline.sample(1.0);
  std::vector<int> owner(samples.size(), -1);
  for (std::size_t k = 0; k < samples.size(); ++k)
    for (std::size_t r = 0; r < earlier.size(); ++r)
      if (roads::deck_contains(earlier[r], samples[k].position[0], samples[k].position[1])) {
        owner[k] = int(r);
        break;
      }
  std::vector<double> cuts;  // arc lengths of the crossings' middles
  for (std::size_t k = 0; k < samples.size();) {
    if (owner[k] < 0) {
      ++k;
      continue;
    }
    std::size_t e = k;
    while (e + 1 < samples.size() && owner[e + 1] == owner[k]) ++e;
    if (k > 0 && e + 1 < samples.size()) cuts.push_back(samples[(k + e) / 2].distance);
    k = e + 1;
  }
  if (cuts.empty()) return {points};
  // Where each control point lies along the spline (they are on it, except end guides).
  std::vector<double> at;
  for (const auto& p : points) {
    double best = 1e300, d = 0;
    for (const auto& s : samples)
      if (const double q = std::hypot(s.position[0] - p[0], s.position[1] - p[1]); q < best) best = q, d = s.distance;
    at.push_back(d);
  }
  std::vector<std::vector<roads::Vec2>> pieces;
  double from = 0.0;
  roads::Vec2 start = spline.at_distance(0.0).position;
  cuts.push_back(spline.length());
  for (double to : cuts) {
    std::vector<roads::Vec2> piece{start};
    for (std::size_t k = 0; k < points.size(); ++k)
      if (at[k] > from + width && at[k] < to - width) piece.push_back(points[k]);
    const roads::Vec2 end = spline.at_distance(to).position;
    piece.push_back(end);
    pieces.push_back(piece);
    from = to, start = end;
  }
  return pieces;
}

}  // namespace

RoadNetwork build_road_network(const WorldSpec& spec, terrain::Terrain& terrain, int tile_quads,
                               const water::Water* water, const std::function<void(double)>& progress) {
  RoadNetwork net;
  if (spec.roads.empty()) return net;
  mesh::Heightfield& f = terrain.heights;
  roads::TileLines lines;
  for (int i = tile_quads; i < f.width() - 1; i += tile_quads) lines.x.push_back(f.x_of(i));
  for (int j = tile_quads; j < f.height() - 1; j += tile_quads) lines.y.push_back(f.y_of(j));
  std::vector<std::uint8_t> existing(f.size(), 0);
  std::vector<std::size_t> road_spec, bridge_spec;  // the spec road each stretch and bridge belongs to
  // Every road is planned and profiled on the uncarved terrain; carving comes once, after all.
  for (std::size_t k = 0; k < spec.roads.size(); ++k) {
    const RoadSpec& rs = spec.roads[k];
    std::vector<roads::Vec2> points;
    roads::SplineOptions spline;
    const std::string name = spec.source + ": /roads/" + std::to_string(k) + " (\"" + rs.name + "\")";
    if (water) check_dry(rs, k, spec.source, f, *water);
    try {
      if (rs.planner == RoadPlanner::manual) {
        points = manual_points(rs, k);
        if (rs.tangent_jitter > 0.0) spline.ends = roads::SplineOptions::Ends::guides;
      } else if (rs.planner == RoadPlanner::astar) {
        roads::PlanCosts c;
        c.max_grade = rs.params.max_grade;
        c.grade_weight = rs.grade_weight;
        c.curvature_weight = rs.curvature_weight;
        c.water_penalty = rs.water_penalty;
        c.reuse_factor = rs.reuse_factor;
        if (rs.water_level) c.water_level = *rs.water_level;
        c.smoothing_m = rs.params.smoothing;
        c.edge_margin = rs.params.width / 2 + rs.params.verge + rs.params.shoulder;
        c.bridge_cost = rs.bridge_cost;
        roads::PlanInputs in{&f, avoid_penalty(rs, terrain), existing, {}, 0};
        if (water && !water->mask.empty())  // the deck over water within its outer half-width and a sample
          in.water = water->mask, in.water_reach = int(std::ceil(rs.params.outer() / f.spacing())) + 1;
        const std::vector<roads::Vec2> through(rs.points.begin(), rs.points.end());
        // 16 headings first; a steep world may need the finer masks to find its switchbacks.
        const std::vector<int> masks = rs.headings ? std::vector<int>{*rs.headings == 16   ? 2
                                                                      : *rs.headings == 32 ? 3
                                                                      : *rs.headings == 48 ? 4
                                                                                           : 5}
                                                   : std::vector<int>{2, 3, 4, 5};
        for (std::size_t m = 0; m < masks.size(); ++m) {
          c.mask = masks[m];
          try {
            points = roads::plan_astar(in, through, c);
            break;
          } catch (const roads::PlanError&) {
            if (m + 1 == masks.size()) throw;
          }
        }
      } else {
        roads::ThesisOptions o;
        o.tile_m = rs.thesis_tile;
        o.max_grade = rs.params.max_grade;
        o.tries = rs.thesis_tries;
        o.seed = std::uint64_t(rs.seed);
        o.width_m = rs.params.width;
        points = roads::plan_thesis(f, rs.points.front(), rs.points.back(), o);
      }
    } catch (const roads::PlanError& e) {
      throw InputError(name + ": cannot be planned: " + e.what());
    }
    // A planned path's corners become curves a road of this width can take (radius at least twice the width).
    if (rs.planner != RoadPlanner::manual) points = roads::ease_tight_turns(std::move(points), 2.0 * rs.params.width);
    roads::RoadParams p = rs.params;
    p.name = rs.name;
    p.planner = planner_name(rs.planner);
    // A road whose end (or start: it is then built from its far end) lies on
    // an earlier road's deck meets that road in a T junction; one that runs
    // across an earlier deck is cut there into two roads, each ending on it.
    auto on_road = [&](const roads::Vec2& q) -> std::optional<std::size_t> {
      for (std::size_t o = 0; o < net.roads.size(); ++o)
        if (roads::deck_contains(net.roads[o], q[0], q[1])) return o;
      return std::nullopt;
    };
    const auto pieces = split_at_crossings(points, spline, net.roads, rs.params.width);
    roads::RoadParts parts;  // the spec road's stretches and bridges so far
    for (std::size_t piece = 0; piece < pieces.size(); ++piece) {
      std::vector<roads::Vec2> pts = pieces[piece];
      roads::SplineOptions so = pieces.size() > 1 ? roads::SplineOptions{} : spline;
      // (With end guides, the road runs between the second and the second-to-last point.)
      const bool guides = so.ends == roads::SplineOptions::Ends::guides;
      std::optional<std::size_t> end_on = on_road(pts[guides ? pts.size() - 2 : pts.size() - 1]);
      if (const auto start_on = on_road(pts[guides ? 1 : 0])) {
        if (end_on)
          throw InputError(name + ": " + (pieces.size() > 1 ? "has a stretch between roads \"" : "starts on road \"") +
                           net.roads[*start_on].params.name + "\" and \"" + net.roads[*end_on].params.name +
                           "\"; a stretch of road may meet another road at one end only (it may cross one road, or end "
                           "on one, but not both: split it in two)");
        std::reverse(pts.begin(), pts.end());
        end_on = start_on;
      }
      try {
        // Over water the road is bridged: stretches on the ground between, each pinned to its bridges' heights.
        const roads::WaterProbe probe = water ? water_probe(f, *water) : roads::WaterProbe{};
        roads::BridgedRoad built = roads::build_bridged_road(
            f, p, pts, lines, so, end_on ? &net.roads[*end_on] : nullptr, water ? &probe : nullptr, parts);
        for (auto& r : built.stretches) {
          mark_existing(r, f, existing);
          net.roads.push_back(std::move(r));
          road_spec.push_back(k);
        }
        for (auto& br : built.bridges) net.bridges.push_back(std::move(br)), bridge_spec.push_back(k);
      } catch (const InputError& e) {
        throw InputError(spec.source + ": /roads/" + std::to_string(k) + ": " + e.what());
      }
    }
    // A road may not cross a bridge, nor a bridge another: junctions on bridges and overpasses are not built.
    auto refuse = [&](const std::string& what, const roads::Vec3& q) {
      throw InputError(spec.source + ": /roads/" + std::to_string(k) + " (\"" + rs.name + "\"): " + what +
                       " cross near (" + tables::doc_number(std::round(q[0])) + ", " +
                       tables::doc_number(std::round(q[1])) +
                       "); a road may not cross a bridge (no junctions on bridges, no overpasses): move it");
    };
    for (std::size_t bi = 0; bi < net.bridges.size(); ++bi) {
      const roads::Bridge& b = net.bridges[bi];
      for (std::size_t ri = 0; ri < net.roads.size(); ++ri)
        if ((bridge_spec[bi] == k || road_spec[ri] == k) && bridge_spec[bi] != road_spec[ri])
          for (const auto& q : b.mesh.positions)
            if (roads::deck_contains(net.roads[ri], q[0], q[1]))
              refuse("road \"" + net.roads[ri].params.name + "\" and " + b.name(), q);
      for (std::size_t bj = 0; bj < bi; ++bj)
        if ((bridge_spec[bi] == k || bridge_spec[bj] == k) && bridge_spec[bi] != bridge_spec[bj])
          for (const auto& q : b.mesh.positions)
            if (roads::mesh_covers(net.bridges[bj].mesh, q[0], q[1]))
              refuse(net.bridges[bj].name() + " and " + b.name(), q);
    }
    if (progress) progress(0.8 * double(k + 1) / double(spec.roads.size()));
  }
  if (!net.bridges.empty()) {  // one sample round too: densities and the preview are bilinear between samples
    std::vector<std::uint8_t> under(f.size(), 0);
    for (const auto& b : net.bridges)
      roads::for_each_sample_under(
          b.mesh, f, 0.0, [&](int i, int j) { under[std::size_t(j) * std::size_t(f.width()) + std::size_t(i)] = 1; });
    mesh::grow_mask(under, f.width(), f.height(), 1);
    net.under_bridges = std::move(under);
  }
  net.distance = roads::carve_roads(f, net.roads);
  net.mask = roads::road_mask(f, net.distance);
  std::vector<std::vector<std::array<double, 3>>> loops;
  for (const auto& r : net.roads) {
    auto& loop = loops.emplace_back();
    for (const auto& p : r.outline.points)
      loop.push_back({(p[0] - f.origin_x()) / f.spacing(), (p[1] - f.origin_y()) / f.spacing(), p[2]});
  }
  net.holes = mesh::Holes(std::move(loops));
  if (progress) progress(1.0);
  return net;
}

}  // namespace worldsmith::pipeline
