#include "scatter/scatter.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <numeric>
#include <span>
#include <stdexcept>

#include "mesh/bilinear.h"
#include "mesh/error.h"
#include "mesh/huge_pages.h"
#include "mesh/seed.h"

namespace worldsmith::scatter {

const char* reason_name(Reason r) {
  switch (r) {
    case Reason::slope:
      return "slope";
    case Reason::altitude:
      return "altitude";
    case Reason::relative_height:
      return "relative_height";
    case Reason::road:
      return "road";
    case Reason::spacing:
      return "spacing";
    case Reason::priority:
      return "priority";
    case Reason::collision:
      return "collision";
    case Reason::count:
      return "count";
    case Reason::no_ground:
      return "no_ground";
  }
  return "?";
}

namespace {

using Vec3 = std::array<double, 3>;
using mesh::BigVector;  // first touches of big arrays cost far less in huge pages
using clock_type = std::chrono::steady_clock;

// Counter-based hashing: every random choice is a function of (seed, cell, slot, purpose).
constexpr auto mix = mesh::splitmix64;
std::uint64_t hash(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  return mix(mix(mix(mix(seed) ^ a) ^ b) ^ c);
}
constexpr auto unit = mesh::unit_interval;
double sq(double v) { return v * v; }

enum Purpose : std::uint64_t { kCount = 1, kX, kY, kRank, kThin, kYaw, kScale };

// What an instance occupies: its transform and its asset.
struct Body {
  Vec3 p{};
  std::array<double, 9> r{};  // column-major
  double s = 1.0;
  int species = 0;
  std::uint64_t rank = 0;
};

Vec3 to_local(const Body& b, const Vec3& w) {
  const double dx = w[0] - b.p[0], dy = w[1] - b.p[1], dz = w[2] - b.p[2];
  const auto& r = b.r;  // R^T * d / s
  return {(r[0] * dx + r[1] * dy + r[2] * dz) / b.s, (r[3] * dx + r[4] * dy + r[5] * dz) / b.s,
          (r[6] * dx + r[7] * dy + r[8] * dz) / b.s};
}
Vec3 to_world(const Body& b, const std::array<float, 3>& l) {
  const auto& r = b.r;
  const double x = l[0] * b.s, y = l[1] * b.s, z = l[2] * b.s;
  return {b.p[0] + r[0] * x + r[3] * y + r[6] * z, b.p[1] + r[1] * x + r[4] * y + r[7] * z,
          b.p[2] + r[2] * x + r[5] * y + r[8] * z};
}

// A species' asset as the collision tests see it.
struct Shape {
  std::unique_ptr<AssetScene> scene;
  std::array<std::array<float, 3>, 2> box{};  // local bounds, slightly widened
  double radius = 0.0;                        // about the base, scale 1
};

bool box_overlaps(const std::array<std::array<float, 3>, 2>& box, const Vec3& lo, const Vec3& hi) {
  for (int a = 0; a < 3; ++a)
    if (hi[a] < box[0][a] || lo[a] > box[1][a]) return false;
  return true;
}

// Segments to cast at an asset, in its frame: those whose box meets its box.
struct Segments {
  std::vector<std::array<float, 3>> from, to;
  void clear() { from.clear(), to.clear(); }
  void add_if_near(const std::array<std::array<float, 3>, 2>& box, const Vec3& p, const Vec3& q) {
    const Vec3 lo{std::min(p[0], q[0]), std::min(p[1], q[1]), std::min(p[2], q[2])};
    const Vec3 hi{std::max(p[0], q[0]), std::max(p[1], q[1]), std::max(p[2], q[2])};
    if (!box_overlaps(box, lo, hi)) return;
    from.push_back({float(p[0]), float(p[1]), float(p[2])});
    to.push_back({float(q[0]), float(q[1]), float(q[2])});
  }
  // Does any cross a triangle of the asset's scene? Counts the casts in rays.
  bool hit(const AssetScene& scene, std::size_t& rays) const {
    rays += from.size();
    return !from.empty() && scene.any_segment_hits(from.data(), to.data(), from.size());
  }
};

// Do `a`'s and `b`'s collision meshes cross? Exact up to float rounding: two
// triangle meshes intersect when an edge of one crosses a triangle of the other.
bool bodies_collide(const Body& a, const Shape& sa, const Body& b, const Shape& sb, std::size_t& rays) {
  const double dx = a.p[0] - b.p[0], dy = a.p[1] - b.p[1], dz = a.p[2] - b.p[2];
  const double reach = a.s * sa.radius + b.s * sb.radius;
  if (dx * dx + dy * dy + dz * dz >= reach * reach) return false;
  auto one_way = [&rays](const Body& from, const Shape& f, const Body& into, const Shape& i) {
    // Broad phase: the corners of `from`'s box, in `into`'s frame, against `into`'s box.
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (int c = 0; c < 8; ++c) {
      const std::array<float, 3> corner{f.box[c & 1][0], f.box[(c >> 1) & 1][1], f.box[(c >> 2) & 1][2]};
      const Vec3 q = to_local(into, to_world(from, corner));
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], q[a]), hi[a] = std::max(hi[a], q[a]);
    }
    if (!box_overlaps(i.box, lo, hi)) return false;
    const AssetMesh& m = f.scene->mesh();
    thread_local std::vector<Vec3> local;
    thread_local Segments segments;
    local.resize(m.positions.size());
    for (std::size_t k = 0; k < local.size(); ++k) local[k] = to_local(into, to_world(from, m.positions[k]));
    segments.clear();
    for (const auto& e : f.scene->edges()) segments.add_if_near(i.box, local[e[0]], local[e[1]]);
    return segments.hit(*i.scene, rays);
  };
  if (one_way(b, sb, a, sa) || one_way(a, sa, b, sb)) return true;
  // No triangles cross: the meshes are apart, or one closed mesh holds the other whole.
  auto inside = [](const Body& outer, const Shape& o, const Body& inner, const Shape& i) {
    if (!o.scene->closed()) return false;
    const Vec3 q = to_local(outer, to_world(inner, i.scene->mesh().positions.front()));
    return box_overlaps(o.box, q, q) && o.scene->contains({float(q[0]), float(q[1]), float(q[2])});
  };
  return inside(a, sa, b, sb) || inside(b, sb, a, sa);
}

// A uniform grid of items over the world's xy extent.
class Grid {
 public:
  Grid(double x0, double y0, double x1, double y1, double cell) : x0_(x0), y0_(y0), cell_(cell) {
    nx_ = std::max(1, int(std::ceil((x1 - x0) / cell)) + 1);
    ny_ = std::max(1, int(std::ceil((y1 - y0) / cell)) + 1);
    cells_.resize(std::size_t(nx_) * std::size_t(ny_));
  }
  int cx(double x) const { return std::clamp(int(std::floor((x - x0_) / cell_)), 0, nx_ - 1); }
  int cy(double y) const { return std::clamp(int(std::floor((y - y0_) / cell_)), 0, ny_ - 1); }
  void insert(double x, double y, std::uint32_t item) {
    cells_[std::size_t(cy(y)) * std::size_t(nx_) + std::size_t(cx(x))].push_back(item);
  }
  void insert_box(double xa, double ya, double xb, double yb, std::uint32_t item) {
    for (int j = cy(ya); j <= cy(yb); ++j)
      for (int i = cx(xa); i <= cx(xb); ++i) cells_[std::size_t(j) * std::size_t(nx_) + std::size_t(i)].push_back(item);
  }
  // Calls f(item) for every item in the cells meeting the box, cell by cell (a fixed order).
  template <class F>
  void visit(double xa, double ya, double xb, double yb, F&& f) const {
    for (int j = cy(ya); j <= cy(yb); ++j)
      for (int i = cx(xa); i <= cx(xb); ++i)
        for (const std::uint32_t item : cells_[std::size_t(j) * std::size_t(nx_) + std::size_t(i)]) f(item);
  }

 private:
  double x0_, y0_, cell_;
  int nx_ = 1, ny_ = 1;
  std::vector<std::vector<std::uint32_t>> cells_;
};

// Points by cell, built once: items sorted by cell (then by index), visited cell by cell.
class PointIndex {
 public:
  PointIndex(double x0, double y0, double x1, double y1, double cell, std::size_t n,
             const std::function<std::array<double, 2>(std::size_t)>& at)
      : x0_(x0), y0_(y0), cell_(cell) {
    nx_ = std::max(1, int(std::ceil((x1 - x0) / cell)) + 1);
    ny_ = std::max(1, int(std::ceil((y1 - y0) / cell)) + 1);
    start_.assign(std::size_t(nx_) * std::size_t(ny_) + 1, 0);
    std::vector<std::uint32_t> cell_of(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto p = at(k);
      cell_of[k] = std::uint32_t(std::size_t(cy(p[1])) * std::size_t(nx_) + std::size_t(cx(p[0])));
      ++start_[cell_of[k] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    items_.resize(n);
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t k = 0; k < n; ++k) items_[fill[cell_of[k]]++] = std::uint32_t(k);
  }
  template <class F>
  void visit(double xa, double ya, double xb, double yb, F&& f) const {
    for (int j = cy(ya); j <= cy(yb); ++j)
      for (int i = cx(xa); i <= cx(xb); ++i) {
        const std::size_t c = std::size_t(j) * std::size_t(nx_) + std::size_t(i);
        for (std::uint32_t k = start_[c]; k < start_[c + 1]; ++k) f(items_[k]);
      }
  }

 private:
  int cx(double x) const { return std::clamp(int(std::floor((x - x0_) / cell_)), 0, nx_ - 1); }
  int cy(double y) const { return std::clamp(int(std::floor((y - y0_) / cell_)), 0, ny_ - 1); }
  double x0_, y0_, cell_;
  int nx_ = 1, ny_ = 1;
  std::vector<std::uint32_t> start_, items_;
};

// Means of the heightfield over square windows, from a summed-area table.
class MeanHeights {
 public:
  explicit MeanHeights(const mesh::Heightfield& f) : f_(f), w_(f.width() + 1) {
    sat_.assign(std::size_t(w_) * std::size_t(f.height() + 1), 0.0);
    for (int j = 0; j < f.height(); ++j) {
      double row = 0.0;
      for (int i = 0; i < f.width(); ++i) {
        row += f.at(i, j);
        sat_[idx(i + 1, j + 1)] = sat_[idx(i + 1, j)] + row;
      }
    }
  }
  double mean(double x, double y, double radius) const {
    const double sp = f_.spacing();
    const int r = std::max(1, int(std::lround(radius / sp)));
    const int ci = int(std::lround((x - f_.origin_x()) / sp)), cj = int(std::lround((y - f_.origin_y()) / sp));
    const int i0 = std::clamp(ci - r, 0, f_.width() - 1), i1 = std::clamp(ci + r, 0, f_.width() - 1);
    const int j0 = std::clamp(cj - r, 0, f_.height() - 1), j1 = std::clamp(cj + r, 0, f_.height() - 1);
    const double sum = sat_[idx(i1 + 1, j1 + 1)] - sat_[idx(i0, j1 + 1)] - sat_[idx(i1 + 1, j0)] + sat_[idx(i0, j0)];
    return sum / (double(i1 - i0 + 1) * double(j1 - j0 + 1));
  }

 private:
  std::size_t idx(int i, int j) const { return std::size_t(j) * std::size_t(w_) + std::size_t(i); }
  const mesh::Heightfield& f_;
  int w_;
  std::vector<double> sat_;
};

// Distances to the road meshes' open edges (the deck outlines).
class RoadEdges {
 public:
  RoadEdges(const TriangleSoup& roads, double x0, double y0, double x1, double y1) : grid_(x0, y0, x1, y1, 16.0) {
    std::vector<std::array<std::uint32_t, 3>> e;  // (lo, hi, count) by vertex pair
    std::vector<std::pair<std::array<std::uint32_t, 2>, int>> all;
    for (const auto& t : roads.triangles)
      for (int k = 0; k < 3; ++k) all.push_back({{std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])}, 1});
    std::sort(all.begin(), all.end());
    for (std::size_t k = 0; k < all.size();) {
      std::size_t n = k;
      while (n < all.size() && all[n].first == all[k].first) ++n;
      if (n - k == 1) {
        const auto& a = roads.positions[all[k].first[0]];
        const auto& b = roads.positions[all[k].first[1]];
        segments_.push_back({a[0], a[1], b[0], b[1]});
        grid_.insert_box(std::min(a[0], b[0]), std::min(a[1], b[1]), std::max(a[0], b[0]), std::max(a[1], b[1]),
                         std::uint32_t(segments_.size() - 1));
      }
      k = n;
    }
  }
  bool empty() const { return segments_.empty(); }
  // Unsigned distance from (x, y) to the nearest open edge, or `cap` when none is nearer.
  double distance(double x, double y, double cap) const {
    double best2 = cap * cap;
    grid_.visit(x - cap, y - cap, x + cap, y + cap, [&](std::uint32_t s) {
      const auto& g = segments_[s];
      const double ux = g[2] - g[0], uy = g[3] - g[1], len2 = ux * ux + uy * uy;
      double t = len2 > 0.0 ? ((x - g[0]) * ux + (y - g[1]) * uy) / len2 : 0.0;
      t = std::clamp(t, 0.0, 1.0);
      const double dx = g[0] + t * ux - x, dy = g[1] + t * uy - y;
      best2 = std::min(best2, dx * dx + dy * dy);
    });
    return std::sqrt(best2);
  }

 private:
  Grid grid_;
  std::vector<std::array<double, 4>> segments_;
};

// Road triangles by cell, for the deck collision broad phase.
class RoadTriangles {
 public:
  RoadTriangles(const TriangleSoup& roads, double x0, double y0, double x1, double y1)
      : soup_(roads), grid_(x0, y0, x1, y1, 8.0) {
    for (std::size_t k = 0; k < roads.triangles.size(); ++k) {
      Vec3 lo, hi;
      bounds(k, lo, hi);
      grid_.insert_box(lo[0], lo[1], hi[0], hi[1], std::uint32_t(k));
    }
  }
  void bounds(std::size_t k, Vec3& lo, Vec3& hi) const {
    const auto& t = soup_.triangles[k];
    lo = hi = soup_.positions[t[0]];
    for (int v = 1; v < 3; ++v)
      for (int a = 0; a < 3; ++a)
        lo[a] = std::min(lo[a], soup_.positions[t[v]][a]), hi[a] = std::max(hi[a], soup_.positions[t[v]][a]);
  }
  // Does the body's collision mesh cross a road triangle?
  bool collide(const Body& b, const Shape& shape, const GroundScene& ground, std::size_t& rays) const {
    if (soup_.triangles.empty()) return false;
    const double r = b.s * shape.radius;
    thread_local std::vector<std::uint32_t> near;
    near.clear();
    grid_.visit(b.p[0] - r, b.p[1] - r, b.p[0] + r, b.p[1] + r, [&](std::uint32_t k) {
      Vec3 lo, hi;
      bounds(k, lo, hi);
      if (hi[0] >= b.p[0] - r && lo[0] <= b.p[0] + r && hi[1] >= b.p[1] - r && lo[1] <= b.p[1] + r &&
          hi[2] >= b.p[2] - r && lo[2] <= b.p[2] + r)
        near.push_back(k);
    });
    if (near.empty()) return false;
    std::sort(near.begin(), near.end());
    near.erase(std::unique(near.begin(), near.end()), near.end());
    // The road's edges through the asset ...
    thread_local Segments segments;
    segments.clear();
    for (const std::uint32_t k : near) {
      const auto& t = soup_.triangles[k];
      for (int e = 0; e < 3; ++e)
        segments.add_if_near(shape.box, to_local(b, soup_.positions[t[e]]),
                             to_local(b, soup_.positions[t[(e + 1) % 3]]));
    }
    if (segments.hit(*shape.scene, rays)) return true;
    // ... and the asset's edges through the road.
    const AssetMesh& m = shape.scene->mesh();
    std::vector<Vec3> w(m.positions.size());
    for (std::size_t k = 0; k < w.size(); ++k) w[k] = to_world(b, m.positions[k]);
    std::vector<Vec3> a, c;
    for (const auto& e : shape.scene->edges()) a.push_back(w[e[0]]), c.push_back(w[e[1]]);
    rays += a.size();
    return ground.road_segments_hit(a.data(), c.data(), a.size());
  }

 private:
  const TriangleSoup& soup_;
  Grid grid_;
};

// The rotation taking +Z to the unit vector u (the shortest arc), column-major.
std::array<double, 9> tilt_to(const Vec3& u) {
  const double k = 1.0 / (1.0 + u[2]);
  return {1.0 - u[0] * u[0] * k,
          -u[0] * u[1] * k,
          -u[0],  // image of X
          -u[0] * u[1] * k,
          1.0 - u[1] * u[1] * k,
          -u[1],  // image of Y
          u[0],
          u[1],
          u[2]};  // image of Z
}
std::array<double, 9> multiply(const std::array<double, 9>& a, const std::array<double, 9>& b) {
  std::array<double, 9> c{};
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row)
      c[col * 3 + row] =
          a[0 * 3 + row] * b[col * 3 + 0] + a[1 * 3 + row] * b[col * 3 + 1] + a[2 * 3 + row] * b[col * 3 + 2];
  return c;
}

struct Candidate {
  double x = 0.0, y = 0.0;
  std::uint64_t rank = 0;
  std::uint64_t key = 0;  // cell and slot: breaks rank ties
  std::optional<GroundHit> hit;
};

// The density at world (x, y), bilinear between samples, edges clamped; none: 1.
double density_at(const DensityRow& density, const mesh::Heightfield& f, double x, double y) {
  if (!density) return 1.0;
  auto at = [&](int i, int j) {
    float v = 0.0f;
    density(j, i, i + 1, &v);
    return v;
  };
  return mesh::bilinear(at, (x - f.origin_x()) / f.spacing(), (y - f.origin_y()) / f.spacing(), f.width(), f.height());
}

// Candidates of one species: a jittered grid whose cells each hold the expected
// number of points (one more with the fractional chance), thinned by the density
// map. Cells are only a way to count: the points carry no trace of them.
BigVector<Candidate> candidates(const SpeciesRules& s, const DensityRow& density, const mesh::Heightfield& f,
                                double per_m2) {
  if (!(per_m2 > 0.0)) return {};
  // A Poisson-disk set of this spacing holds at most about 0.7 per spacing^2:
  // more than 4 candidates per spacing^2 would only slow the choice down.
  per_m2 = std::min(per_m2, max_candidates_per_m2(s.spacing));
  const double x0 = f.origin_x(), y0 = f.origin_y();
  const double x1 = f.x_of(f.width() - 1), y1 = f.y_of(f.height() - 1);
  const double g = std::clamp(std::sqrt(4.0 / per_m2), 0.05, 1024.0);
  const double lambda = per_m2 * g * g;
  const auto nx = std::int64_t(std::ceil((x1 - x0) / g)), ny = std::int64_t(std::ceil((y1 - y0) / g));
  const double expected = double(nx) * double(ny) * lambda;
  if (expected > 2.0e8)
    throw InputError("scatter: species \"" + s.name + "\" would need " + std::to_string(std::int64_t(expected)) +
                     " candidates (more than 200 million): lower its density");
  std::vector<std::vector<Candidate>> rows(std::size_t(std::max<std::int64_t>(ny, 0)));
  tbb::parallel_for(std::int64_t(0), ny, [&](std::int64_t j) {
    auto& out = rows[std::size_t(j)];
    for (std::int64_t i = 0; i < nx; ++i) {
      const std::uint64_t cell = std::uint64_t(j) * std::uint64_t(nx) + std::uint64_t(i);
      const auto whole = std::int64_t(lambda);
      const std::int64_t n = whole + (unit(hash(s.seed, cell, 0, kCount)) < lambda - double(whole) ? 1 : 0);
      for (std::int64_t k = 0; k < n; ++k) {
        Candidate c;
        c.x = x0 + (double(i) + unit(hash(s.seed, cell, std::uint64_t(k), kX))) * g;
        c.y = y0 + (double(j) + unit(hash(s.seed, cell, std::uint64_t(k), kY))) * g;
        if (c.x > x1 || c.y > y1) continue;
        if (unit(hash(s.seed, cell, std::uint64_t(k), kThin)) >= density_at(density, f, c.x, c.y)) continue;
        c.rank = hash(s.seed, cell, std::uint64_t(k), kRank);
        c.key = (cell << 16) | std::uint64_t(k);
        out.push_back(c);
      }
    }
  });
  std::size_t n = 0;
  for (const auto& r : rows) n += r.size();
  BigVector<Candidate> all;
  all.reserve(n);
  for (auto& r : rows) all.insert(all.end(), r.begin(), r.end());
  return all;
}

// What every species is placed in, built once: the extent, the assets'
// shapes, and what the rules of the place measure.
struct World {
  explicit World(const ScatterInput& input);
  const ScatterInput& in;
  const mesh::Heightfield& f;
  const GroundScene& ground;
  double x0, y0, x1, y1;
  std::vector<Shape> shapes;           // per asset
  std::unique_ptr<MeanHeights> means;  // only when a species has a relative-height rule
  RoadEdges road_edges;
  RoadTriangles road_tris;
  const Shape& shape(const SpeciesRules& s) const { return shapes[std::size_t(s.asset)]; }
};

std::vector<Shape> shapes_of(const std::vector<Asset>& assets) {
  std::vector<Shape> shapes(assets.size());
  for (std::size_t a = 0; a < assets.size(); ++a) {
    shapes[a].scene = std::make_unique<AssetScene>(assets[a].collision);
    shapes[a].radius = assets[a].collision.radius();
    shapes[a].box = assets[a].collision.bounds();
    for (int c = 0; c < 3; ++c) shapes[a].box[0][c] -= 1e-4f, shapes[a].box[1][c] += 1e-4f;
  }
  return shapes;
}

bool any_relative_height(const std::vector<SpeciesRules>& species) {
  return std::any_of(species.begin(), species.end(), [](const SpeciesRules& s) {
    return s.relative_height.min > -1e299 || s.relative_height.max < 1e299;
  });
}

World::World(const ScatterInput& input)
    : in(input),
      f(*input.heights),
      ground(*input.ground),
      x0(f.origin_x()),
      y0(f.origin_y()),
      x1(f.x_of(f.width() - 1)),
      y1(f.y_of(f.height() - 1)),
      shapes(shapes_of(input.assets)),
      means(any_relative_height(input.species) ? std::make_unique<MeanHeights>(f) : nullptr),
      road_edges(ground.roads(), x0, y0, x1, y1),
      road_tris(ground.roads(), x0, y0, x1, y1) {}

// Higher priority first; ties keep input order.
std::vector<std::size_t> priority_order(const std::vector<SpeciesRules>& species) {
  std::vector<std::size_t> order(species.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return species[a].priority > species[b].priority; });
  return order;
}

// Every species placed so far, for the rules of the ones after.
struct Placed {
  BigVector<Body> bodies;
  PointIndex grid;
  double reach = 0.0;  // the largest radius of influence of anything placed
};

PointIndex index_bodies(const World& w, const BigVector<Body>& bodies) {
  return PointIndex(w.x0, w.y0, w.x1, w.y1, 8.0, bodies.size(), [&](std::size_t k) {
    return std::array<double, 2>{bodies[k].p[0], bodies[k].p[1]};
  });
}

// One species' share of the result.
struct SpeciesOut {
  BigVector<Instance> instances;  // by rank
  std::vector<Rejected> rejected;
};

// Adds each phase's wall time to the species' stats, and the whole at the end.
class PhaseClock {
 public:
  explicit PhaseClock(SpeciesStats& st) : st_(st), start_(clock_type::now()), last_(start_) {}
  void lap(int phase) {
    const auto now = clock_type::now();
    st_.phase_seconds[std::size_t(phase)] += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }
  void stop() { st_.seconds = std::chrono::duration<double>(clock_type::now() - start_).count(); }

 private:
  SpeciesStats& st_;
  clock_type::time_point start_, last_;
};

// The density to draw candidates at: the species' own, or with a count, twice
// the count over the area the density allows (summed row after row, in order).
double candidates_per_m2(const SpeciesRules& s, const DensityRow& density, const mesh::Heightfield& f) {
  if (s.count < 0) return s.density;
  const int w = f.width(), h = f.height();
  double area = double(w) * double(h);
  if (density) {
    area = 0.0;
    constexpr int kBand = 64;  // rows made side by side, then added in order
    std::vector<float> band(std::size_t(kBand) * std::size_t(w));
    for (int j0 = 0; j0 < h; j0 += kBand) {
      const int j1 = std::min(h, j0 + kBand);
      tbb::parallel_for(j0, j1, [&](int j) { density(j, 0, w, band.data() + std::size_t(j - j0) * std::size_t(w)); });
      for (std::size_t k = 0; k < std::size_t(j1 - j0) * std::size_t(w); ++k) area += double(band[k]);
    }
  }
  area *= f.spacing() * f.spacing();
  return area > 0.0 ? 2.0 * double(s.count) / area : 0.0;
}

// 1. Ground: one ray each, in packets, in the candidates' row order (coherent
// rays); then the candidates into rank order. Returns the casts' wall time.
double cast_to_ground(const GroundScene& ground, BigVector<Candidate>& cand) {
  const auto tg = clock_type::now();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cand.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::vector<double> xs, ys;
                      std::vector<std::optional<GroundHit>> h(r.size());
                      for (std::size_t k = r.begin(); k < r.end(); ++k)
                        xs.push_back(cand[k].x), ys.push_back(cand[k].y);
                      ground.cast_down(xs.data(), ys.data(), xs.size(), h.data());
                      for (std::size_t k = r.begin(); k < r.end(); ++k) cand[k].hit = h[k - r.begin()];
                    });
  const double seconds = std::chrono::duration<double>(clock_type::now() - tg).count();
  tbb::parallel_sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
    return a.rank != b.rank ? a.rank < b.rank : a.key < b.key;
  });
  return seconds;
}

constexpr int kAlive = -1;  // no rule has refused the candidate (yet)

// Per candidate: kAlive or the Reason it was refused, and where it would stand.
struct Judged {
  BigVector<int> verdict;
  BigVector<Body> body;
};

// A species' rules of the place in the form they are tested in.
struct PlaceLimits {
  explicit PlaceLimits(const SpeciesRules& s)
      : slope_cos_min(std::cos(s.slope_deg.max * std::numbers::pi / 180.0)),
        slope_cos_max(std::cos(s.slope_deg.min * std::numbers::pi / 180.0)) {
    for (double v : {s.road_distance.min, s.road_distance.max})
      if (std::abs(v) < 1e299) road_cap = std::max(road_cap, std::abs(v) + 1.0);
  }
  double slope_cos_min, slope_cos_max;
  double road_cap = 0.0;  // road distances past this are all "far"
};

// 2. The rules of the place: kAlive, or why the ground under the candidate refuses it.
int place_verdict(const World& w, const SpeciesRules& s, const PlaceLimits& lim, const Candidate& c) {
  if (!c.hit) return int(Reason::no_ground);
  const GroundHit& h = *c.hit;
  if (!s.altitude.contains(h.z)) return int(Reason::altitude);
  // Compare cosines with a little slack so a rule of [0, 90] never refuses by rounding.
  if (h.normal[2] < lim.slope_cos_min - 1e-12 || h.normal[2] > lim.slope_cos_max + 1e-12) return int(Reason::slope);
  if (w.means && !s.relative_height.contains(h.z - w.means->mean(c.x, c.y, s.relative_radius)))
    return int(Reason::relative_height);
  if (!w.road_edges.empty() || h.road) {
    const double cap = lim.road_cap > 0.0 ? lim.road_cap : 1.0;
    double d = w.road_edges.distance(c.x, c.y, cap);
    if (d >= cap) d = 1e300;  // farther than any bound asks about
    if (h.road) d = -d;
    if (!s.road_distance.contains(d)) return int(Reason::road);
  }  // a world without roads: the rule has nothing to measure
  return kAlive;
}

// Where a candidate that the ground allows would stand: on its hit, yawed and
// scaled by its key, leaning towards the ground's normal by `align`.
Body pose(const SpeciesRules& s, std::size_t si, const Candidate& c) {
  const GroundHit& h = *c.hit;
  Body b;
  b.species = int(si);
  b.rank = c.rank;
  b.p = {c.x, c.y, h.z};
  const std::uint64_t key = c.key;
  const double yaw =
      (s.yaw_deg.min + unit(hash(s.seed, key, 0, kYaw)) * (s.yaw_deg.max - s.yaw_deg.min)) * std::numbers::pi / 180.0;
  b.s = s.scale.min + unit(hash(s.seed, key, 0, kScale)) * (s.scale.max - s.scale.min);
  Vec3 up{s.align * h.normal[0], s.align * h.normal[1], 1.0 - s.align + s.align * h.normal[2]};
  const double len = std::sqrt(up[0] * up[0] + up[1] * up[1] + up[2] * up[2]);
  for (double& v : up) v /= len;
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  b.r = multiply(tilt_to(up), {cy, sy, 0.0, -sy, cy, 0.0, 0.0, 0.0, 1.0});
  return b;
}

// 3. What earlier (higher priority) species hold: kAlive, or priority,
// spacing or collision. Counts the collision casts in rays.
int earlier_verdict(const World& w, const Placed& placed, const SpeciesRules& s, const Shape& shape, const Body& b,
                    std::size_t& rays) {
  const double x = b.p[0], y = b.p[1];
  const double q = std::max({s.spacing_others, placed.reach + b.s * shape.radius});
  int why = kAlive;
  placed.grid.visit(x - q, y - q, x + q, y + q, [&](std::uint32_t p) {
    if (why == int(Reason::priority)) return;
    const Body& o = placed.bodies[p];
    const SpeciesRules& os = w.in.species[std::size_t(o.species)];
    const double d2 = sq(o.p[0] - x) + sq(o.p[1] - y);
    if (d2 < sq(os.priority_radius))
      why = int(Reason::priority);
    else if (why == kAlive && d2 < sq(std::max(s.spacing_others, os.spacing_others)))
      why = int(Reason::spacing);
  });
  if (why == kAlive && s.collide)
    placed.grid.visit(x - q, y - q, x + q, y + q, [&](std::uint32_t p) {
      if (why != kAlive) return;
      const Body& o = placed.bodies[p];
      const SpeciesRules& os = w.in.species[std::size_t(o.species)];
      if (os.collide && bodies_collide(b, shape, o, w.shape(os), rays)) why = int(Reason::collision);
    });
  return why;
}

// 2. and 3. for every candidate: the place, the pose, the road decks it may
// not cross, and the earlier species. Adds the collision casts to rays.
Judged judge(const World& w, std::size_t si, const BigVector<Candidate>& cand, const Placed& placed,
             std::size_t& rays) {
  const SpeciesRules& s = w.in.species[si];
  const Shape& shape = w.shape(s);
  const PlaceLimits lim(s);
  Judged j{BigVector<int>(cand.size(), kAlive), BigVector<Body>(cand.size())};
  std::atomic<std::size_t> collision_rays{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cand.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::size_t local_rays = 0;
                      for (std::size_t k = r.begin(); k < r.end(); ++k) {
                        if ((j.verdict[k] = place_verdict(w, s, lim, cand[k])) != kAlive) continue;
                        const Body& b = j.body[k] = pose(s, si, cand[k]);
                        if (s.collide && w.road_tris.collide(b, shape, w.ground, local_rays)) {
                          j.verdict[k] = int(Reason::collision);
                          continue;
                        }
                        j.verdict[k] = earlier_verdict(w, placed, s, shape, b, local_rays);
                      }
                      collision_rays += local_rays;
                    });
  rays += collision_rays.load();
  return j;
}

// Each alive candidate's earlier-ranked neighbours within reach, sorted, as
// spans of one array (counted, then filled).
struct Neighbours {
  std::vector<std::uint32_t> first, earlier;  // alive a's: earlier[first[a] .. first[a + 1])
};

Neighbours earlier_neighbours(const World& w, const BigVector<Candidate>& cand, const std::vector<std::uint32_t>& alive,
                              double reach) {
  const PointIndex own(w.x0, w.y0, w.x1, w.y1, std::max(reach, 0.5), alive.size(), [&](std::size_t a) {
    return std::array<double, 2>{cand[alive[a]].x, cand[alive[a]].y};
  });
  Neighbours nb;
  nb.first.assign(alive.size() + 1, 0);
  auto visit = [&](std::size_t a, auto&& f) {
    const Candidate& c = cand[alive[a]];
    own.visit(c.x - reach, c.y - reach, c.x + reach, c.y + reach, [&](std::uint32_t o) {
      if (o < a && sq(cand[alive[o]].x - c.x) + sq(cand[alive[o]].y - c.y) < sq(reach)) f(o);
    });
  };
  tbb::parallel_for(std::size_t(0), alive.size(), [&](std::size_t a) {
    std::uint32_t n = 0;
    visit(a, [&](std::uint32_t) { ++n; });
    nb.first[a + 1] = n;
  });
  for (std::size_t a = 0; a < alive.size(); ++a) nb.first[a + 1] += nb.first[a];
  nb.earlier.resize(nb.first.back());
  tbb::parallel_for(std::size_t(0), alive.size(), [&](std::size_t a) {
    std::uint32_t at = nb.first[a];
    visit(a, [&](std::uint32_t o) { nb.earlier[at++] = o; });
    std::sort(nb.earlier.begin() + nb.first[a], nb.earlier.begin() + nb.first[a + 1]);
  });
  return nb;
}

enum : std::uint8_t { kOpen, kKept, kSpaced, kCollided };

// The greedy choice in rank order (each candidate kept unless an
// earlier-ranked kept one conflicts with it), found in parallel rounds. A
// candidate is decided once every earlier neighbour is, so the result is the
// sequential one at any thread count. Returns each alive candidate's state.
std::vector<std::uint8_t> greedy_rounds(const SpeciesRules& s, const Shape& shape, const BigVector<Candidate>& cand,
                                        const Judged& j, const std::vector<std::uint32_t>& alive, const Neighbours& nb,
                                        std::size_t& rounds, std::size_t& rays) {
  const auto& first = nb.first;
  const auto& earlier = nb.earlier;
  std::vector<std::uint8_t> state(alive.size(), kOpen), next(alive.size(), kOpen);
  std::vector<std::uint32_t> cursor(first.begin(), first.end() - 1), open(alive.size());
  std::iota(open.begin(), open.end(), 0u);
  std::atomic<std::size_t> collision_rays{0};
  while (!open.empty()) {
    ++rounds;
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, open.size(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
          std::size_t local_rays = 0;
          for (std::size_t n = r.begin(); n < r.end(); ++n) {
            const std::uint32_t a = open[n];
            auto& cur = cursor[a];
            while (cur < first[a + 1] && state[earlier[cur]] != kOpen) ++cur;
            if (cur < first[a + 1]) continue;  // wait for an earlier neighbour
            std::uint8_t v = kKept;
            const Candidate& c = cand[alive[a]];
            const std::span<const std::uint32_t> mine(earlier.data() + first[a], first[a + 1] - first[a]);
            for (const std::uint32_t o : mine)
              if (state[o] == kKept && sq(cand[alive[o]].x - c.x) + sq(cand[alive[o]].y - c.y) < sq(s.spacing)) {
                v = kSpaced;
                break;
              }
            if (v == kKept && s.collide)
              for (const std::uint32_t o : mine)
                if (state[o] == kKept && bodies_collide(j.body[alive[a]], shape, j.body[alive[o]], shape, local_rays)) {
                  v = kCollided;
                  break;
                }
            next[a] = v;
          }
          collision_rays += local_rays;
        });
    std::vector<std::uint32_t> still;
    for (const std::uint32_t a : open)
      if (next[a] == kOpen)
        still.push_back(a);
      else
        state[a] = next[a];
    open.swap(still);
  }
  rays += collision_rays.load();
  return state;
}

// 4. Among the species itself: the greedy choice over the candidates still
// alive, then the count. Refuses the rest in j; returns how many are kept.
std::size_t choose_own(const World& w, std::size_t si, const BigVector<Candidate>& cand, Judged& j, std::size_t& rounds,
                       std::size_t& rays) {
  const SpeciesRules& s = w.in.species[si];
  const Shape& shape = w.shape(s);
  std::vector<std::uint32_t> alive;
  for (std::size_t k = 0; k < cand.size(); ++k)
    if (j.verdict[k] == kAlive) alive.push_back(std::uint32_t(k));
  const double reach = std::max(s.spacing, s.collide ? 2.0 * s.scale.max * shape.radius : 0.0);
  const Neighbours nb = earlier_neighbours(w, cand, alive, reach);
  const std::vector<std::uint8_t> state = greedy_rounds(s, shape, cand, j, alive, nb, rounds, rays);
  std::size_t kept = 0;
  for (std::uint32_t a = 0; a < alive.size(); ++a) {
    const std::size_t k = alive[a];
    if (state[a] == kSpaced)
      j.verdict[k] = int(Reason::spacing);
    else if (state[a] == kCollided)
      j.verdict[k] = int(Reason::collision);
    else if (s.count >= 0 && std::int64_t(kept) >= s.count)
      j.verdict[k] = int(Reason::count);
    else
      ++kept;
  }
  return kept;
}

// 5. Keep them, in rank order, for the species after; the rest counted by reason.
void keep(const World& w, std::size_t si, const BigVector<Candidate>& cand, const Judged& j, std::size_t kept,
          SpeciesStats& st, SpeciesOut& out, Placed& placed) {
  const SpeciesRules& s = w.in.species[si];
  out.instances.reserve(kept);
  placed.bodies.reserve(placed.bodies.size() + kept);
  for (std::size_t k = 0; k < cand.size(); ++k) {
    if (j.verdict[k] != kAlive) {
      ++st.rejected[std::size_t(j.verdict[k])];
      if (w.in.keep_rejected)
        out.rejected.push_back(
            {int(si), {cand[k].x, cand[k].y, cand[k].hit ? cand[k].hit->z : 0.0}, Reason(j.verdict[k])});
      continue;
    }
    const Body& b = j.body[k];
    out.instances.push_back({int(si), b.p, b.r, b.s, b.rank});
    placed.bodies.push_back(b);
  }
  placed.grid = index_bodies(w, placed.bodies);
  st.placed = out.instances.size();
  placed.reach =
      std::max({placed.reach, s.priority_radius, s.spacing_others, s.collide ? s.scale.max * w.shape(s).radius : 0.0});
}

// One species through the phases, each timed: candidates, the ground, the
// rules of the place and of earlier species, its own choice, keeping them.
SpeciesOut place_species(const World& w, std::size_t si, Placed& placed, SpeciesStats& st, double& ground_seconds) {
  PhaseClock clock(st);
  const SpeciesRules& s = w.in.species[si];
  BigVector<Candidate> cand;
  {
    const DensityRow density = w.in.density ? w.in.density(si) : DensityRow{};
    cand = candidates(s, density, w.f, candidates_per_m2(s, density, w.f));
  }
  st.candidates = cand.size();
  clock.lap(0);
  ground_seconds += cast_to_ground(w.ground, cand);
  st.ground_rays = cand.size();
  clock.lap(1);
  Judged j = judge(w, si, cand, placed, st.collision_rays);
  clock.lap(2);
  const std::size_t kept = choose_own(w, si, cand, j, st.rounds, st.collision_rays);
  clock.lap(3);
  SpeciesOut out;
  keep(w, si, cand, j, kept, st, out, placed);
  clock.lap(4);
  clock.stop();
  return out;
}

}  // namespace

ScatterResult scatter(const ScatterInput& in, const std::function<void(double)>& progress) {
  if (!in.heights || !in.ground) throw std::invalid_argument("scatter: a heightfield and a ground scene are needed");
  const World w(in);
  const std::size_t ns = in.species.size();
  ScatterResult result;
  result.stats.resize(ns);
  Placed placed{{}, index_bodies(w, {}), 0.0};
  std::vector<SpeciesOut> per_species(ns);
  const std::vector<std::size_t> order = priority_order(in.species);
  for (std::size_t step = 0; step < ns; ++step) {
    const std::size_t si = order[step];
    per_species[si] = place_species(w, si, placed, result.stats[si], result.ground_seconds);
    result.ground_rays += result.stats[si].ground_rays;
    result.collision_rays += result.stats[si].collision_rays;
    if (progress) progress(double(step + 1) / double(ns));
  }
  // In species (input) order; within one, by rank.
  std::size_t total = 0;
  for (const auto& p : per_species) total += p.instances.size();
  result.instances.reserve(total);
  for (const auto& p : per_species) {
    result.instances.insert(result.instances.end(), p.instances.begin(), p.instances.end());
    result.rejected.insert(result.rejected.end(), p.rejected.begin(), p.rejected.end());
  }
  return result;
}

}  // namespace worldsmith::scatter
