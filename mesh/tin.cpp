// The one translation unit that includes CGAL's triangulations.
#include "mesh/tin.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "mesh/error_scan.h"
#include "mesh/raster.h"

namespace worldsmith::mesh {

namespace {

// CGAL's exact predicates, except that four cocircular points keep the
// diagonal they have: CGAL would break the tie by a symbolic perturbation
// (flipping to whichever diagonal the points' order picks), which on a
// heightfield's lattice, where such ties are everywhere, turns diagonals away
// from the sample just inserted and costs 5 to 8 % more vertices for the same
// error (measured on the DEM in tests/data/dem, and with hmm's own flip rule).
struct Kernel : CGAL::Exact_predicates_inexact_constructions_kernel {
  struct Side_of_oriented_circle_2 {
    CGAL::Oriented_side operator()(const Point_2& p, const Point_2& q, const Point_2& r, const Point_2& t) const {
      const CGAL::Oriented_side side =
          CGAL::Exact_predicates_inexact_constructions_kernel::Side_of_oriented_circle_2()(p, q, r, t);
      return side == CGAL::ON_ORIENTED_BOUNDARY ? CGAL::ON_NEGATIVE_SIDE : side;
    }
  };
  Side_of_oriented_circle_2 side_of_oriented_circle_2_object() const { return {}; }
};

// The face's worst interior sample, and a stamp that changes whenever the face
// is rescanned so that queue entries for its old shape are recognised as stale.
struct FaceCandidate {
  double error = 0.0;
  std::uint32_t sample = 0;
  std::uint32_t stamp = 0;
  bool in_hole = false;
};

// A vertex's height, and whether it may bound a hole's face (on the tile's
// boundary or on a hole outline): only faces of such vertices are tested.
struct VertexInfo {
  std::uint32_t index = 0;
  float z = 0.0f;
  bool rim = false;
};

using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<VertexInfo, Kernel>;
using FaceBase =
    CGAL::Constrained_triangulation_face_base_2<Kernel,
                                                CGAL::Triangulation_face_base_with_info_2<FaceCandidate, Kernel>>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
// Exact_predicates_tag: road outlines are constraints; outlines that cross are refused before meshing,
// and a vertex count check below catches any intersection this tag would construct.
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::Exact_predicates_tag>;

struct QueueEntry {
  double error;
  std::uint32_t sample;
  std::uint32_t stamp;
  Cdt::Face_handle face;
};
// Max-heap on error; equal errors go to the lower sample index.
bool operator<(const QueueEntry& a, const QueueEntry& b) {
  return a.error < b.error || (a.error == b.error && a.sample > b.sample);
}

void check_border(const std::vector<BorderPoint>& side, int length, const char* name) {
  const bool sorted =
      std::is_sorted(side.begin(), side.end(), [](const BorderPoint& a, const BorderPoint& b) { return a.t < b.t; });
  if (side.size() < 2 || side.front().t != 0.0 || side.back().t != double(length - 1) || !sorted)
    throw std::invalid_argument(std::string("triangulate_tile: bad ") + name + " border");
}

// The largest error of a side's samples outside holes against its kept points.
double side_error(std::span<const float> heights, const std::vector<BorderPoint>& kept,
                  const std::function<bool(double)>& in_hole) {
  double worst = 0.0;
  for (std::size_t s = 1; s < kept.size(); ++s) {
    const BorderPoint a = kept[s - 1], b = kept[s];
    if (in_hole && in_hole(0.5 * (a.t + b.t))) continue;
    for (int k = int(std::floor(a.t)) + 1; double(k) < b.t; ++k) {
      if (double(k) <= a.t) continue;
      const double u = (double(k) - a.t) / (b.t - a.t);
      worst = std::max(worst, std::fabs(double(heights[std::size_t(k)]) - (a.z + (b.z - a.z) * u)));
    }
  }
  return worst;
}

}  // namespace

TileMesh triangulate_tile(const Heightfield& field, Rect samples, const TileBorders& borders, double max_error,
                          const Holes* holes, HeightGrid grid) {
  const int w = samples.width(), h = samples.height();
  if (w < 2 || h < 2 || samples.x0 < 0 || samples.y0 < 0 || samples.x1 > field.width() || samples.y1 > field.height())
    throw std::invalid_argument("triangulate_tile: tile outside the heightfield");
  check_border(borders.south, w, "south");
  check_border(borders.north, w, "north");
  check_border(borders.west, h, "west");
  check_border(borders.east, h, "east");

  // Coordinates local to the tile, in samples: whole numbers are exact in doubles.
  const double ox = samples.x0, oy = samples.y0;
  const std::vector<std::size_t> near =
      holes ? holes->near(ox, oy, ox + w - 1, oy + h - 1) : std::vector<std::size_t>{};
  auto in_hole = [&](double x, double y) { return !near.empty() && holes->inside(ox + x, oy + y, near); };

  Cdt cdt;
  std::size_t expected_vertices = 0;
  auto add = [&](double x, double y, float z, bool rim) {
    const auto v = cdt.insert(Kernel::Point_2(x, y));
    if (v->info().index == 0) ++expected_vertices;
    v->info() = {1, z, rim};
    return v;
  };
  for (const auto& b : borders.south) add(b.t, 0, b.z, true);
  for (const auto& b : borders.north) add(b.t, h - 1, b.z, true);
  for (const auto& b : borders.west) add(0, b.t, b.z, true);
  for (const auto& b : borders.east) add(w - 1, b.t, b.z, true);
  // Hole outline segments inside the tile (closed), as constraints.
  for (std::size_t k : near) {
    const auto& loop = holes->loops[k];
    auto inside_tile = [&](const std::array<double, 3>& p) {
      return p[0] >= ox && p[0] <= ox + w - 1 && p[1] >= oy && p[1] <= oy + h - 1;
    };
    auto on_one_side = [&](const std::array<double, 3>& p, const std::array<double, 3>& q) {
      return (p[0] == q[0] && (p[0] == ox || p[0] == ox + w - 1)) ||
             (p[1] == q[1] && (p[1] == oy || p[1] == oy + h - 1));
    };
    for (std::size_t i = 0, n = loop.size(); i < n; ++i) {
      const auto& p = loop[i];
      const auto& q = loop[(i + 1) % n];
      if (!inside_tile(p) || !inside_tile(q) || on_one_side(p, q)) continue;
      const auto a = add(p[0] - ox, p[1] - oy, float(p[2]), true);
      const auto b = add(q[0] - ox, q[1] - oy, float(q[2]), true);
      cdt.insert_constraint(a, b);
    }
  }
  // Constraints that crossed would have made vertices of their own, with no height.
  if (cdt.number_of_vertices() != expected_vertices)
    throw std::runtime_error("triangulate_tile: hole outlines cross inside tile (" + std::to_string(samples.x0) + ", " +
                             std::to_string(samples.y0) + ")");

  std::vector<QueueEntry> queue;
  std::uint32_t next_stamp = 1;
  // Scans the face's interior samples (tile border samples are settled by the
  // border profiles) for the one of largest error. A face inside a hole is
  // not part of the surface and is never refined.
  auto rescan = [&](Cdt::Face_handle f) {
    std::array<std::array<double, 2>, 3> p;
    std::array<double, 3> z;
    bool rim = true;
    for (int k = 0; k < 3; ++k) {
      const auto& q = f->vertex(k)->point();
      p[std::size_t(k)] = {q.x(), q.y()};
      z[std::size_t(k)] = f->vertex(k)->info().z;
      rim = rim && f->vertex(k)->info().rim;
    }
    FaceCandidate& info = f->info();
    info.stamp = next_stamp++;
    info.in_hole =
        rim && !near.empty() && in_hole((p[0][0] + p[1][0] + p[2][0]) / 3, (p[0][1] + p[1][1] + p[2][1]) / 3);
    if (info.in_hole) {
      info.error = 0.0;
      return;
    }
    const Plane plane(p, z);
    double worst = -1.0;
    int worst_x = 0, worst_y = 0;
    for_each_row_span(p, Rect{1, 1, w - 1, h - 1}, [&](int y, int first, int last) {
      const float* row = field.row(samples.y0 + y).data() + samples.x0;
      const double c = plane.at(0.0, y), a = plane.dzdx;
      const int n = last - first + 1;
      // Long rows: vector max first, and only a row that beats the best is searched for its sample.
      if (n >= 16 && row_max_error(row + first, n, c, a, first) <= worst) return;
      for (int x = first; x <= last; ++x) {
        const double e = std::fabs(double(row[x]) - (c + a * double(x)));
        if (e > worst) worst = e, worst_x = x, worst_y = y;
      }
    });
    info.error = std::max(worst, 0.0);
    if (worst > max_error) {
      info.sample = std::uint32_t(worst_y) * std::uint32_t(w) + std::uint32_t(worst_x);
      queue.push_back({info.error, info.sample, info.stamp, f});
      std::push_heap(queue.begin(), queue.end());
    }
  };
  for (auto f : cdt.finite_face_handles()) rescan(f);

  while (!queue.empty()) {
    std::pop_heap(queue.begin(), queue.end());
    const QueueEntry top = queue.back();
    queue.pop_back();
    // Inserting a point never erases a face: CGAL splits and flips faces in
    // place, and every face it touched is incident to the new vertex, so it
    // was rescanned and got a newer stamp than this entry's.
    if (top.face->info().stamp != top.stamp) continue;
    const int x = int(top.sample % std::uint32_t(w)), y = int(top.sample / std::uint32_t(w));
    const std::size_t before = cdt.number_of_vertices();
    const auto v = cdt.insert(Kernel::Point_2(x, y), top.face);
    // A sample exactly on an outline vertex is that vertex already: nothing
    // changes, and rescanning would pick it again forever.
    if (cdt.number_of_vertices() == before) continue;
    // A sample on an outline segment splits it and bounds a hole's faces.
    v->info() = {1, grid.snap(field.at(samples.x0 + x, samples.y0 + y)), cdt.are_there_incident_constraints(v)};
    auto fc = cdt.incident_faces(v), done = fc;
    do {
      if (!cdt.is_infinite(fc)) rescan(fc);
    } while (++fc != done);
  }

  TileMesh out;
  out.samples = samples;
  // The surface: faces outside holes, and only the vertices they use.
  std::vector<Cdt::Face_handle> faces;
  for (auto f : cdt.finite_face_handles())
    if (!f->info().in_hole)
      faces.push_back(f);
    else
      out.has_holes = true;
  for (auto v : cdt.finite_vertex_handles()) v->info().index = 0;
  for (auto f : faces)
    for (int k = 0; k < 3; ++k) f->vertex(k)->info().index = 1;
  // Canonical order: vertices by (row, column), triangles by smallest index first.
  std::vector<Cdt::Vertex_handle> vertices;
  for (auto v : cdt.finite_vertex_handles())
    if (v->info().index) vertices.push_back(v);
  std::sort(vertices.begin(), vertices.end(), [](auto a, auto b) {
    return a->point().y() < b->point().y() || (a->point().y() == b->point().y() && a->point().x() < b->point().x());
  });
  out.vertices.reserve(vertices.size());
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    vertices[k]->info().index = std::uint32_t(k);
    out.vertices.push_back({ox + vertices[k]->point().x(), oy + vertices[k]->point().y(), vertices[k]->info().z, 0.0f});
  }
  out.triangles.reserve(faces.size());
  for (auto f : faces) {
    Triangle t{f->vertex(0)->info().index, f->vertex(1)->info().index, f->vertex(2)->info().index};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    out.triangles.push_back(t);
  }
  std::sort(out.triangles.begin(), out.triangles.end());
  out.surface_vertices = out.vertices.size();
  out.surface_triangles = out.triangles.size();

  std::vector<float> line;
  auto border_error = [&](const std::vector<BorderPoint>& kept, bool horizontal, int fixed) {
    line.clear();
    const int n = horizontal ? w : h;
    for (int k = 0; k < n; ++k)
      line.push_back(horizontal ? field.at(samples.x0 + k, samples.y0 + fixed)
                                : field.at(samples.x0 + fixed, samples.y0 + k));
    std::function<bool(double)> hole;
    if (!near.empty()) hole = [&](double t) { return horizontal ? in_hole(t, fixed) : in_hole(fixed, t); };
    return side_error(line, kept, hole);
  };
  double interior = 0.0;  // each face's last scan saw its final shape
  for (auto f : faces) interior = std::max(interior, f->info().error);
  out.max_error = std::max({interior, border_error(borders.south, true, 0), border_error(borders.north, true, h - 1),
                            border_error(borders.west, false, 0), border_error(borders.east, false, w - 1)});
  return out;
}

}  // namespace worldsmith::mesh

namespace worldsmith::mesh {

namespace {
struct PolygonFace {
  int nesting = -1;  // rings crossed from outside the hull; odd is inside
};
using PolygonVertexBase = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, Kernel>;
using PolygonFaceBase =
    CGAL::Constrained_triangulation_face_base_2<Kernel, CGAL::Triangulation_face_base_with_info_2<PolygonFace, Kernel>>;
using PolygonCdt =
    CGAL::Constrained_Delaunay_triangulation_2<Kernel,
                                               CGAL::Triangulation_data_structure_2<PolygonVertexBase, PolygonFaceBase>,
                                               CGAL::No_constraint_intersection_tag>;
}  // namespace

PolygonMesh triangulate_polygon(std::span<const std::vector<std::array<double, 2>>> rings) {
  PolygonCdt cdt;
  std::size_t points = 0;
  try {
    for (const auto& ring : rings) {
      if (ring.size() < 3) continue;
      std::vector<PolygonCdt::Vertex_handle> v;
      for (const auto& p : ring) v.push_back(cdt.insert(Kernel::Point_2(p[0], p[1])));
      for (std::size_t k = 0; k < v.size(); ++k)
        if (v[k] != v[(k + 1) % v.size()]) cdt.insert_constraint(v[k], v[(k + 1) % v.size()]);
      points += ring.size();
    }
  } catch (const std::exception&) {
    throw std::invalid_argument("triangulate_polygon: rings cross");
  }
  if (cdt.number_of_vertices() != points) throw std::invalid_argument("triangulate_polygon: rings share points");
  // Nesting by flood fill from the infinite face, one more across each constrained edge.
  std::vector<PolygonCdt::Face_handle> todo{cdt.infinite_face()}, next;
  cdt.infinite_face()->info().nesting = 0;
  for (int level = 0; !todo.empty(); ++level) {
    while (!todo.empty()) {
      const auto f = todo.back();
      todo.pop_back();
      for (int e = 0; e < 3; ++e) {
        const auto g = f->neighbor(e);
        if (g->info().nesting != -1) continue;
        if (cdt.is_constrained({f, e})) {
          next.push_back(g);
        } else {
          g->info().nesting = level;
          todo.push_back(g);
        }
      }
    }
    for (const auto& g : next)
      if (g->info().nesting == -1) g->info().nesting = level + 1, todo.push_back(g);
    next.clear();
  }
  PolygonMesh out;
  std::uint32_t index = 0;
  for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) {
    v->info() = index++;
    out.points.push_back({v->point().x(), v->point().y()});
  }
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f)
    if (f->info().nesting % 2 == 1)
      out.triangles.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  return out;
}

}  // namespace worldsmith::mesh
