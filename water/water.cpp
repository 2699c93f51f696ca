#include "water/water.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <unordered_map>

#include "mesh/error.h"
#include "roads/road.h"

namespace worldsmith::water {

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// A depression: 8-connected samples below their spill height.
struct Depression {
  std::vector<std::uint32_t> cells;
  double level = 0.0, depth = 0.0;
};

std::vector<Depression> depressions(std::span<const float> h, const terrain::FilledSurface& filled, int w, int ht) {
  const std::size_t n = h.size();
  std::vector<std::uint8_t> seen(n, 0);
  std::vector<Depression> out;
  std::vector<std::uint32_t> todo;
  for (std::size_t s0 = 0; s0 < n; ++s0) {
    if (seen[s0] || !filled.raised(s0)) continue;
    Depression d;
    d.level = std::numeric_limits<double>::max();
    todo.push_back(std::uint32_t(s0)), seen[s0] = 1;
    while (!todo.empty()) {
      const std::uint32_t c = todo.back();
      todo.pop_back();
      d.cells.push_back(c);
      d.level = std::min(d.level, double(filled.level(c)));  // the spill height (nested pits that touch: the lower)
      d.depth = std::max(d.depth, double(filled.level(c)) - double(h[c]));
      const int cx = int(c % std::uint32_t(w)), cy = int(c / std::uint32_t(w));
      for (int k = 0; k < 8; ++k) {
        const int x = cx + terrain::kD8x[k], y = cy + terrain::kD8y[k];
        if (x < 0 || y < 0 || x >= w || y >= ht) continue;
        const std::size_t m = std::size_t(y) * std::size_t(w) + std::size_t(x);
        if (!seen[m] && filled.raised(m)) seen[m] = 1, todo.push_back(std::uint32_t(m));
      }
    }
    std::sort(d.cells.begin(), d.cells.end());
    out.push_back(std::move(d));
  }
  return out;
}

// Closed rings where `f` crosses zero, water (f < 0) on their left: outer
// rings counter-clockwise, holes clockwise. f is given on the samples of
// `box` (x0..x1, y0..y1 inclusive, sample units); one sample round it, f is
// `outside`, or without one, f of the nearest sample of the box.
std::vector<std::vector<Vec2>> contour(const std::function<double(int, int)>& f, mesh::Rect box,
                                       std::optional<double> outside) {
  // Corners: the box grown by one sample all round, so every ring closes.
  const int x0 = box.x0 - 1, y0 = box.y0 - 1, pw = box.x1 - box.x0 + 3, ph = box.y1 - box.y0 + 3;
  std::vector<double> v(std::size_t(pw) * std::size_t(ph));
  for (int j = y0; j < y0 + ph; ++j)
    for (int i = x0; i < x0 + pw; ++i) {
      const bool inside = i >= box.x0 && i <= box.x1 && j >= box.y0 && j <= box.y1;
      v[std::size_t(j - y0) * std::size_t(pw) + std::size_t(i - x0)] =
          inside || !outside ? f(std::clamp(i, box.x0, box.x1), std::clamp(j, box.y0, box.y1)) : *outside;
    }
  auto at = [&](int i, int j) { return v[std::size_t(j) * std::size_t(pw) + std::size_t(i)]; };
  // Edge keys: 2 (j pw + i) for the edge east of corner (i, j), + 1 for the edge north of it.
  std::unordered_map<std::uint64_t, std::pair<std::uint64_t, Vec2>> next;  // from edge -> (to edge, to point)
  std::unordered_map<std::uint64_t, Vec2> point;
  for (int j = 0; j + 1 < ph; ++j)
    for (int i = 0; i + 1 < pw; ++i) {
      const int ci[4] = {i, i + 1, i + 1, i}, cj[4] = {j, j, j + 1, j + 1};  // counter-clockwise
      const std::uint64_t base = 2 * (std::uint64_t(j) * std::uint64_t(pw) + std::uint64_t(i));
      const std::uint64_t edge[4] = {base, 2 * (std::uint64_t(j) * std::uint64_t(pw) + std::uint64_t(i + 1)) + 1,
                                     2 * (std::uint64_t(j + 1) * std::uint64_t(pw) + std::uint64_t(i)), base + 1};
      double fv[4];
      bool in[4];
      int count = 0;
      for (int k = 0; k < 4; ++k) fv[k] = at(ci[k], cj[k]), in[k] = fv[k] < 0, count += in[k];
      if (count == 0 || count == 4) continue;
      struct Crossing {
        std::uint64_t edge;
        Vec2 p;
        bool leaving;  // from water to dry, counter-clockwise round the cell
      };
      std::vector<Crossing> c;
      for (int k = 0; k < 4; ++k) {
        const int l = (k + 1) % 4;
        if (in[k] == in[l]) continue;
        // Kept off the corners, so that no two crossings come closer than the
        // position grid of the files can tell apart.
        const double t = std::clamp(fv[k] / (fv[k] - fv[l]), 1.0 / 32, 1 - 1.0 / 32);
        const Vec2 p{x0 + ci[k] + t * (ci[l] - ci[k]), y0 + cj[k] + t * (cj[l] - cj[k])};
        c.push_back({edge[k], p, in[k]});
      }
      // Pair each leaving crossing with the entering one after it (a saddle
      // whose centre is water: the water joins) or before it (it does not).
      const bool joined = c.size() == 4 && (fv[0] + fv[1] + fv[2] + fv[3]) < 0;
      for (std::size_t a = 0; a < c.size(); ++a) {
        if (!c[a].leaving) continue;
        const std::size_t b = joined ? (a + 1) % c.size() : (a + c.size() - 1) % c.size();
        next[c[a].edge] = {c[b].edge, c[b].p};
        point[c[a].edge] = c[a].p;
      }
    }
  std::vector<std::vector<Vec2>> rings;
  std::vector<std::uint64_t> starts;
  for (const auto& [e, to] : next) starts.push_back(e);
  std::sort(starts.begin(), starts.end());  // the same rings, starting at the same points, on every run
  std::unordered_map<std::uint64_t, bool> used;
  for (std::uint64_t s : starts) {
    if (used[s]) continue;
    std::vector<Vec2> ring;
    for (std::uint64_t e = s; !used[e];) {
      used[e] = true;
      ring.push_back(point[e]);
      const auto it = next.find(e);
      if (it == next.end()) break;
      e = it->second.first;
    }
    if (ring.size() >= 3) rings.push_back(std::move(ring));
  }
  return rings;
}

double hydraulic(double coefficient, double exponent, double q) { return coefficient * std::pow(q, exponent); }

}  // namespace

double signed_area(const std::vector<Vec2>& ring) {
  double a = 0.0;
  for (std::size_t k = 0; k < ring.size(); ++k) {
    const Vec2& p = ring[k];
    const Vec2& q = ring[(k + 1) % ring.size()];
    a += p[0] * q[1] - q[0] * p[1];
  }
  return a / 2;
}

const Water::Wet* Water::at(std::size_t sample) const {
  const auto it =
      std::lower_bound(wet.begin(), wet.end(), sample, [](const Wet& e, std::size_t s) { return e.sample < s; });
  return it != wet.end() && it->sample == sample ? &*it : nullptr;
}

const char* end_name(River::End end) {
  switch (end) {
    case River::End::edge:
      return "edge";
    case River::End::lake:
      return "lake";
    case River::End::sea:
      return "sea";
    case River::End::river:
      return "river";
  }
  return "edge";
}

Water build_water(mesh::Heightfield& heights, const WaterParams& p, terrain::SurfaceDrainage surface) {
  Water out;
  const int w = heights.width(), ht = heights.height();
  const std::size_t n = heights.size();
  if (w < 3 || ht < 3) return out;
  const double spacing = heights.spacing(), cell_area = spacing * spacing;
  if (surface.drainage.size() != heights.size())
    surface = terrain::drain_surface_in_place(heights.data(), w, ht, spacing);
  const auto& filled = surface.filled;
  const terrain::Drainage& d = surface.drainage;
  std::span<float> h = heights.data();
  auto world = [&](std::size_t k) {
    return Vec2{heights.origin_x() + double(k % std::size_t(w)) * spacing,
                heights.origin_y() + double(k / std::size_t(w)) * spacing};
  };

  // What each sample is under, a byte a sample (a big world's water is its
  // build's peak); which lake, from the lakes' sorted cells where asked.
  enum : std::uint8_t { kDry, kSea, kLake };
  std::vector<std::uint8_t> under(n, kDry);
  std::vector<std::vector<std::uint32_t>> lake_cells;  // sorted; the sea's are not kept
  auto lake_at = [&](std::uint32_t c) {
    if (under[c] == kSea) return 0;
    for (std::size_t l = 0; l < lake_cells.size(); ++l)
      if (std::binary_search(lake_cells[l].begin(), lake_cells[l].end(), c)) return int(l);
    return -1;
  };

  // The sea: ground below sea level reached from the world's edge.
  if (p.sea_level) {
    Lake sea;
    sea.sea = true, sea.level = *p.sea_level;
    std::vector<std::uint32_t> todo;
    auto visit = [&](int x, int y) {
      const std::size_t k = std::size_t(y) * std::size_t(w) + std::size_t(x);
      if (under[k] == kDry && double(h[k]) < sea.level) under[k] = kSea, todo.push_back(std::uint32_t(k));
    };
    for (int i = 0; i < w; ++i) visit(i, 0), visit(i, ht - 1);
    for (int j = 0; j < ht; ++j) visit(0, j), visit(w - 1, j);
    while (!todo.empty()) {
      const std::uint32_t c = todo.back();
      todo.pop_back();
      sea.area += cell_area, sea.max_depth = std::max(sea.max_depth, sea.level - double(h[c]));
      const int cx = int(c % std::uint32_t(w)), cy = int(c / std::uint32_t(w));
      for (int k = 0; k < 4; ++k) {
        const int x = cx + terrain::kD8x[k], y = cy + terrain::kD8y[k];
        if (x >= 0 && y >= 0 && x < w && y < ht) visit(x, y);
      }
    }
    if (sea.area > 0) out.lakes.push_back(sea);
  }

  // Declared lakes: each region of ground below the level, 4-connected to a seed, one lake.
  lake_cells.resize(out.lakes.size());
  for (const auto& decl : p.declared)
    for (std::uint32_t seed : decl.seeds) {
      if (seed >= n || under[seed] != kDry || !(double(h[seed]) < decl.level)) continue;
      Lake lake;
      lake.level = decl.level;
      std::vector<std::uint32_t> cells, todo{seed};
      under[seed] = kLake;
      while (!todo.empty()) {
        const std::uint32_t c = todo.back();
        todo.pop_back();
        cells.push_back(c);
        lake.max_depth = std::max(lake.max_depth, lake.level - double(h[c]));
        const int cx = int(c % std::uint32_t(w)), cy = int(c / std::uint32_t(w));
        if (cx == 0 || cy == 0 || cx == w - 1 || cy == ht - 1) {
          const Vec2 at = world(c);
          char msg[160];
          std::snprintf(msg, sizeof msg, ": a lake at %.2f m would run off the world's edge at (%.0f, %.0f)",
                        decl.level, at[0], at[1]);
          throw InputError(decl.source + msg + ": the ground is lower all the way there; lower the level");
        }
        for (int k = 0; k < 4; ++k) {
          const std::size_t m =
              std::size_t(cy + terrain::kD8y[k]) * std::size_t(w) + std::size_t(cx + terrain::kD8x[k]);
          if (under[m] == kDry && double(h[m]) < lake.level) under[m] = kLake, todo.push_back(std::uint32_t(m));
        }
      }
      std::sort(cells.begin(), cells.end());
      lake.area = double(cells.size()) * cell_area;
      out.lakes.push_back(lake);
      lake_cells.push_back(std::move(cells));
    }

  // Lakes in the large, deep depressions outside those; the rest filled to their spill level.
  for (Depression& dep : depressions(h, filled, w, ht)) {
    if (std::any_of(dep.cells.begin(), dep.cells.end(), [&](std::uint32_t c) { return under[c] != kDry; })) continue;
    const double area = double(dep.cells.size()) * cell_area;
    if (area >= p.lake_min_area && dep.depth >= p.lake_min_depth) {
      Lake lake;
      lake.level = dep.level, lake.area = area, lake.max_depth = dep.depth;
      for (std::uint32_t c : dep.cells) under[c] = kLake;
      out.lakes.push_back(lake);
      lake_cells.push_back(std::move(dep.cells));
    } else {
      ++out.filled_pits;
      for (std::uint32_t c : dep.cells) {
        const float level = filled.level(c);
        out.filled_volume += (double(level) - h[c]) * cell_area, h[c] = level;
      }
    }
  }

  // Rivers: the channels (enough drainage, not in a lake), each from a source
  // down to where it meets a larger one, a lake, the sea or the edge.
  auto channel = [&](std::size_t k) { return d.area(k) >= p.river_min_area && under[k] == kDry; };
  // The tables below are the channels' alone, in index order, not world-sized:
  // a big world's water is its build's peak.
  std::vector<std::uint32_t> channels;
  for (std::size_t k = 0; k < n; ++k)
    if (channel(k)) channels.push_back(std::uint32_t(k));
  auto slot = [&](std::uint32_t c) {
    return std::size_t(std::lower_bound(channels.begin(), channels.end(), c) - channels.begin());
  };
  // Each channel's largest donor (ties: the lower index, seen first): among the
  // channels, and among the lake cells for the few channels a lake drains into.
  // A channel's receiver outside a lake drains more, so it is a channel too.
  std::vector<std::uint32_t> main_donor(channels.size(), kNone);
  std::map<std::uint32_t, std::uint32_t> lake_donor;
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t r = d.receiver(k);
    if (r == k) continue;
    if (channel(k)) {
      if (under[r] != kDry) continue;
      std::uint32_t& best = main_donor[slot(r)];
      if (best == kNone || d.area(k) > d.area(best)) best = std::uint32_t(k);
    } else if (under[k] != kDry && channel(r)) {
      const auto [at, first] = lake_donor.try_emplace(r, std::uint32_t(k));
      if (!first && d.area(k) > d.area(at->second)) at->second = std::uint32_t(k);
    }
  }
  struct Path {
    std::vector<std::uint32_t> cells;
    River::End end = River::End::edge;
    std::uint32_t mouth = kNone;  // the cell of the lake or river it ends in
  };
  std::vector<Path> paths;
  std::vector<std::uint32_t> owner(channels.size(), kNone);
  for (std::size_t at = 0; at < channels.size(); ++at) {
    const std::uint32_t s = channels[at];
    if (main_donor[at] != kNone) continue;
    Path path;
    if (const auto l = lake_donor.find(s); l != lake_donor.end())
      path.cells.push_back(l->second);  // leaving a lake: start in it
    for (std::uint32_t c = s;;) {
      path.cells.push_back(c);
      owner[slot(c)] = std::uint32_t(paths.size());
      const std::uint32_t r = d.receiver(c);
      if (r == c) break;
      if (under[r] != kDry) {
        path.end = under[r] == kSea ? River::End::sea : River::End::lake;
        path.cells.push_back(r), path.mouth = r;
        break;
      }
      if (main_donor[slot(r)] != c) {
        path.end = River::End::river;
        path.cells.push_back(r), path.mouth = r;
        break;
      }
      c = r;
    }
    paths.push_back(std::move(path));
  }

  // Centerlines: centripetal Catmull-Rom through every few cells of the path;
  // the water surface follows the filled ground, never rising, never above the banks.
  out.rivers.resize(paths.size());
  // Each river after the one it flows into, so a tributary can end at its river's surface.
  std::vector<std::size_t> order;
  std::vector<char> placed(paths.size(), 0);
  for (std::size_t k = 0; k < paths.size(); ++k) {
    std::vector<std::size_t> chain;  // k, the river it joins, that one's, ... (the drainage has no cycles)
    for (std::size_t r = k; !placed[r]; r = owner[slot(paths[r].mouth)]) {
      chain.push_back(r), placed[r] = 1;
      if (paths[r].end != River::End::river) break;
    }
    order.insert(order.end(), chain.rbegin(), chain.rend());
  }
  const double bank = 1.0;  // the ground rises at most this steeply from the water's edge (rise over run)
  for (std::size_t k : order) {
    const Path& path = paths[k];
    River& river = out.rivers[k];
    river.end = path.end;
    if (path.end == River::End::lake || path.end == River::End::sea)
      river.into = lake_at(path.mouth);
    else if (path.end == River::End::river)
      river.into = int(owner[slot(path.mouth)]);
    const int stride = std::max(1, int(std::lround(6.0 / spacing)));
    std::vector<Vec2> control;
    std::vector<double> along{0.0};  // path length at each cell
    for (std::size_t c = 0; c < path.cells.size(); ++c) {
      if (c > 0) {
        const Vec2 a = world(path.cells[c - 1]), b = world(path.cells[c]);
        along.push_back(along.back() + std::hypot(b[0] - a[0], b[1] - a[1]));
      }
      if (c % std::size_t(stride) == 0 || c + 1 == path.cells.size()) control.push_back(world(path.cells[c]));
    }
    if (control.size() < 2) control.insert(control.begin(), world(path.cells.front()));
    // A D8 path may double back within a few cells; a centerline through such
    // a corner turns more than a ribbon of any width can follow. Corners
    // sharper than a right angle are cut.
    for (bool cut = true; cut && control.size() > 2;) {
      cut = false;
      for (std::size_t c = 1; c + 1 < control.size(); ++c) {
        const Vec2 u{control[c][0] - control[c - 1][0], control[c][1] - control[c - 1][1]};
        const Vec2 v{control[c + 1][0] - control[c][0], control[c + 1][1] - control[c][1]};
        if (u[0] * v[0] + u[1] * v[1] < 0) {
          control.erase(control.begin() + std::ptrdiff_t(c)), cut = true;
          break;
        }
      }
    }
    if (control.size() < 2 || control.front() == control.back()) continue;
    const roads::CatmullRom spline(control);
    const auto samples = spline.sample(2.0 * spacing);
    const double total = along.back();
    double mouth_z = -std::numeric_limits<double>::max();
    if (river.into >= 0 && (path.end == River::End::lake || path.end == River::End::sea))
      mouth_z = out.lakes[std::size_t(river.into)].level;
    double prev = std::numeric_limits<double>::max();
    for (const auto& s : samples) {
      const double t = spline.length() > 0 ? s.distance / spline.length() * total : 0.0;
      const std::size_t c = std::min<std::size_t>(
          std::size_t(std::upper_bound(along.begin(), along.end(), t) - along.begin()) - 1, path.cells.size() - 1);
      const std::size_t c1 = std::min(c + 1, path.cells.size() - 1);
      const double f = c1 > c ? (t - along[c]) / (along[c1] - along[c]) : 0.0;
      const double area = d.area(path.cells[c]);
      RiverPoint pt;
      pt.area = area;
      const double q = p.runoff * area / 1e6;
      pt.width = std::max(p.min_width, hydraulic(p.width_coefficient, p.width_exponent, q));
      pt.depth = hydraulic(p.depth_coefficient, p.depth_exponent, q);
      pt.velocity = q / (pt.width * pt.depth);
      double z =
          (1 - f) * filled.at(path.cells[c], h[path.cells[c]]) + f * filled.at(path.cells[c1], h[path.cells[c1]]);
      for (double side : {0.0, 0.5, -0.5})
        z = std::min(z, roads::ground_height(heights, s.position[0] + side * pt.width * s.normal[0],
                                             s.position[1] + side * pt.width * s.normal[1]));
      z = std::max(std::min(z, prev), mouth_z);
      prev = z;
      pt.position = {s.position[0], s.position[1], z};
      pt.tangent = s.tangent, pt.distance = s.distance;
      river.points.push_back(pt);
    }
    river.length = spline.length();
    // A tributary ends at the surface of its river where it joins it.
    if (path.end == River::End::river) {
      const River& main = out.rivers[std::size_t(river.into)];
      const Vec2 m = world(path.mouth);
      double best = std::numeric_limits<double>::max(), z = river.points.back().position[2];
      for (const auto& q : main.points) {
        const double dd = std::hypot(q.position[0] - m[0], q.position[1] - m[1]);
        if (dd < best) best = dd, z = q.position[2];
      }
      for (auto& q : river.points) q.position[2] = std::max(q.position[2], z);
      river.points.back().position[2] = z;
    }
  }

  // Carving: each sample within a river's half-width plus one sample follows
  // its nearest centerline segment: the bed a parabola `depth` deep below the
  // water, the bank rising at most `bank` from the water's edge.
  out.mask.assign(n, 0);
  struct Carve {
    float nearest = std::numeric_limits<float>::max(), target = std::numeric_limits<float>::max();
    float surface = 0.0f;
    std::array<float, 2> flow{};
    bool water = false;
  };
  std::unordered_map<std::uint32_t, Carve> carved;  // a river's few samples, not a world-sized array
  for (const River& river : out.rivers) {
    for (std::size_t s = 0; s + 1 < river.points.size(); ++s) {
      const RiverPoint& a = river.points[s];
      const RiverPoint& b = river.points[s + 1];
      const double reach = std::max(0.5 * std::max(a.width, b.width), spacing) + spacing;
      const double ax = a.position[0], ay = a.position[1], bx = b.position[0], by = b.position[1];
      const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
      const int i0 = std::max(0, int(std::floor((std::min(ax, bx) - reach - heights.origin_x()) / spacing)));
      const int i1 = std::min(w - 1, int(std::ceil((std::max(ax, bx) + reach - heights.origin_x()) / spacing)));
      const int j0 = std::max(0, int(std::floor((std::min(ay, by) - reach - heights.origin_y()) / spacing)));
      const int j1 = std::min(ht - 1, int(std::ceil((std::max(ay, by) + reach - heights.origin_y()) / spacing)));
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const double x = heights.origin_x() + i * spacing, y = heights.origin_y() + j * spacing;
          const double t = len2 > 0 ? std::clamp(((x - ax) * dx + (y - ay) * dy) / len2, 0.0, 1.0) : 0.0;
          const double r = std::hypot(x - (ax + t * dx), y - (ay + t * dy));
          // Narrow rivers still carve and cover the samples either side of them.
          const double half = std::max(0.5 * ((1 - t) * a.width + t * b.width), spacing);
          if (r > half + spacing) continue;
          Carve& c = carved[std::uint32_t(std::size_t(j) * std::size_t(w) + std::size_t(i))];
          const double z = (1 - t) * a.position[2] + t * b.position[2];
          const double depth = (1 - t) * a.depth + t * b.depth;
          const double u = r / half;
          const double bed = r <= half ? z - depth * (1 - u * u) : z + bank * (r - half);
          c.target = std::min(c.target, float(bed));
          if (r < c.nearest) {
            c.nearest = float(r);
            if (r <= half) {
              const double l = std::sqrt(len2);
              c.water = true, c.surface = float(z), c.flow = {float(dx / l), float(dy / l)};
            }
          }
        }
    }
  }
  for (const auto& [k, c] : carved) {
    if (c.target < h[k]) h[k] = c.target;
    if (c.water) out.mask[k] = 255, out.wet.push_back({k, c.surface, c.flow});
  }
  // Nothing below reads the drainage (12 bytes a sample): it goes before the flood.
  surface = {};
  carved = {};

  // Lake outlines, on the ground as carved.
  for (std::size_t l = 0; l < out.lakes.size(); ++l) {
    Lake& lake = out.lakes[l];
    mesh::Rect box{w, ht, -1, -1};
    auto grow = [&](int x, int y) {
      box.x0 = std::min(box.x0, x), box.y0 = std::min(box.y0, y);
      box.x1 = std::max(box.x1, x), box.y1 = std::max(box.y1, y);
    };
    std::vector<std::uint8_t> near;  // the lake's samples and two rings round them, over its box
    if (lake.sea) {
      box = {0, 0, w - 1, ht - 1};
    } else {
      for (std::uint32_t c : lake_cells[l]) grow(int(c % std::uint32_t(w)), int(c / std::uint32_t(w)));
      box = {std::max(0, box.x0 - 2), std::max(0, box.y0 - 2), std::min(w - 1, box.x1 + 2),
             std::min(ht - 1, box.y1 + 2)};
    }
    const int bw = box.x1 - box.x0 + 1;
    near.assign(std::size_t(bw) * std::size_t(box.y1 - box.y0 + 1), lake.sea ? 1 : 0);
    if (!lake.sea)
      for (std::uint32_t c : lake_cells[l]) {
        const int cx = int(c % std::uint32_t(w)), cy = int(c / std::uint32_t(w));
        for (int y = std::max(box.y0, cy - 2); y <= std::min(box.y1, cy + 2); ++y)
          for (int x = std::max(box.x0, cx - 2); x <= std::min(box.x1, cx + 2); ++x)
            near[std::size_t(y - box.y0) * std::size_t(bw) + std::size_t(x - box.x0)] = 1;
      }
    auto rings_at = [&](double level) {
      auto f = [&](int i, int j) {
        if (!near[std::size_t(j - box.y0) * std::size_t(bw) + std::size_t(i - box.x0)]) return 1.0;
        return lake.sea && under[std::size_t(j) * std::size_t(w) + std::size_t(i)] != kSea
                   ? 1.0
                   : h[std::size_t(j) * std::size_t(w) + std::size_t(i)] - level;
      };
      auto rings = contour(f, box, lake.sea ? std::nullopt : std::optional<double>(1.0));
      std::vector<std::vector<Vec2>> kept;
      for (auto& ring : rings) {  // the sea's rings run round the world's edge, up to a sample outside it
        std::vector<Vec2> r;
        for (auto& q : ring) {
          // On the meshes' 1/256 m grid, which Draco then keeps exactly.
          const Vec2 c{heights.origin_x() + std::round(q[0] * spacing * 256) / 256,
                       heights.origin_y() + std::round(q[1] * spacing * 256) / 256};
          if (r.empty() || c != r.back()) r.push_back(c);
        }
        while (r.size() > 1 && r.front() == r.back()) r.pop_back();
        if (r.size() >= 3 && signed_area(r) != 0) kept.push_back(std::move(r));
      }
      return kept;
    };
    lake.outline = rings_at(lake.level);
    lake.surface = rings_at(lake.level + p.shore_overlap);
    double cx = 0, cy = 0, area = 0;
    for (const auto& ring : lake.outline)
      for (std::size_t k = 0; k < ring.size(); ++k) {
        const Vec2& a = ring[k];
        const Vec2& b = ring[(k + 1) % ring.size()];
        const double cr = a[0] * b[1] - b[0] * a[1];
        area += cr, cx += (a[0] + b[0]) * cr, cy += (a[1] + b[1]) * cr;
      }
    if (area != 0) lake.centroid = {cx / (3 * area), cy / (3 * area)};
    auto flood = [&](std::uint32_t k) {
      if (double(h[k]) < lake.level) out.mask[k] = 255, out.wet.push_back({k, float(lake.level), {0.0f, 0.0f}});
    };
    for (std::size_t k = 0; k < n && lake.sea; ++k)
      if (under[k] == kSea) flood(std::uint32_t(k));
    for (std::uint32_t k : lake_cells[l]) flood(k);
  }

  // By sample; where a river runs into a lake, the lake's level (pushed last).
  std::stable_sort(out.wet.begin(), out.wet.end(),
                   [](const Water::Wet& a, const Water::Wet& b) { return a.sample < b.sample; });
  std::vector<Water::Wet> unique;
  for (const auto& e : out.wet) {
    if (!unique.empty() && unique.back().sample == e.sample)
      unique.back() = e;
    else
      unique.push_back(e);
  }
  out.wet = std::move(unique);

  // What is left: closed depressions deeper than 0.5 m outside the water, on
  // the carved ground filled once more, in place and put back (a filled copy
  // would take 4 bytes a sample at the water's peak).
  {
    const terrain::FilledSurface after = terrain::fill_surface_in_place(heights.data(), w, ht);
    std::size_t deep = 0;
    for (std::size_t k = 0; k < n; ++k)
      deep += after.raised(k) && !out.mask[k] && under[k] == kDry && double(after.level(k)) - h[k] > 0.5;
    out.pit_area_outside_water = double(deep) / double(n);
  }
  return out;
}

namespace {

// How far the ribbon reaches to the right and left bank at each point: half
// the width, less where the bank would come nearer to another point of the
// centerline than to its own (the inside of a bend tighter than the
// half-width, or a loop back), so that the ribbon never covers ground twice.
// Points are the river's, 2 samples apart: a grid of the widest half-width
// finds the ones near a bank.
std::vector<std::array<double, 2>> ribbon_reach(const std::vector<RiverPoint>& points) {
  double widest = 0.0;
  for (const auto& q : points) widest = std::max(widest, 0.5 * q.width);
  const double cell = std::max(1.05 * widest, 1e-3);  // the farthest a bank looks
  auto key = [&](double x, double y) {
    return std::uint64_t(std::int64_t(std::floor(x / cell))) << 32 ^ std::uint32_t(std::int64_t(std::floor(y / cell)));
  };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  for (std::uint32_t k = 0; k < points.size(); ++k)
    grid[key(points[k].position[0], points[k].position[1])].push_back(k);
  // Is the bank h from point k (side -1 right, +1 left) nearest to its own point?
  auto clear = [&](std::size_t k, double side, double h) {
    const RiverPoint& q = points[k];
    const double bx = q.position[0] - side * h * q.tangent[1], by = q.position[1] + side * h * q.tangent[0];
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const auto it = grid.find(key(bx + dx * cell, by + dy * cell));
        if (it == grid.end()) continue;
        for (std::uint32_t j : it->second) {
          // Points further along the river than the bank is wide keep a clear
          // gap, so that two stretches of ribbon do not touch either.
          const bool near = std::abs(points[j].distance - q.distance) <= h;
          if (j != k &&
              std::hypot(points[j].position[0] - bx, points[j].position[1] - by) < h * (near ? 1.0 - 1e-9 : 1.05))
            return false;
        }
      }
    return true;
  };
  std::vector<std::array<double, 2>> reach(points.size());
  for (std::size_t k = 0; k < points.size(); ++k)
    for (int s = 0; s < 2; ++s) {
      const double side = s ? 1.0 : -1.0, full = 0.5 * points[k].width;
      double lo = 0.0, hi = full;
      if (clear(k, side, full))
        lo = full;
      else
        for (int it = 0; it < 16; ++it) {
          const double mid = 0.5 * (lo + hi);
          (clear(k, side, mid) ? lo : hi) = mid;
        }
      reach[k][std::size_t(s)] = lo;
    }
  // Between points 2 samples apart a sharp turn can still fold a bank edge
  // back: each edge must step downstream along its segment, or both its ends
  // come in by half; at worst a bank edge follows the centerline.
  auto forward = [&](std::size_t k, int s) {
    const RiverPoint &a = points[k], &b = points[k + 1];
    const double side = s ? 1.0 : -1.0, ha = reach[k][std::size_t(s)], hb = reach[k + 1][std::size_t(s)];
    const double sx = b.position[0] - a.position[0], sy = b.position[1] - a.position[1];
    const double ex = sx - side * (hb * b.tangent[1] - ha * a.tangent[1]);
    const double ey = sy + side * (hb * b.tangent[0] - ha * a.tangent[0]);
    return ex * sx + ey * sy > 0.1 * (sx * sx + sy * sy);
  };
  for (int s = 0; s < 2; ++s)
    for (int pass = 0; pass < 20; ++pass) {
      bool folded = false;
      for (std::size_t k = 0; k + 1 < points.size(); ++k)
        if (!forward(k, s)) reach[k][std::size_t(s)] *= 0.5, reach[k + 1][std::size_t(s)] *= 0.5, folded = true;
      if (!folded) break;
    }
  for (std::size_t k = 0; k + 1 < points.size(); ++k)
    for (int s = 0; s < 2; ++s)
      if (!forward(k, s)) reach[k][std::size_t(s)] = reach[k + 1][std::size_t(s)] = 0.0;
  return reach;
}

}  // namespace

std::vector<WaterMesh> water_meshes(const Water& water) {
  std::vector<WaterMesh> out;
  for (std::size_t l = 0; l < water.lakes.size(); ++l) {
    const Lake& lake = water.lakes[l];
    if (lake.surface.empty()) continue;
    const mesh::PolygonMesh poly = mesh::triangulate_polygon(lake.surface);
    WaterMesh m;
    m.name = (lake.sea ? "Sea_" : "Lake_") + std::to_string(l);
    for (const auto& q : poly.points) {
      m.positions.push_back({q[0], q[1], lake.level});
      m.uvs.push_back({float(q[0]), float(q[1])});  // metres: a flow-map shader tiles them
    }
    m.triangles = poly.triangles;
    out.push_back(std::move(m));
  }
  for (std::size_t r = 0; r < water.rivers.size(); ++r) {
    const River& river = water.rivers[r];
    if (river.points.size() < 2) continue;
    WaterMesh m;
    m.name = "River_" + std::to_string(r);
    const auto reach = ribbon_reach(river.points);
    for (std::size_t k = 0; k < river.points.size(); ++k) {
      const RiverPoint& q = river.points[k];
      const Vec2 normal{-q.tangent[1], q.tangent[0]};  // to the left bank
      for (int side = 0; side < 2; ++side) {
        const double offset = side ? reach[k][1] : -reach[k][0];
        m.positions.push_back({q.position[0] + offset * normal[0], q.position[1] + offset * normal[1], q.position[2]});
        m.uvs.push_back({float(side), float(q.distance)});
      }
    }
    for (std::uint32_t k = 0; k + 1 < river.points.size(); ++k) {
      const std::uint32_t a = 2 * k, b = a + 1, c = a + 2, e = a + 3;  // right, left; next right, next left
      m.triangles.push_back({a, c, b});
      m.triangles.push_back({b, c, e});
    }
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace worldsmith::water
