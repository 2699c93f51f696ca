// Road planning: grade-limited A* over box-filtered planning grids (coarse to
// fine), the control-point fit that keeps the spline honest, and the thesis's
// tile heuristic.
#include "roads/plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>

#include "mesh/bilinear.h"
#include "mesh/seed.h"
#include "roads/profile.h"
#include "roads/road.h"

namespace worldsmith::roads {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kMaxStates = 1u << 22;    // beyond this a whole-grid fine search is not attempted as a fallback
constexpr std::size_t kLimitStates = 1u << 25;  // ~0.6 GB of search state: the grid is too fine to plan on

double dist(Vec2 a, Vec2 b) { return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1])); }

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0, double e = 0, double g = 0) {
  char buf[320];
  std::snprintf(buf, sizeof buf, f, a, b, c, d, e, g);
  return buf;
}

// A planning grid over the field: node (I, J) sits on field sample (I k, J k); its height is
// the mean of the field over a box of about one cell, so sub-cell bumps (which the road
// cuts and fills) do not block it.
struct Level {
  int k = 1, nx = 0, ny = 0;
  double c = 1, ox = 0, oy = 0;
  std::vector<float> z;
  std::vector<float> mult;            // cost multiplier per node; empty = 1 everywhere
  std::vector<std::uint8_t> bridged;  // per node: water in its box (a bridge crosses it); empty = none
  bool straight_bridges = true;       // no turn on a bridged node (the fine grid; a coarse one only steers)
  Vec2 pos(int cell) const { return {ox + (cell % nx) * c, oy + (cell / nx) * c}; }
  int nearest(Vec2 p) const {
    const int i = std::clamp(int(std::lround((p[0] - ox) / c)), 0, nx - 1);
    const int j = std::clamp(int(std::lround((p[1] - oy) / c)), 0, ny - 1);
    return j * nx + i;
  }
  double z_at(double x, double y) const {  // bilinear, in grid units
    return mesh::bilinear([&](int i, int j) { return z[std::size_t(j) * nx + i]; }, x, y, nx, ny);
  }
};

// Separable box mean of get(i, j) over [I k - k/2, I k + k/2] x [J k - k/2, J k + k/2], clipped.
template <class Get>
std::vector<float> box_mean(const mesh::Heightfield& f, const Level& L, Get get) {
  const int W = f.width(), H = f.height(), r = L.k / 2;
  std::vector<float> rows(std::size_t(H) * L.nx), out(std::size_t(L.nx) * L.ny);
  for (int j = 0; j < H; ++j)
    for (int I = 0; I < L.nx; ++I) {
      const int lo = std::max(0, I * L.k - r), hi = std::min(W - 1, I * L.k + r);
      double s = 0;
      for (int i = lo; i <= hi; ++i) s += get(i, j);
      rows[std::size_t(j) * L.nx + I] = float(s / (hi - lo + 1));
    }
  std::vector<double> acc(L.nx);
  for (int J = 0; J < L.ny; ++J) {
    const int lo = std::max(0, J * L.k - r), hi = std::min(H - 1, J * L.k + r);
    std::fill(acc.begin(), acc.end(), 0.0);
    for (int j = lo; j <= hi; ++j)
      for (int I = 0; I < L.nx; ++I) acc[I] += rows[std::size_t(j) * L.nx + I];
    for (int I = 0; I < L.nx; ++I) out[std::size_t(J) * L.nx + I] = float(acc[I] / (hi - lo + 1));
  }
  return out;
}

// Per node: whether a set sample of `mask` lies within `reach` samples (along
// both axes) of the node's box_mean box. That is the box mean of the mask grown
// by reach being above 0, without a grown copy of the world's mask.
std::vector<std::uint8_t> any_in_box(const mesh::Heightfield& f, const Level& L, std::span<const std::uint8_t> mask,
                                     int reach) {
  const int W = f.width(), H = f.height(), r = L.k / 2 + reach;
  std::vector<std::uint8_t> rows(std::size_t(H) * L.nx), out(std::size_t(L.nx) * L.ny);
  std::vector<int> prefix(std::size_t(std::max(W, H)) + 1, 0);  // set samples before each
  for (int j = 0; j < H; ++j) {
    const std::uint8_t* m = mask.data() + std::size_t(j) * std::size_t(W);
    for (int i = 0; i < W; ++i) prefix[std::size_t(i) + 1] = prefix[std::size_t(i)] + (m[i] != 0);
    for (int I = 0; I < L.nx; ++I) {
      const int lo = std::max(0, I * L.k - r), hi = std::min(W - 1, I * L.k + r);
      rows[std::size_t(j) * L.nx + I] = prefix[std::size_t(hi) + 1] > prefix[std::size_t(lo)];
    }
  }
  for (int I = 0; I < L.nx; ++I) {
    for (int j = 0; j < H; ++j) prefix[std::size_t(j) + 1] = prefix[std::size_t(j)] + rows[std::size_t(j) * L.nx + I];
    for (int J = 0; J < L.ny; ++J) {
      const int lo = std::max(0, J * L.k - r), hi = std::min(H - 1, J * L.k + r);
      out[std::size_t(J) * L.nx + I] = prefix[std::size_t(hi) + 1] > prefix[std::size_t(lo)];
    }
  }
  return out;
}

Level make_level(const PlanInputs& in, const PlanCosts& costs, int k) {
  const mesh::Heightfield& f = *in.field;
  Level L;
  L.k = k;
  L.nx = (f.width() - 1) / k + 1;
  L.ny = (f.height() - 1) / k + 1;
  L.c = k * f.spacing();
  L.ox = f.origin_x();
  L.oy = f.origin_y();
  const std::size_t W = std::size_t(f.width());
  const auto h = f.data();
  L.z = box_mean(f, L, [&](int i, int j) { return h[j * W + i]; });
  if (!in.water.empty()) L.bridged = any_in_box(f, L, in.water, in.water_reach);
  const bool wet = std::isfinite(costs.water_level), pen = bool(in.penalty), road = !in.existing.empty();
  if (!wet && !pen && !road) return L;
  L.mult.assign(L.z.size(), 1.0f);
  if (pen) {
    std::vector<float> row(W);  // box_mean reads the rows in order
    int at = -1;
    const auto p = box_mean(f, L, [&](int i, int j) {
      if (j != at) {
        in.penalty(j, row);
        for (const float m : row)
          if (!(m > 0) || !std::isfinite(m))
            throw std::invalid_argument("plan_astar: penalty multipliers must be positive and finite");
        at = j;
      }
      return row[std::size_t(i)];
    });
    for (std::size_t n = 0; n < p.size(); ++n) L.mult[n] *= p[n];
  }
  if (wet) {  // the wet fraction of the box, so a coarse cell half in a lake costs half the penalty
    const auto w = box_mean(f, L, [&](int i, int j) { return h[j * W + i] < costs.water_level ? 1.0f : 0.0f; });
    for (std::size_t n = 0; n < w.size(); ++n) L.mult[n] *= float(1.0 + (costs.water_penalty - 1.0) * w[n]);
  }
  if (road) {  // any road sample in the box: a thin road must not vanish from a coarse grid
    const auto e = box_mean(f, L, [&](int i, int j) { return in.existing[j * W + i] ? 1.0f : 0.0f; });
    for (std::size_t n = 0; n < e.size(); ++n)
      if (e[n] > 0) L.mult[n] *= float(costs.reuse_factor);
  }
  return L;
}

// Galin et al.'s neighbourhood mask of size k: the moves (a, b) with max(|a|, |b|) <= k and
// gcd(a, b) = 1, counter-clockwise from east; k = 2 gives the 16 headings (1,0), (2,1),
// (1,1), (1,2), ... A move may turn at most 45 degrees from the last one.
struct Mask {
  std::vector<std::array<int, 2>> move;
  std::vector<int> first;  // successors of heading h: succ[first[h] .. first[h + 1])
  std::vector<int> succ;
  std::vector<double> turn;    // their turn angles, radians
  std::vector<double> length;  // of each move, in cells
  int headings() const { return int(move.size()); }
};

Mask make_mask(int k) {
  Mask m;
  for (int a = -k; a <= k; ++a)
    for (int b = -k; b <= k; ++b)
      if (std::gcd(a, b) == 1) m.move.push_back({a, b});
  auto angle = [](std::array<int, 2> v) {
    const double t = std::atan2(v[1], v[0]);
    return t < 0 ? t + 2 * std::numbers::pi : t;
  };
  std::sort(m.move.begin(), m.move.end(), [&](auto u, auto v) { return angle(u) < angle(v); });
  for (const auto& v : m.move) m.length.push_back(std::hypot(v[0], v[1]));
  for (int h = 0; h < m.headings(); ++h) {
    m.first.push_back(int(m.succ.size()));
    for (int d = 0; d < m.headings(); ++d) {
      const double t = std::fabs(
          std::remainder(angle(m.move[std::size_t(d)]) - angle(m.move[std::size_t(h)]), 2 * std::numbers::pi));
      if (t <= std::numbers::pi / 4 + 1e-9) m.succ.push_back(d), m.turn.push_back(t);
    }
  }
  m.first.push_back(int(m.succ.size()));
  return m;
}

struct Search {
  bool ok = false;
  std::vector<int> cells;  // grid cells from start to goal
  int closest = -1;        // explored cell nearest the goal
  double closest_d = kInf;
};

// A* over (cell, heading) states restricted to `active` cells (empty = all), from the
// exact point a to the exact point b. Each is joined to the grid nodes around it (the
// nearest and its eight neighbours) by a connection priced like an edge but exempt from
// the limit: a point on a slope may have no grid node reachable within it in any of
// the grid's directions, however gentle the road that could leave it.
Search astar(const Level& L, const Mask& M, const std::vector<std::uint8_t>& active, Vec2 a, Vec2 b,
             const PlanCosts& costs, double min_cost_per_m) {
  const int nh = M.headings();
  const std::size_t ncell = std::size_t(L.nx) * L.ny;
  // Compact numbering of the active cells, so a corridor costs memory by its own size.
  std::vector<std::int32_t> id;
  std::vector<std::int32_t> cell_of;
  if (active.empty()) {
    cell_of.resize(ncell);
    for (std::size_t n = 0; n < ncell; ++n) cell_of[n] = std::int32_t(n);
  } else {
    id.assign(ncell, -1);
    for (std::size_t n = 0; n < ncell; ++n)
      if (active[n]) id[n] = std::int32_t(cell_of.size()), cell_of.push_back(std::int32_t(n));
  }
  auto compact = [&](int cell) { return id.empty() ? cell : id[std::size_t(cell)]; };

  const std::size_t nstate = cell_of.size() * std::size_t(nh);
  const auto goal_state = std::int32_t(nstate);  // a virtual state: arrived at b
  std::vector<double> g(nstate + 1, kInf);
  std::vector<std::int32_t> parent(nstate + 1, -1);
  std::vector<std::uint8_t> closed(nstate + 1, 0);
  std::vector<float> edge(nstate, std::numeric_limits<float>::quiet_NaN());  // per (cell, move), lazily

  std::vector<double> turn(M.turn.size());
  for (std::size_t n = 0; n < turn.size(); ++n) turn[n] = costs.curvature_weight * M.turn[n] * L.c;
  const double gmax = costs.max_grade;
  auto penalty = [&](double grade) {
    const double q = grade / gmax;
    return 1 + costs.grade_weight * q * q;
  };

  // Cost of the move d out of grid cell `cell`; +inf if a sub-step is too steep.
  auto edge_cost = [&](int cell, int d) -> double {
    const int I = cell % L.nx, J = cell / L.nx, dx = M.move[std::size_t(d)][0], dy = M.move[std::size_t(d)][1];
    const double len = L.c * M.length[std::size_t(d)];
    const int n = int(std::ceil(2 * M.length[std::size_t(d)]));  // sub-steps of at most half a cell
    const double step = len / n;
    double prev = L.z[std::size_t(cell)], cost = 0;
    auto bridged = [&](double t) {
      return !L.bridged.empty() &&
             L.bridged[std::size_t(std::lround(J + t * dy)) * L.nx + std::size_t(std::lround(I + t * dx))];
    };
    bool wet = false;
    for (int s = 1; s <= n; ++s) {
      const double t = double(s) / n;
      const double zs = s == n ? L.z[std::size_t(J + dy) * L.nx + (I + dx)] : L.z_at(I + t * dx, J + t * dy);
      const double grade = std::fabs(zs - prev) / step;
      const bool over_water = bridged(t - 1.0 / n) || bridged(t);
      if (grade > gmax && !over_water) return kInf;
      prev = zs;
      double m = 1;
      if (!L.mult.empty()) {
        const double tm = t - 0.5 / n;
        m = L.mult[std::size_t(std::lround(J + tm * dy)) * L.nx + std::size_t(std::lround(I + tm * dx))];
      }
      cost += over_water ? step * costs.water_penalty * m : step * penalty(grade) * m;
      wet = wet || over_water;
    }
    return wet && !bridged(0.0) ? cost + costs.bridge_cost : cost;
  };
  // The grid nodes an exact point joins, with the price of joining.
  auto around = [&](Vec2 p) {
    std::vector<std::pair<int, double>> out;
    const int c0 = L.nearest(p), I0 = c0 % L.nx, J0 = c0 / L.nx;
    const double zp =
        L.z_at(std::clamp((p[0] - L.ox) / L.c, 0.0, L.nx - 1.0), std::clamp((p[1] - L.oy) / L.c, 0.0, L.ny - 1.0));
    for (int J = std::max(0, J0 - 1); J <= std::min(L.ny - 1, J0 + 1); ++J)
      for (int I = std::max(0, I0 - 1); I <= std::min(L.nx - 1, I0 + 1); ++I) {
        const int cell = J * L.nx + I;
        if (compact(cell) < 0) continue;
        const double d = dist(p, L.pos(cell));
        const double m = L.mult.empty() ? 1.0 : L.mult[std::size_t(cell)];
        out.push_back(
            {cell,
             d * std::min(penalty(d > 0 ? std::fabs(L.z[std::size_t(cell)] - zp) / d : 0.0), penalty(3 * gmax)) * m});
      }
    return out;
  };
  const std::vector<std::pair<int, double>> goal_nodes = around(b);
  const int gi = L.nearest(b) % L.nx, gj = L.nearest(b) / L.nx;
  auto goal_join = [&](int cell) {
    if (std::abs(cell % L.nx - gi) > 1 || std::abs(cell / L.nx - gj) > 1) return kInf;
    for (const auto& [c, cost] : goal_nodes)
      if (c == cell) return cost;
    return kInf;
  };

  struct Item {
    double f;
    std::int32_t s;
  };
  auto later = [](const Item& x, const Item& y) { return x.f > y.f || (x.f == y.f && x.s > y.s); };
  std::vector<Item> heap;
  heap.reserve(nstate / 8 + 64);
  auto h_of = [&](int cell) { return dist(L.pos(cell), b) * min_cost_per_m; };  // the join costs at least its length
  auto reach = [&](std::size_t ns, double ng, std::int32_t from, int cell) {
    if (ng >= g[ns]) return;
    g[ns] = ng;
    parent[ns] = from;
    heap.push_back({ng + h_of(cell), std::int32_t(ns)});
    std::push_heap(heap.begin(), heap.end(), later);
    const double j = goal_join(cell);
    if (ng + j < g[std::size_t(goal_state)]) {
      g[std::size_t(goal_state)] = ng + j;
      parent[std::size_t(goal_state)] = std::int32_t(ns);
      heap.push_back({ng + j, goal_state});
      std::push_heap(heap.begin(), heap.end(), later);
    }
  };
  for (const auto& [cell, cost] : around(a))  // every heading; a start state may only go straight on
    for (int h = 0; h < nh; ++h) reach(std::size_t(compact(cell)) * nh + std::size_t(h), cost, -1, cell);

  Search res;
  bool reached = false;
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), later);
    const Item it = heap.back();
    heap.pop_back();
    const std::size_t s = std::size_t(it.s);
    if (closed[s]) continue;
    closed[s] = 1;
    if (it.s == goal_state) {
      reached = true;
      break;
    }
    const int cell = cell_of[s / std::size_t(nh)], h = int(s % std::size_t(nh));
    const double dg = dist(L.pos(cell), b);
    if (dg < res.closest_d) res.closest_d = dg, res.closest = cell;
    const int I = cell % L.nx, J = cell / L.nx;
    // A start state, and a bridge (a node over water), go straight on.
    const bool straight = parent[s] < 0 || (L.straight_bridges && !L.bridged.empty() && L.bridged[std::size_t(cell)]);
    for (int n = M.first[std::size_t(h)]; n < M.first[std::size_t(h) + 1]; ++n) {
      const int d = M.succ[std::size_t(n)];
      if (straight && d != h) continue;
      const int I2 = I + M.move[std::size_t(d)][0], J2 = J + M.move[std::size_t(d)][1];
      if (I2 < 0 || J2 < 0 || I2 >= L.nx || J2 >= L.ny) continue;
      const int cell2 = J2 * L.nx + I2;
      const int c2 = compact(cell2);
      if (c2 < 0) continue;
      const std::size_t ns = std::size_t(c2) * std::size_t(nh) + std::size_t(d);
      if (closed[ns]) continue;
      float& e = edge[s - std::size_t(h) + std::size_t(d)];
      if (std::isnan(e)) e = float(edge_cost(cell, d));
      if (!std::isfinite(e)) continue;
      reach(ns, g[s] + e + turn[std::size_t(n)], it.s, cell2);
    }
  }
  if (!reached) return res;
  res.ok = true;
  for (std::int32_t s = parent[std::size_t(goal_state)]; s >= 0; s = parent[std::size_t(s)])
    res.cells.push_back(cell_of[std::size_t(s) / std::size_t(nh)]);
  std::reverse(res.cells.begin(), res.cells.end());
  return res;
}

// The cells at least `margin` from the field's edge, and those around the road's own
// points, which the user placed (empty = all, when margin is 0).
std::vector<std::uint8_t> away_from_edge(const Level& L, const mesh::Heightfield& f, double margin,
                                         std::span<const Vec2> through) {
  if (!(margin > 0)) return {};
  const double x0 = f.origin_x() + margin, x1 = f.x_of(f.width() - 1) - margin;
  const double y0 = f.origin_y() + margin, y1 = f.y_of(f.height() - 1) - margin;
  std::vector<std::uint8_t> a(std::size_t(L.nx) * L.ny, 0);
  for (int cell = 0; cell < L.nx * L.ny; ++cell) {
    const Vec2 p = L.pos(cell);
    a[std::size_t(cell)] = p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1;
  }
  for (const Vec2 p : through) {
    const int c0 = L.nearest(p), I0 = c0 % L.nx, J0 = c0 / L.nx;
    for (int J = std::max(0, J0 - 1); J <= std::min(L.ny - 1, J0 + 1); ++J)
      for (int I = std::max(0, I0 - 1); I <= std::min(L.nx - 1, I0 + 1); ++I) a[std::size_t(J) * L.nx + I] = 1;
  }
  return a;
}

// Fine cells within `radius` of the polyline (and in `allowed`, unless that is empty).
std::vector<std::uint8_t> corridor(const Level& L, const std::vector<Vec2>& line, double radius,
                                   const std::vector<std::uint8_t>& allowed) {
  std::vector<std::uint8_t> a(std::size_t(L.nx) * L.ny, 0);
  for (std::size_t n = 0; n + 1 < line.size(); ++n) {
    const Vec2 p = line[n], q = line[n + 1];
    const double lx = q[0] - p[0], ly = q[1] - p[1], l2 = lx * lx + ly * ly;
    const int i0 = std::max(0, int(std::floor((std::min(p[0], q[0]) - radius - L.ox) / L.c)));
    const int i1 = std::min(L.nx - 1, int(std::ceil((std::max(p[0], q[0]) + radius - L.ox) / L.c)));
    const int j0 = std::max(0, int(std::floor((std::min(p[1], q[1]) - radius - L.oy) / L.c)));
    const int j1 = std::min(L.ny - 1, int(std::ceil((std::max(p[1], q[1]) + radius - L.oy) / L.c)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double x = L.ox + i * L.c - p[0], y = L.oy + j * L.c - p[1];
        const double t = l2 > 0 ? std::clamp((x * lx + y * ly) / l2, 0.0, 1.0) : 0.0;
        const std::size_t cell = std::size_t(j) * L.nx + i;
        if (std::hypot(x - t * lx, y - t * ly) <= radius && (allowed.empty() || allowed[cell])) a[cell] = 1;
      }
  }
  return a;
}

// Ground heights every `step` metres of arc length along a dense polyline, with the
// owner (segment or edge number) of each sample.
struct Track {
  std::vector<double> z;
  std::vector<int> owner;
};
Track resample(const mesh::Heightfield& f, const std::vector<Vec2>& pts, const std::vector<int>& owner, double step) {
  Track t;
  double next = 0, at = 0;
  for (std::size_t n = 0; n + 1 < pts.size(); ++n) {
    const double l = dist(pts[n], pts[n + 1]);
    while (next <= at + l) {
      const double u = l > 0 ? (next - at) / l : 0;
      t.z.push_back(
          ground_height(f, pts[n][0] + u * (pts[n + 1][0] - pts[n][0]), pts[n][1] + u * (pts[n + 1][1] - pts[n][1])));
      t.owner.push_back(owner[n]);
      next += step;
    }
    at += l;
  }
  if (next - step < at - 1e-9) {  // the end point, when the last sample fell short of it
    t.z.push_back(ground_height(f, pts.back()[0], pts.back()[1]));
    t.owner.push_back(owner.empty() ? 0 : owner.back());
  }
  return t;
}

// Per sample: raw grade over the baseline (window starting there) and |cut/fill| of road_profile.
void grade_and_cut(const Track& t, double step, double baseline, double max_grade, double smoothing,
                   std::vector<double>& grade, std::vector<double>& cut) {
  const std::size_t n = t.z.size();
  const std::size_t b = std::max<std::size_t>(1, std::size_t(std::lround(baseline / step)));
  grade.assign(n, 0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const std::size_t j = std::min(n - 1, i + b);
    grade[i] = std::fabs(t.z[j] - t.z[i]) / (double(j - i) * step);
  }
  const auto prof = road_profile(t.z, step, max_grade, smoothing);
  cut.resize(n);
  for (std::size_t i = 0; i < n; ++i) cut[i] = prof[i] - t.z[i];
}

// Dense points along the centripetal spline through `ctrl`, owner = segment.
void spline_points(const std::vector<Vec2>& ctrl, double step, std::vector<Vec2>& pts, std::vector<int>& owner) {
  pts.clear();
  owner.clear();
  if (ctrl.size() == 2) {
    pts = ctrl;
    owner = {0, 0};
    return;
  }
  const CatmullRom cr(ctrl);
  for (int s = 0; s < cr.segments(); ++s) {
    const int m = std::max(2, int(std::ceil(2 * dist(ctrl[std::size_t(s)], ctrl[std::size_t(s) + 1]) / step)));
    for (int k = s == 0 ? 0 : 1; k <= m; ++k) pts.push_back(cr.position(s, double(k) / m)), owner.push_back(s);
  }
}

double sample_step(const mesh::Heightfield& f) { return std::min(1.0, f.spacing()); }

double to_segment(Vec2 p, Vec2 a, Vec2 b) {
  const double lx = b[0] - a[0], ly = b[1] - a[1], l2 = lx * lx + ly * ly;
  const double t = l2 > 0 ? std::clamp(((p[0] - a[0]) * lx + (p[1] - a[1]) * ly) / l2, 0.0, 1.0) : 0.0;
  return std::hypot(p[0] - a[0] - t * lx, p[1] - a[1] - t * ly);
}

// Control points for the grid path `path` (start and end exact): simplified, then refined
// where the spline asks clearly more of the ground than the path did (see plan.h).
std::vector<Vec2> fit_controls(const mesh::Heightfield& f, const std::vector<Vec2>& path, double cell,
                               const PlanCosts& costs) {
  if (path.size() <= 2) return path;
  const double step = sample_step(f), gtol = 0.1 * costs.max_grade, ctol = 0.5;
  std::vector<int> edges(path.size() - 1);
  for (std::size_t n = 0; n < edges.size(); ++n) edges[n] = int(n);
  const Track pt = resample(f, path, edges, step);
  std::vector<double> pg, pc, sg, sc;
  grade_and_cut(pt, step, cell, costs.max_grade, costs.smoothing_m, pg, pc);

  std::vector<int> kept = simplify_polyline(path, cell);
  std::vector<Vec2> ctrl, pts;
  std::vector<int> owner;
  for (int iter = 0; iter < 64; ++iter) {
    ctrl.clear();
    for (int k : kept) ctrl.push_back(path[std::size_t(k)]);
    spline_points(ctrl, step, pts, owner);
    const Track st = resample(f, pts, owner, step);
    grade_and_cut(st, step, cell, costs.max_grade, costs.smoothing_m, sg, sc);
    const std::size_t nseg = kept.size() - 1;
    std::vector<double> gs(nseg, 0), cs(nseg, 0), gp(nseg, 0), cp(nseg, 0);
    for (std::size_t i = 0; i < st.z.size(); ++i) {
      const auto s = std::size_t(st.owner[i]);
      gs[s] = std::max(gs[s], sg[i]), cs[s] = std::max(cs[s], std::fabs(sc[i]));
    }
    for (std::size_t i = 0; i < pt.z.size(); ++i) {  // path edge -> the span of control points holding it
      const auto s = std::size_t(std::upper_bound(kept.begin(), kept.end(), pt.owner[i]) - kept.begin() - 1);
      gp[s] = std::max(gp[s], pg[i]), cp[s] = std::max(cp[s], std::fabs(pc[i]));
    }
    // How far the spline strays from the path: each dense spline point against the next
    // few path edges of its span, the match moving forward only.
    std::vector<double> dev(nseg, 0);
    for (std::size_t i = 0, e = 0; i < pts.size(); ++i) {
      const auto s = std::size_t(owner[i]);
      const std::size_t lo = std::size_t(kept[s]), hi = std::size_t(kept[s + 1]);  // edges [lo, hi)
      e = std::clamp(e, lo, hi - 1);
      double best = kInf;
      std::size_t arg = e;
      for (std::size_t k = e; k < std::min(hi, e + 8); ++k) {
        const double d = to_segment(pts[i], path[k], path[k + 1]);
        if (d < best) best = d, arg = k;
      }
      e = arg;
      dev[s] = std::max(dev[s], best);
    }
    std::vector<int> next;
    for (std::size_t s = 0; s < nseg; ++s) {
      next.push_back(kept[s]);
      const bool bad = gs[s] > std::max(costs.max_grade, gp[s]) + gtol || cs[s] > cp[s] + ctol || dev[s] > cell;
      if (bad && kept[s + 1] - kept[s] > 1) next.push_back((kept[s] + kept[s + 1]) / 2);
    }
    next.push_back(kept.back());
    if (next.size() == kept.size()) break;
    kept = std::move(next);
  }
  ctrl.clear();
  for (int k : kept) ctrl.push_back(path[std::size_t(k)]);
  return ctrl;
}

bool inside(const mesh::Heightfield& f, Vec2 p) {
  const double x1 = f.x_of(f.width() - 1), y1 = f.y_of(f.height() - 1);
  return std::isfinite(p[0]) && std::isfinite(p[1]) && p[0] >= f.origin_x() && p[0] <= x1 && p[1] >= f.origin_y() &&
         p[1] <= y1;
}

std::string percent(double g) { return fmt("%g%%", std::round(g * 1000.0) / 10.0); }

using mesh::splitmix64;
constexpr auto unit = mesh::unit_interval;

}  // namespace

std::vector<Vec2> plan_astar(const PlanInputs& in, std::span<const Vec2> through, const PlanCosts& costs) {
  if (!in.field || in.field->width() < 2 || in.field->height() < 2)
    throw std::invalid_argument("plan_astar: needs a heightfield of at least 2 x 2 samples");
  const mesh::Heightfield& f = *in.field;
  if ((!in.existing.empty() && in.existing.size() != f.size()) || (!in.water.empty() && in.water.size() != f.size()))
    throw std::invalid_argument("plan_astar: existing-road and water masks must match the heightfield's size");
  if (in.water_reach < 0) throw std::invalid_argument("plan_astar: water_reach must not be negative");
  if (!(costs.max_grade > 0) || !(costs.reuse_factor > 0) || !(costs.water_penalty > 0) || costs.grade_weight < 0 ||
      costs.curvature_weight < 0 || !(costs.bridge_cost >= 0))
    throw std::invalid_argument(
        "plan_astar: max_grade, reuse_factor and water_penalty must be positive, weights and bridge_cost not negative");
  if (costs.mask < 1 || costs.mask > 5) throw std::invalid_argument("plan_astar: mask must be 1..5");
  if (through.size() < 2) throw std::invalid_argument("plan_astar: needs a start and an end");
  for (std::size_t n = 0; n < through.size(); ++n) {
    if (!inside(f, through[n]))
      throw std::invalid_argument(
          fmt("plan_astar: point (%.2f, %.2f) lies outside the heightfield", through[n][0], through[n][1]));
    if (n > 0 && dist(through[n], through[n - 1]) < 1e-9)
      throw std::invalid_argument("plan_astar: two consecutive points coincide");
  }

  // Levels: the fine grid has at most ~1024 cells across unless told otherwise; a coarse
  // grid four times coarser steers it when the fine grid is big.
  const int span = std::max(f.width(), f.height()) - 1;
  const int kmax = std::min(f.width(), f.height()) - 1;  // keeps at least 2 x 2 fine nodes
  const int kf = std::min(kmax, costs.cell_m > 0 ? std::max(1, int(std::lround(costs.cell_m / f.spacing())))
                                                 : std::max(1, (span + 1023) / 1024));
  const Level fine = make_level(in, costs, kf);
  const int factor =
      costs.coarse_factor > 0 ? costs.coarse_factor : (std::size_t(fine.nx) * fine.ny > 300u * 300u ? 4 : 1);
  const bool two = factor > 1 && (fine.nx - 1) / factor >= 2 && (fine.ny - 1) / factor >= 2;
  Level coarse;
  if (two) coarse = make_level(in, costs, kf * factor), coarse.straight_bridges = false;

  const Mask mask = make_mask(costs.mask);
  const std::size_t fine_states = std::size_t(fine.nx) * fine.ny * std::size_t(mask.headings());
  if (!two && fine_states > kLimitStates)
    throw std::invalid_argument(
        fmt("plan_astar: a %g m planning grid over this field is too fine for one level; raise cell_m or coarse_factor",
            fine.c));

  // The heuristic's cost per metre: no multiplier below this exists anywhere.
  double mmin = 1;
  for (float m : fine.mult) mmin = std::min(mmin, double(m));
  if (two)
    for (float m : coarse.mult) mmin = std::min(mmin, double(m));
  mmin = std::max(mmin, 1e-6);

  auto fail = [&](const Level& L, const Search& s, Vec2 a, Vec2 b) {
    const Vec2 c = s.closest >= 0 ? L.pos(s.closest) : a;
    return PlanError(
        fmt("road plan: no path from (%.1f, %.1f) to (%.1f, %.1f) m within the ", a[0], a[1], b[0], b[1]) +
            percent(costs.max_grade) +
            fmt(" grade limit; the search got stuck at (%.1f, %.1f) m, %.1f m from the goal", c[0], c[1], dist(c, b)),
        c, dist(c, b));
  };

  // The deck and its shoulders stay inside the world: the search never goes near its edge.
  const double margin = costs.edge_margin > 0 ? costs.edge_margin + fine.c : 0.0;
  const std::vector<std::uint8_t> fine_inside = away_from_edge(fine, f, margin, through);
  const std::vector<std::uint8_t> coarse_inside =
      two ? away_from_edge(coarse, f, margin, through) : std::vector<std::uint8_t>{};
  std::vector<Vec2> out;
  for (std::size_t leg = 0; leg + 1 < through.size(); ++leg) {
    const Vec2 a = through[leg], b = through[leg + 1];
    Search s;
    bool solved = false;
    if (two) {
      const Search sc = astar(coarse, mask, coarse_inside, a, b, costs, mmin);
      if (sc.ok) {
        std::vector<Vec2> line{a};
        for (int cell : sc.cells) line.push_back(coarse.pos(cell));
        line.push_back(b);
        for (double radius : {2.0 * coarse.c, 6.0 * coarse.c}) {
          s = astar(fine, mask, corridor(fine, line, radius, fine_inside), a, b, costs, mmin);
          if ((solved = s.ok)) break;
        }
      } else if (fine_states > kMaxStates) {
        throw fail(coarse, sc, a, b);
      }
    }
    if (!solved) {
      if (two && fine_states > kMaxStates) throw fail(fine, s, a, b);
      s = astar(fine, mask, fine_inside, a, b, costs, mmin);
      if (!s.ok) throw fail(fine, s, a, b);
    }
    // The exact ends, joined to the grid path.
    std::vector<Vec2> path{a};
    for (int cell : s.cells)
      if (dist(path.back(), fine.pos(cell)) > 1e-9) path.push_back(fine.pos(cell));
    if (path.size() > 1 && dist(path.back(), b) < 1e-9) path.pop_back();
    path.push_back(b);
    const auto ctrl = fit_controls(f, path, fine.c, costs);
    out.insert(out.end(), ctrl.begin() + (out.empty() ? 0 : 1), ctrl.end());
  }
  return out;
}

RoadCheck check_road(const mesh::Heightfield& f, std::span<const Vec2> control_points, double baseline_m,
                     double max_grade, double smoothing_m) {
  const double step = sample_step(f);
  std::vector<Vec2> pts;
  std::vector<int> owner;
  spline_points(std::vector<Vec2>(control_points.begin(), control_points.end()), step, pts, owner);
  const Track t = resample(f, pts, owner, step);
  std::vector<double> g, c;
  grade_and_cut(t, step, baseline_m, max_grade, smoothing_m, g, c);
  RoadCheck r;
  for (std::size_t n = 0; n + 1 < pts.size(); ++n) r.length += dist(pts[n], pts[n + 1]);
  for (std::size_t i = 0; i < g.size(); ++i) {
    r.max_grade = std::max(r.max_grade, g[i]);
    r.max_cut = std::max(r.max_cut, -c[i]);
    r.max_fill = std::max(r.max_fill, c[i]);
    r.mean_cut_fill += std::fabs(c[i]);
  }
  if (!g.empty()) r.mean_cut_fill /= double(g.size());
  return r;
}

std::vector<Vec2> plan_thesis(const mesh::Heightfield& f, Vec2 start, Vec2 end, const ThesisOptions& o) {
  if (f.width() < 2 || f.height() < 2)
    throw std::invalid_argument("plan_thesis: needs a heightfield of at least 2 x 2 samples");
  if (!inside(f, start) || !inside(f, end))
    throw std::invalid_argument("plan_thesis: start or end lies outside the heightfield");
  if (dist(start, end) < 1e-9) throw std::invalid_argument("plan_thesis: start and end coincide");
  if (!(o.tile_m > 0) || !(o.max_grade > 0) || o.tries < 1 || !(o.width_m >= 0))
    throw std::invalid_argument("plan_thesis: tile_m and max_grade must be positive, tries at least 1");
  const double ex = f.x_of(f.width() - 1) - f.origin_x(), ey = f.y_of(f.height() - 1) - f.origin_y();
  const int tx = std::max(1, int(std::ceil(ex / o.tile_m))), ty = std::max(1, int(std::ceil(ey / o.tile_m)));
  auto tile_of = [&](Vec2 p) {
    const int i = std::clamp(int((p[0] - f.origin_x()) / o.tile_m), 0, tx - 1);
    const int j = std::clamp(int((p[1] - f.origin_y()) / o.tile_m), 0, ty - 1);
    return j * tx + i;
  };
  // The thesis's slope test on the straight segment p -> q: along the road, each
  // intermediate point against the current point; across it, heights width_m apart.
  auto passes = [&](Vec2 p, Vec2 q) {
    const double l = dist(p, q), zp = ground_height(f, p[0], p[1]);
    const double nx = -(q[1] - p[1]) / l, ny = (q[0] - p[0]) / l, w = o.width_m / 2;
    const int n = std::max(1, int(std::ceil(l / f.spacing())));
    for (int k = 1; k <= n; ++k) {
      const double t = double(k) / n, x = p[0] + t * (q[0] - p[0]), y = p[1] + t * (q[1] - p[1]);
      if (std::fabs(ground_height(f, x, y) - zp) > o.max_grade * t * l) return false;
      if (w > 0 && std::fabs(ground_height(f, x + w * nx, y + w * ny) - ground_height(f, x - w * nx, y - w * ny)) >
                       o.max_grade * 2 * w)
        return false;
    }
    return true;
  };

  const int end_tile = tile_of(end);
  std::vector<std::uint8_t> visited(std::size_t(tx) * ty, 0);
  std::vector<Vec2> road{start};
  std::vector<int> tiles{tile_of(start)};
  visited[std::size_t(tiles[0])] = 1;
  Vec2 best = start;
  int tries = o.tries;
  bool regard_dist = true;
  std::uint64_t step = 0;
  for (;;) {
    const Vec2 cur = road.back();
    const int ct = tiles.back(), ci = ct % tx, cj = ct / tx;
    const double dcur = dist(cur, end);
    const int attempt = o.tries - tries;
    Vec2 pick{};
    int pick_tile = -1;
    double pick_d = kInf;
    for (int nb = 0; nb < 9; ++nb) {
      const int i = ci + nb % 3 - 1, j = cj + nb / 3 - 1;
      if (i < 0 || j < 0 || i >= tx || j >= ty) continue;
      const int t = j * tx + i;
      Vec2 q;
      if (t == end_tile) {
        q = end;  // the end's tile offers the end itself (also from within it)
      } else {
        if (nb == 4 || visited[std::size_t(t)]) continue;
        const std::uint64_t h =
            splitmix64(splitmix64(splitmix64(o.seed) ^ step) ^ (std::uint64_t(attempt) << 8 | std::uint64_t(nb)));
        // A road's width (and its spline's swing) clear of the world's edge.
        const double m = std::min(o.width_m, 0.25 * std::min(ex, ey));
        q = {std::clamp(f.origin_x() + (i + unit(h)) * o.tile_m, f.origin_x() + m, f.x_of(f.width() - 1) - m),
             std::clamp(f.origin_y() + (j + unit(splitmix64(h))) * o.tile_m, f.origin_y() + m,
                        f.y_of(f.height() - 1) - m)};
      }
      const double dq = dist(q, end);
      if (dist(q, cur) < 1e-9 || (regard_dist && dq >= dcur) || !passes(cur, q)) continue;
      if (dq < pick_d) pick_d = dq, pick = q, pick_tile = t;
    }
    if (pick_tile >= 0) {
      road.push_back(pick);
      tiles.push_back(pick_tile);
      if (pick_d < dist(best, end)) best = pick;
      if (pick_d == 0) return road;
      visited[std::size_t(pick_tile)] = 1;
      tries = o.tries, regard_dist = true, ++step;
      continue;
    }
    if (--tries <= o.tries / 2) regard_dist = false;
    if (tries > 0) continue;
    // goBack: a dead end; its tile stays visited, so the road looks elsewhere.
    if (road.size() == 1)
      throw PlanError(fmt("thesis road: no road from (%.1f, %.1f) to (%.1f, %.1f) m within the ", start[0], start[1],
                          end[0], end[1]) +
                          percent(o.max_grade) +
                          fmt(" slope threshold; it got closest at (%.1f, %.1f) m, %.1f m from the end", best[0],
                              best[1], dist(best, end)),
                      best, dist(best, end));
    road.pop_back();
    tiles.pop_back();
    tries = o.tries, regard_dist = true, ++step;
  }
}

}  // namespace worldsmith::roads
