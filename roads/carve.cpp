// The one translation unit that includes OpenVDB.
#include "roads/carve.h"

#include <openvdb/openvdb.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <sstream>

#include "mesh/bilinear.h"
#include "mesh/error.h"

namespace worldsmith::roads {

struct RoadDistance::Grid {
  openvdb::FloatGrid::Ptr sdf;  // voxel (i, j, 0) is sample (i, j)
};

RoadDistance::RoadDistance() = default;
RoadDistance::~RoadDistance() = default;
RoadDistance::RoadDistance(RoadDistance&&) noexcept = default;
RoadDistance& RoadDistance::operator=(RoadDistance&&) noexcept = default;

std::size_t RoadDistance::active_voxels() const { return grid_ ? std::size_t(grid_->sdf->activeVoxelCount()) : 0; }

double RoadDistance::at(double x, double y) const {
  if (!grid_) return band_;
  const openvdb::Vec3d p = grid_->sdf->transform().worldToIndex(openvdb::Vec3d(x, y, 0.0));
  auto acc = grid_->sdf->getConstAccessor();
  // Unbounded: outside the narrow band the accessor answers the background.
  return mesh::bilinear([&](int i, int j) { return acc.getValue(openvdb::Coord(i, j, 0)); }, p.x(), p.y());
}

namespace {

// Where a point lies relative to one road: signed distance from its deck
// edge, lateral offset (positive left) and the crown height there.
struct Placement {
  double sd = 0.0, lateral = 0.0, crown_z = 0.0, superelevation = 0.0;
};

Placement place(const Road& r, int segment, double x, double y) {
  const int n = int(r.centerline.size()) - 1;
  double best = 1e300, best_t = 0.0;
  int best_s = 0;
  // VDB's closest polygon, then the exact nearest point among its neighbours.
  for (int s = std::max(0, segment - 3); s <= std::min(n - 1, segment + 3); ++s) {
    const auto &a = r.centerline[std::size_t(s)], &b = r.centerline[std::size_t(s + 1)];
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    const double t = std::clamp(((x - a[0]) * dx + (y - a[1]) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
    const double d = std::hypot(x - a[0] - t * dx, y - a[1] - t * dy);
    if (d < best) best = d, best_t = t, best_s = s;
  }
  const auto &a = r.centerline[std::size_t(best_s)], &b = r.centerline[std::size_t(best_s + 1)];
  const double dx = b[0] - a[0], dy = b[1] - a[1], len = std::hypot(dx, dy);
  const double along = ((x - a[0]) * dx + (y - a[1]) * dy) / len;  // from a
  Placement p;
  p.lateral = (dx * (y - a[1]) - dy * (x - a[0])) / len;
  p.crown_z = a[2] + (b[2] - a[2]) * best_t;
  if (!r.superelevation.empty())
    p.superelevation = r.superelevation[std::size_t(best_s)] +
                       (r.superelevation[std::size_t(best_s + 1)] - r.superelevation[std::size_t(best_s)]) * best_t;
  const double half = r.params.outer();
  // Beyond the ends the deck stops square: distance to the end cap.
  const double beyond = best_s == 0 && along < 0 ? -along : best_s == n - 1 && along > len ? along - len : 0.0;
  p.sd = beyond > 0 ? std::hypot(beyond, std::max(0.0, std::fabs(p.lateral) - half)) : std::fabs(p.lateral) - half;
  return p;
}

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Deck outlines must not cross, themselves or each other (only share the
// vertices and edges of a junction): the terrain's constraints could not
// hold them. A sweep over the segments sorted by their west end.
void check_outlines(std::span<const Road> roads) {
  struct Seg {
    Vec3 a, b;
    std::size_t road;
    double x0, x1;
  };
  std::vector<Seg> segs;
  for (std::size_t r = 0; r < roads.size(); ++r) {
    const auto& p = roads[r].outline.points;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3 &a = p[i], &b = p[(i + 1) % p.size()];
      segs.push_back({a, b, r, std::min(a[0], b[0]), std::max(a[0], b[0])});
    }
  }
  std::sort(segs.begin(), segs.end(),
            [](const Seg& u, const Seg& v) { return u.x0 < v.x0 || (u.x0 == v.x0 && u.x1 < v.x1); });
  auto orient = [](const Vec3& a, const Vec3& b, const Vec3& c) {
    const double v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    return v > 0 ? 1 : v < 0 ? -1 : 0;
  };
  for (std::size_t i = 0; i < segs.size(); ++i)
    for (std::size_t j = i + 1; j < segs.size() && segs[j].x0 <= segs[i].x1; ++j) {
      const Seg &u = segs[i], &v = segs[j];
      if (u.a == v.a || u.a == v.b || u.b == v.a || u.b == v.b) continue;  // neighbours, or a junction's shared vertex
      if (std::max(u.a[1], u.b[1]) < std::min(v.a[1], v.b[1]) || std::max(v.a[1], v.b[1]) < std::min(u.a[1], u.b[1]))
        continue;
      const int o1 = orient(u.a, u.b, v.a), o2 = orient(u.a, u.b, v.b), o3 = orient(v.a, v.b, u.a),
                o4 = orient(v.a, v.b, u.b);
      if (o1 * o2 > 0 || o3 * o4 > 0 || (o1 == 0 && o2 == 0)) continue;  // apart, or collinear (a shared junction edge)
      std::ostringstream s;
      s.setf(std::ios::fixed);
      s.precision(1);
      if (u.road == v.road)
        s << "road \"" << roads[u.road].params.name << "\" crosses itself near (" << u.a[0] << ", " << u.a[1]
          << "); move its points so that it does not loop over itself";
      else
        s << "roads \"" << roads[std::min(u.road, v.road)].params.name << "\" and \""
          << roads[std::max(u.road, v.road)].params.name << "\" overlap near (" << u.a[0] << ", " << u.a[1]
          << "); roads may end on or cross an earlier road (its deck is the junction), but their decks may not run "
             "into each other otherwise";
      throw InputError(s.str());
    }
}

// Which road's deck covers each sample (road index + 1, 0 for none), held
// for the decks' samples alone. Two roads' decks on one sample would need a
// crossing surface: refuse clearly.
openvdb::Int32Grid deck_owners(const mesh::Heightfield& field, std::span<const Road> roads) {
  openvdb::Int32Grid owner(0);
  auto at = owner.getAccessor();
  for (std::size_t r = 0; r < roads.size(); ++r)
    // Shrunk a little, so decks that only touch (a junction) share no sample.
    for_each_deck_sample(roads[r], field, 1e-4, [&](int x, int y) {
      const openvdb::Coord c(x, y, 0);
      const int o = at.getValue(c);
      if (o != 0 && o != int(r) + 1) {
        std::ostringstream s;
        s.setf(std::ios::fixed);
        s.precision(1);
        s << "roads \"" << roads[std::size_t(o - 1)].params.name << "\" and \"" << roads[r].params.name
          << "\" overlap near (" << field.x_of(x) << ", " << field.y_of(y)
          << "); roads may end on or cross an earlier road (its deck is the junction), but their decks may not run "
             "into each other otherwise";
        throw InputError(s.str());
      }
      at.setValue(c, int(r) + 1);
    });
  return owner;
}

// The corridors' narrow band, in the plane of the samples: every sample
// nearer than band_voxels (in samples) to a centerline segment becomes an
// active voxel (i, j, 0) of `distance` (metres, unsigned) and of `index` (the
// nearest segment, ties to the earlier; returned as road and segment). Made
// in 256² blocks in parallel, each from the segments that reach it, then
// written in block order: the same grids at any thread count. (A VDB mesh to
// volume of the segments as vertical quads would grow its band in height too,
// a band's width times over: 7.5 GB and five minutes at 16k² for this plane.)
std::vector<std::pair<int, int>> corridor_band(const mesh::Heightfield& field, std::span<const Road> roads,
                                               float band_voxels, openvdb::FloatGrid& distance,
                                               openvdb::Int32Grid& index) {
  struct Segment {
    double ax, ay, bx, by;  // in samples
  };
  std::vector<Segment> segs;
  std::vector<std::pair<int, int>> owner;  // segment -> (road, its segment)
  const double h = field.spacing();
  for (std::size_t r = 0; r < roads.size(); ++r) {
    const auto& c = roads[r].centerline;
    for (std::size_t k = 0; k + 1 < c.size(); ++k) {
      segs.push_back({(c[k][0] - field.origin_x()) / h, (c[k][1] - field.origin_y()) / h,
                      (c[k + 1][0] - field.origin_x()) / h, (c[k + 1][1] - field.origin_y()) / h});
      owner.emplace_back(int(r), int(k));
    }
  }
  constexpr int kBlock = 256;
  const int w = field.width(), ht = field.height(), bx = (w + kBlock - 1) / kBlock, by = (ht + kBlock - 1) / kBlock;
  const double band = band_voxels;
  std::vector<std::vector<std::uint32_t>> reaching(std::size_t(bx) * std::size_t(by));  // segments per block
  for (std::uint32_t s = 0; s < segs.size(); ++s) {
    const Segment& g = segs[s];
    auto block = [&](double v, int n) { return std::clamp(int(std::floor(v / kBlock)), 0, n - 1); };
    for (int j = block(std::min(g.ay, g.by) - band, by); j <= block(std::max(g.ay, g.by) + band, by); ++j)
      for (int i = block(std::min(g.ax, g.bx) - band, bx); i <= block(std::max(g.ax, g.bx) + band, bx); ++i)
        reaching[std::size_t(j) * std::size_t(bx) + std::size_t(i)].push_back(s);
  }
  struct Voxel {
    openvdb::Coord at;
    float distance;
    std::int32_t segment;
  };
  std::vector<std::vector<Voxel>> found(reaching.size());
  tbb::parallel_for(std::size_t(0), reaching.size(), [&](std::size_t b) {
    if (reaching[b].empty()) return;
    const int x0 = int(b % std::size_t(bx)) * kBlock, y0 = int(b / std::size_t(bx)) * kBlock;
    const int x1 = std::min(w, x0 + kBlock), y1 = std::min(ht, y0 + kBlock), bw = x1 - x0;
    std::vector<double> best(std::size_t(bw) * std::size_t(y1 - y0), band);
    std::vector<std::int32_t> nearest(best.size(), -1);
    for (std::uint32_t s : reaching[b]) {
      const Segment& g = segs[s];
      const double dx = g.bx - g.ax, dy = g.by - g.ay, len2 = dx * dx + dy * dy;
      const int i0 = std::max(x0, int(std::ceil(std::min(g.ax, g.bx) - band)));
      const int i1 = std::min(x1 - 1, int(std::floor(std::max(g.ax, g.bx) + band)));
      const int j0 = std::max(y0, int(std::ceil(std::min(g.ay, g.by) - band)));
      const int j1 = std::min(y1 - 1, int(std::floor(std::max(g.ay, g.by) + band)));
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const double t = len2 > 0 ? std::clamp(((i - g.ax) * dx + (j - g.ay) * dy) / len2, 0.0, 1.0) : 0.0;
          const double d = std::hypot(i - g.ax - t * dx, j - g.ay - t * dy);
          const std::size_t k = std::size_t(j - y0) * std::size_t(bw) + std::size_t(i - x0);
          if (d < best[k]) best[k] = d, nearest[k] = std::int32_t(s);
        }
    }
    for (int j = y0; j < y1; ++j)
      for (int i = x0; i < x1; ++i) {
        const std::size_t k = std::size_t(j - y0) * std::size_t(bw) + std::size_t(i - x0);
        if (nearest[k] >= 0) found[b].push_back({openvdb::Coord(i, j, 0), float(best[k] * h), nearest[k]});
      }
  });
  auto d = distance.getAccessor();
  auto n = index.getAccessor();
  for (const auto& block : found)
    for (const Voxel& v : block) d.setValue(v.at, v.distance), n.setValue(v.at, v.segment);
  return owner;
}

}  // namespace

RoadDistance carve_roads(mesh::Heightfield& field, std::span<const Road> roads) {
  RoadDistance out;
  if (roads.empty()) return out;
  static std::once_flag init;
  std::call_once(init, [] { openvdb::initialize(); });
  if (roads.size() > 65534) throw InputError("too many roads");
  check_outlines(roads);
  const openvdb::Int32Grid on_deck = deck_owners(field, roads);

  const double h = field.spacing();
  double reach = 0.0;
  for (const auto& r : roads) reach = std::max(reach, r.params.outer() + r.params.shoulder);
  out.band_ = reach + 2 * h;
  const float band_voxels = float(std::ceil(out.band_ / h));

  auto xform = openvdb::math::Transform::createLinearTransform(h);
  xform->postTranslate(openvdb::Vec3d(field.origin_x(), field.origin_y(), 0.0));
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(float(out.band_));
  grid->setTransform(xform);
  openvdb::Int32Grid index(-1);
  const std::vector<std::pair<int, int>> owner = corridor_band(field, roads, band_voxels, *grid, index);

  // Every sample of the band: the exact signed distance replaces the band's
  // unsigned one, and the heightfield is carved. Each voxel writes only its
  // own sample, so the leaves run in parallel.
  openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
  leaves.foreach ([&](openvdb::FloatTree::LeafNodeType& leaf, std::size_t) {
    auto idx = index.getConstAccessor();
    auto decks = on_deck.getConstAccessor();
    for (auto v = leaf.beginValueOn(); v; ++v) {
      const openvdb::Coord c = v.getCoord();
      auto [ri, seg] = owner[std::size_t(idx.getValue(c))];  // the band holds samples of the field only
      const double x = field.x_of(c.x()), y = field.y_of(c.y());
      // On a deck the sample follows that road, even where another centerline is nearer (a junction).
      const int deck = decks.getValue(c) - 1;
      if (deck >= 0 && deck != ri) {
        ri = deck;
        const auto& cl = roads[std::size_t(ri)].centerline;
        double best = 1e300;
        for (std::size_t k = 0; k + 1 < cl.size(); ++k)
          if (const double d = std::hypot(x - cl[k][0], y - cl[k][1]); d < best) best = d, seg = int(k);
      }
      const Road& r = roads[std::size_t(ri)];
      Placement p = place(r, seg, x, y);
      if (deck >= 0) p.sd = std::min(p.sd, 0.0);
      v.setValue(float(p.sd));
      float& z = field.at(c.x(), c.y());
      const double surface = deck_height(r.params, p.crown_z, p.lateral, p.superelevation);
      if (p.sd <= 0.0) {
        z = float(surface);
      } else if (p.sd < r.params.shoulder * r.params.strength) {
        const double f = 1.0 - smoothstep(p.sd / (r.params.shoulder * r.params.strength));
        z = float(double(z) + (surface - double(z)) * f);
      }
    }
  });
  out.grid_ = std::make_unique<RoadDistance::Grid>();
  out.grid_->sdf = grid;
  return out;
}

std::vector<std::uint8_t> road_mask(const mesh::Heightfield& field, const RoadDistance& distance) {
  std::vector<std::uint8_t> mask(field.size(), 0);
  if (!distance.grid_) return mask;
  for (auto v = distance.grid_->sdf->cbeginValueOn(); v; ++v) {
    const openvdb::Coord c = v.getCoord();
    const double cover = std::clamp(0.5 - double(*v) / field.spacing(), 0.0, 1.0);
    mask[std::size_t(c.y()) * std::size_t(field.width()) + std::size_t(c.x())] =
        std::uint8_t(std::lround(cover * 255.0));
  }
  return mask;
}

}  // namespace worldsmith::roads
