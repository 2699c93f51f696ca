#include "roads/bridge.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mesh/error.h"
#include "mesh/tin.h"
#include "roads/profile.h"

namespace worldsmith::roads {

namespace {

std::string where(Vec2 p) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << "(" << p[0] << ", " << p[1] << ")";
  return s.str();
}

std::string metres(double v) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << v << " m";
  return s.str();
}

// Builds the mesh face group by face group: each group has vertices of its
// own, so the edges between groups stay sharp, and smooth normals within.
struct MeshBuilder {
  RoadMesh& m;
  double ox, oy;
  std::size_t group_start = 0;
  std::uint32_t add(const Vec3& p, float u, float v) {
    m.positions.push_back(on_outline_grid(p, ox, oy));
    m.uvs.push_back({u, v});
    return std::uint32_t(m.positions.size() - 1);
  }
  void tri(std::uint32_t a, std::uint32_t b, std::uint32_t c) { m.triangles.push_back({a, b, c}); }
  // Area-weighted normals of the triangles since the last call, onto their vertices.
  void close_group(std::size_t first_triangle) {
    std::vector<Vec3> acc(m.positions.size() - group_start, Vec3{0, 0, 0});
    for (std::size_t t = first_triangle; t < m.triangles.size(); ++t) {
      const auto& f = m.triangles[t];
      const Vec3 &a = m.positions[f[0]], &b = m.positions[f[1]], &c = m.positions[f[2]];
      const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const Vec3 n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      for (auto i : f)
        for (int d = 0; d < 3; ++d) acc[i - group_start][std::size_t(d)] += n[std::size_t(d)];
    }
    for (const auto& n : acc) {
      const double l = std::hypot(n[0], n[1], n[2]);
      m.normals.push_back(l > 0 ? std::array<float, 3>{float(n[0] / l), float(n[1] / l), float(n[2] / l)}
                                : std::array<float, 3>{0, 0, 1});
    }
    group_start = m.positions.size();
  }
};

// Triangles between two polylines P (one station) and Q (the next), each with
// a parameter increasing along it: outward when the polylines run round the
// cross-section counter-clockwise seen looking back along the road.
void zip(MeshBuilder& b, const std::vector<std::uint32_t>& P, const std::vector<double>& p,
         const std::vector<std::uint32_t>& Q, const std::vector<double>& q) {
  std::size_t i = 0, j = 0;
  while (i + 1 < P.size() || j + 1 < Q.size()) {
    if (i + 1 < P.size() && (j + 1 == Q.size() || p[i + 1] <= q[j + 1]))
      b.tri(P[i], P[i + 1], Q[j]), ++i;
    else
      b.tri(P[i], Q[j + 1], Q[j]), ++j;
  }
}

// One cross-section of the bridge: the deck's top from its left outer edge to
// its right one, then the right parapet, the underside and the left parapet.
struct Ring {
  Vec2 centre, normal;  // the crown's position, and left
  double v = 0;         // metres along the road
  std::vector<Vec3> top;
  std::vector<double> lateral;  // of each top point, positive left
  std::array<Vec3, 6> rest;     // right parapet inner top, outer top; underside right, left; left parapet outer, inner
};

Ring make_ring(const RoadParams& p, Vec2 c, Vec2 t, double v, double crown_z, double e, std::vector<Vec3> top = {}) {
  Ring r;
  r.centre = c;
  r.normal = {-t[1], t[0]};
  r.v = v;
  const double H = p.outer();
  auto at = [&](double l, double z) { return Vec3{c[0] + r.normal[0] * l, c[1] + r.normal[1] * l, z}; };
  if (top.empty()) {
    std::vector<double> ls{H, p.width / 2, 0.0, -p.width / 2, -H};
    if (!(p.verge > 0.0)) ls = {H, 0.0, -H};
    for (double l : ls) top.push_back(at(l, deck_height(p, crown_z, l, e)));
  }
  r.top = std::move(top);
  for (const auto& q : r.top) r.lateral.push_back((q[0] - c[0]) * r.normal[0] + (q[1] - c[1]) * r.normal[1]);
  const Vec3 &L = r.top.front(), &R = r.top.back();
  const double W = H + kParapetWidth, under = crown_z - p.bridge_thickness;
  r.rest = {Vec3{R[0], R[1], R[2] + kParapetHeight},
            at(-W, R[2] + kParapetHeight),
            at(-W, under),
            at(W, under),
            at(W, L[2] + kParapetHeight),
            Vec3{L[0], L[1], L[2] + kParapetHeight}};
  return r;
}

// The end cap of a road, from its left corner to its right one.
std::vector<Vec3> end_cap(const Road& r) {
  const DeckOutline& o = r.outline;
  const double last = double(r.sections.size() - 1);
  std::size_t a = o.points.size(), b = o.points.size();
  for (std::size_t k = 0; k < o.points.size(); ++k) {
    if (o.side[k] == 1 && o.section[k] == last) a = k;
    if (o.side[k] == -1 && o.section[k] == last && b == o.points.size()) b = k;
  }
  if (a >= b || b == o.points.size()) throw std::logic_error("bridge: road \"" + r.params.name + "\" has no end cap");
  return {o.points.begin() + std::ptrdiff_t(a), o.points.begin() + std::ptrdiff_t(b) + 1};
}

// The start cap of a road, from its left corner to its right one.
std::vector<Vec3> start_cap(const Road& r) {
  const DeckOutline& o = r.outline;
  std::size_t b = o.points.size();
  for (std::size_t k = 0; k < o.points.size(); ++k)
    if (o.side[k] == -1 && o.section[k] == 0.0) b = k;
  if (b == o.points.size()) throw std::logic_error("bridge: road \"" + r.params.name + "\" has no start cap");
  std::vector<Vec3> cap(o.points.begin() + std::ptrdiff_t(b), o.points.end());
  cap.push_back(o.points.front());
  std::reverse(cap.begin(), cap.end());
  return cap;
}

// The faces along the bridge, ring to ring: the top zipped by lateral (u
// across 0 at the right edge .. 1 at the left), and each other side of the
// cross-section a strip (u metres across it); each a group of its own.
void along(MeshBuilder& b, const std::vector<Ring>& rings, double H) {
  {
    const std::size_t t0 = b.m.triangles.size();
    std::vector<std::vector<std::uint32_t>> ids(rings.size());
    std::vector<std::vector<double>> par(rings.size());
    for (std::size_t i = 0; i < rings.size(); ++i)
      for (std::size_t k = 0; k < rings[i].top.size(); ++k) {
        const double l = rings[i].lateral[k];
        ids[i].push_back(b.add(rings[i].top[k], float(std::clamp(0.5 + l / (2 * H), 0.0, 1.0)), float(rings[i].v)));
        par[i].push_back(-l);
      }
    for (std::size_t i = 0; i + 1 < rings.size(); ++i) zip(b, ids[i], par[i], ids[i + 1], par[i + 1]);
    b.close_group(t0);
  }
  auto edge = [](const Ring& r, std::size_t k) {  // round the rest of the ring, right corner to left corner
    return k == 0 ? r.top.back() : k == 7 ? r.top.front() : r.rest[k - 1];
  };
  for (std::size_t k = 0; k < 7; ++k) {
    const std::size_t t0 = b.m.triangles.size();
    std::vector<std::array<std::uint32_t, 2>> ids;
    for (const Ring& r : rings) {
      const Vec3 p = edge(r, k), q = edge(r, k + 1);
      const float w = float(std::hypot(q[0] - p[0], q[1] - p[1], q[2] - p[2]));
      ids.push_back({b.add(p, 0, float(r.v)), b.add(q, w, float(r.v))});
    }
    for (std::size_t i = 0; i + 1 < ids.size(); ++i) {
      b.tri(ids[i][0], ids[i][1], ids[i + 1][1]);
      b.tri(ids[i][0], ids[i + 1][1], ids[i + 1][0]);
    }
    b.close_group(t0);
  }
}

// A ring's end face; `forward` when the outside is ahead (the bridge's far end).
void end_face(MeshBuilder& b, const Ring& r, bool forward) {
  std::vector<Vec3> ring = r.top;
  ring.insert(ring.end(), r.rest.begin(), r.rest.end());
  std::vector<std::array<double, 2>> flat;
  for (const auto& p : ring)
    flat.push_back({(p[0] - r.centre[0]) * r.normal[0] + (p[1] - r.centre[1]) * r.normal[1], p[2]});
  const std::vector<std::vector<std::array<double, 2>>> rings{flat};
  const mesh::PolygonMesh pm = mesh::triangulate_polygon(rings);
  // The polygon's points are the ring's, in the plane (lateral, z).
  std::vector<std::uint32_t> id;
  const std::size_t t0 = b.m.triangles.size();
  for (const auto& q : pm.points) {
    std::size_t k = 0;
    double best = 1e300;
    for (std::size_t i = 0; i < flat.size(); ++i)
      if (const double d = std::hypot(flat[i][0] - q[0], flat[i][1] - q[1]); d < best) best = d, k = i;
    id.push_back(b.add(ring[k], float(q[0]), float(q[1])));
  }
  // Counter-clockwise in (lateral, z) faces forward along the road (the lateral is to the left).
  for (const auto& t : pm.triangles)
    if (forward)
      b.tri(id[t[0]], id[t[1]], id[t[2]]);
    else
      b.tri(id[t[0]], id[t[2]], id[t[1]]);
  b.close_group(t0);
}

// A pier: a box under the deck, its base corners counter-clockwise from above.
void pier(MeshBuilder& b, const std::array<Vec2, 4>& base, double bottom, double top) {
  std::array<Vec3, 4> lo, hi;
  for (std::size_t k = 0; k < 4; ++k) lo[k] = {base[k][0], base[k][1], bottom}, hi[k] = {base[k][0], base[k][1], top};
  auto quad = [&](const Vec3& p, const Vec3& q, const Vec3& r, const Vec3& s) {  // counter-clockwise from outside
    const std::size_t t0 = b.m.triangles.size();
    const float w = float(std::hypot(q[0] - p[0], q[1] - p[1], q[2] - p[2]));
    const float h = float(std::hypot(s[0] - p[0], s[1] - p[1], s[2] - p[2]));
    const auto a = b.add(p, 0, 0), c = b.add(q, w, 0), d = b.add(r, w, h), e = b.add(s, 0, h);
    b.tri(a, c, d);
    b.tri(a, d, e);
    b.close_group(t0);
  };
  for (std::size_t k = 0; k < 4; ++k) quad(lo[k], lo[(k + 1) % 4], hi[(k + 1) % 4], hi[k]);
  quad(hi[0], hi[1], hi[2], hi[3]);
  quad(lo[0], lo[3], lo[2], lo[1]);
}

}  // namespace

double BridgePlan::deck_z(const BridgeSpan& span, double s) const {
  const double f = std::clamp(s / spacing, 0.0, double(crown.size() - 1));
  const std::size_t k = std::min(std::size_t(f), crown.size() - 2);
  const double profile = crown[k] + (crown[k + 1] - crown[k]) * (f - double(k));
  const double t = span.to > span.from ? std::clamp((s - span.from) / (span.to - span.from), 0.0, 1.0) : 0.0;
  return std::max(span.from_z + (span.to_z - span.from_z) * t, profile);
}

BridgePlan plan_bridges(const mesh::Heightfield& ground, const RoadParams& params,
                        const std::vector<Vec2>& control_points, SplineOptions spline_options,
                        const WaterProbe& water) {
  BridgePlan plan;
  const std::string name = "road \"" + params.name + "\"";
  const CatmullRom spline(control_points, spline_options);
  const double length = spline.length();
  const int n = std::max(1, int(std::ceil(length / ground.spacing())));
  plan.spacing = length / n;
  const double deck_r = params.outer() + ground.spacing();
  const double reach_r = params.outer() + params.strength * params.shoulder + ground.spacing();
  std::vector<Vec2> at(std::size_t(n) + 1);
  std::vector<std::optional<double>> deck(at.size());
  std::vector<char> near(at.size());
  bool any = false;
  for (int k = 0; k <= n; ++k) {
    at[std::size_t(k)] = spline.at_distance(k == n ? length : k * plan.spacing).position;
    const Vec2 p = at[std::size_t(k)];
    deck[std::size_t(k)] = water(p[0], p[1], deck_r);
    near[std::size_t(k)] = deck[std::size_t(k)] || water(p[0], p[1], reach_r);
    any = any || deck[std::size_t(k)];
  }
  if (!any) return plan;
  if (deck.front() || deck.back())
    throw InputError(name + ": its " + (deck.front() ? "start " + where(at.front()) : "end " + where(at.back())) +
                     " lies over water, where no bridge can begin; move it to dry ground");
  // Runs of deck over water, reaching on while the shoulders are wet, not past the road's own ends.
  struct Run {
    int a, b;
  };
  std::vector<Run> runs;
  for (int k = 1; k < n; ++k) {
    if (!deck[std::size_t(k)]) continue;
    int a = k - 1, b = k;
    while (b + 1 < n && deck[std::size_t(b + 1)]) ++b;
    k = b;
    ++b;
    while (a > 1 && near[std::size_t(a)]) --a;
    while (b < n - 1 && near[std::size_t(b)]) ++b;
    const double gap = std::max(20.0, 4.0 * 2.0 * params.outer());
    if (!runs.empty() && (a - runs.back().b) * plan.spacing < gap)
      runs.back().b = b;
    else
      runs.push_back({a, b});
  }
  std::vector<double> z0(at.size());
  for (std::size_t k = 0; k < at.size(); ++k) z0[k] = ground_height(ground, at[k][0], at[k][1]);
  plan.crown = road_profile(z0, plan.spacing, params.max_grade, params.smoothing);
  for (const Run& r : runs) {
    BridgeSpan s;
    s.from = r.a * plan.spacing;
    s.to = r.b * plan.spacing;
    s.water_level = -1e300;
    for (int k = r.a; k <= r.b; ++k)
      if (deck[std::size_t(k)]) s.water_level = std::max(s.water_level, *deck[std::size_t(k)]);
    if (s.to - s.from > params.bridge_max_length)
      throw InputError(name + ": crosses water near " + where(at[std::size_t((r.a + r.b) / 2)]) + " on a bridge of " +
                       metres(s.to - s.from) + ", longer than its bridge_max_length of " +
                       metres(params.bridge_max_length) + "; move its points or raise the limit");
    const double need = s.water_level + params.bridge_clearance + params.bridge_thickness;
    for (int k = r.a; k <= r.b; ++k) plan.crown[std::size_t(k)] = std::max(plan.crown[std::size_t(k)], need);
    plan.spans.push_back(s);
  }
  // Ramps to the raised decks within the grade limit (a hair under it, so the stretches' pinned ends agree).
  const double step = params.max_grade * plan.spacing * (1.0 - 1e-9);
  for (std::size_t k = 1; k < plan.crown.size(); ++k) plan.crown[k] = std::max(plan.crown[k], plan.crown[k - 1] - step);
  for (std::size_t k = plan.crown.size() - 1; k-- > 0;)
    plan.crown[k] = std::max(plan.crown[k], plan.crown[k + 1] - step);
  for (std::size_t i = 0; i < plan.spans.size(); ++i) {
    BridgeSpan& s = plan.spans[i];
    s.from_z = plan.crown[std::size_t(runs[i].a)];
    s.to_z = plan.crown[std::size_t(runs[i].b)];
  }
  return plan;
}

Bridge build_bridge(const mesh::Heightfield& ground, const RoadParams& params, const std::vector<Vec2>& control_points,
                    SplineOptions spline_options, const BridgePlan& plan, std::size_t index, const Road& before,
                    const Road& after) {
  const CatmullRom spline(control_points, spline_options);
  const BridgeSpan& span = plan.spans[index];
  Bridge br;
  br.span = span;
  br.length = span.to - span.from;
  br.start = before.centerline.back();
  br.end = after.centerline.front();
  MeshBuilder b{br.mesh, ground.origin_x(), ground.origin_y()};
  const double H = params.outer();
  const double e0 = before.superelevation.empty() ? 0.0 : before.superelevation.back();
  const double e1 = after.superelevation.empty() ? 0.0 : after.superelevation.front();
  const int n = std::max(2, int(std::ceil(br.length / 2.0)));
  std::vector<Ring> rings;
  br.clearance = 1e300;
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n, s = i == n ? span.to : span.from + t * br.length;
    const SplineSample q = spline.at_distance(s);
    const double z = i == 0 ? span.from_z : i == n ? span.to_z : plan.deck_z(span, s);
    std::vector<Vec3> top;
    if (i == 0) top = end_cap(before);
    if (i == n) top = start_cap(after);
    rings.push_back(make_ring(params, q.position, q.tangent, s, z, e0 + (e1 - e0) * t, std::move(top)));
    br.clearance = std::min(br.clearance, z - params.bridge_thickness - span.water_level);
  }
  end_face(b, rings.front(), false);
  along(b, rings, H);
  end_face(b, rings.back(), true);
  // Piers, evenly spaced, where the ground lies well below the underside.
  const int piers = int(std::ceil(br.length / params.bridge_pier_spacing)) - 1;
  for (int k = 1; k <= piers; ++k) {
    const double s = span.from + br.length * k / (piers + 1);
    const SplineSample q = spline.at_distance(s);
    const Vec2 t = q.tangent, nl = q.normal;
    const double along = 0.5, across = std::max(1.0, 0.6 * H);
    std::array<Vec2, 4> base;
    const std::array<std::array<double, 2>, 4> corners{
        {{-along, -across}, {along, -across}, {along, across}, {-along, across}}};
    double lowest = 1e300;
    for (std::size_t c = 0; c < 4; ++c) {
      base[c] = {q.position[0] + t[0] * corners[c][0] + nl[0] * corners[c][1],
                 q.position[1] + t[1] * corners[c][0] + nl[1] * corners[c][1]};
      lowest = std::min(lowest, ground_height(ground, base[c][0], base[c][1]));
    }
    // A bearing's gap under the deck, so the pier and the deck are separate solids that do not touch.
    const double top = plan.deck_z(span, s) - params.bridge_thickness - 0.02;
    if (lowest > top - 0.5) continue;
    pier(b, base, lowest - 1.0, top);
    ++br.piers;
  }
  return br;
}

BridgedRoad build_bridged_road(const mesh::Heightfield& ground, const RoadParams& params,
                               const std::vector<Vec2>& control_points, const TileLines& lines, SplineOptions spline,
                               Road* end_on, const WaterProbe* water, RoadParts& parts) {
  BridgedRoad out;
  const BridgePlan plan = water ? plan_bridges(ground, params, control_points, spline, *water) : BridgePlan{};
  for (std::size_t b = 0; b <= plan.spans.size(); ++b) {
    Stretch st;
    if (b > 0) st.from = plan.spans[b - 1].to, st.from_z = plan.spans[b - 1].to_z;
    if (b < plan.spans.size()) st.to = plan.spans[b].from, st.to_z = plan.spans[b].from_z;
    RoadParams p = params;
    if (parts.stretches++ > 0) p.name = params.name + "#" + std::to_string(parts.stretches);
    out.stretches.push_back(
        build_road(ground, p, control_points, lines, 0.02, spline, b == plan.spans.size() ? end_on : nullptr, st));
  }
  for (std::size_t b = 0; b < plan.spans.size(); ++b) {
    Bridge br = build_bridge(ground, params, control_points, spline, plan, b, out.stretches[b], out.stretches[b + 1]);
    br.road = params.name;
    br.number = ++parts.bridges;
    out.bridges.push_back(std::move(br));
  }
  return out;
}

}  // namespace worldsmith::roads
