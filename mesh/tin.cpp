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

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

// The face's worst interior sample, and a stamp that changes whenever the face
// is rescanned so that queue entries for its old shape are recognised as stale.
struct FaceCandidate {
  double error = 0.0;
  std::uint32_t sample = 0;
  std::uint32_t stamp = 0;
};

using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, Kernel>;
using FaceBase = CGAL::Constrained_triangulation_face_base_2<Kernel, CGAL::Triangulation_face_base_with_info_2<FaceCandidate, Kernel>>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
// Exact_predicates_tag: the roads insert crossing constraints into these triangulations.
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

// Largest error of the samples on one side of the tile against its kept vertices.
double profile_error(std::span<const float> heights, const std::vector<int>& kept) {
  double worst = 0.0;
  for (std::size_t s = 1; s < kept.size(); ++s) {
    const int a = kept[s - 1], b = kept[s];
    const double ha = heights[std::size_t(a)], hb = heights[std::size_t(b)];
    for (int k = a + 1; k < b; ++k) {
      const double t = double(k - a) / double(b - a);
      worst = std::max(worst, std::fabs(double(heights[std::size_t(k)]) - (ha + (hb - ha) * t)));
    }
  }
  return worst;
}

void check_border(const std::vector<int>& side, int length, const char* name) {
  if (side.size() < 2 || side.front() != 0 || side.back() != length - 1 || !std::is_sorted(side.begin(), side.end()))
    throw std::invalid_argument(std::string("triangulate_tile: bad ") + name + " border");
}

}  // namespace

TileMesh triangulate_tile(const Heightfield& field, Rect samples, const TileBorders& borders, double max_error) {
  const int w = samples.width(), h = samples.height();
  if (w < 2 || h < 2 || samples.x0 < 0 || samples.y0 < 0 || samples.x1 > field.width() || samples.y1 > field.height())
    throw std::invalid_argument("triangulate_tile: tile outside the heightfield");
  check_border(borders.south, w, "south");
  check_border(borders.north, w, "north");
  check_border(borders.west, h, "west");
  check_border(borders.east, h, "east");

  // Local sample coordinates: integers, exact in doubles.
  auto height_at = [&](int x, int y) { return double(field.at(samples.x0 + x, samples.y0 + y)); };
  std::vector<Kernel::Point_2> border_points;
  for (int x : borders.south) border_points.emplace_back(x, 0);
  for (int x : borders.north) border_points.emplace_back(x, h - 1);
  for (int y : borders.west)
    if (y != 0 && y != h - 1) border_points.emplace_back(0, y);
  for (int y : borders.east)
    if (y != 0 && y != h - 1) border_points.emplace_back(w - 1, y);

  Cdt cdt;
  cdt.insert(border_points.begin(), border_points.end());

  std::vector<QueueEntry> queue;
  std::uint32_t next_stamp = 1;
  // Scans the face's interior samples (tile border samples are settled by the
  // border profiles) for the one of largest error.
  auto rescan = [&](Cdt::Face_handle f) {
    std::array<std::array<double, 2>, 3> p;
    std::array<double, 3> z;
    for (int k = 0; k < 3; ++k) {
      const auto& q = f->vertex(k)->point();
      p[std::size_t(k)] = {q.x(), q.y()};
      z[std::size_t(k)] = height_at(int(q.x()), int(q.y()));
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
    FaceCandidate& info = f->info();
    info.stamp = next_stamp++;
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
    const auto v = cdt.insert(Kernel::Point_2(x, y), top.face);
    auto fc = cdt.incident_faces(v), done = fc;
    do {
      if (!cdt.is_infinite(fc)) rescan(fc);
    } while (++fc != done);
  }

  TileMesh out;
  out.samples = samples;
  // Canonical order: vertices by (row, column), triangles by smallest index first.
  std::vector<Cdt::Vertex_handle> vertices;
  for (auto v : cdt.finite_vertex_handles()) vertices.push_back(v);
  std::sort(vertices.begin(), vertices.end(), [](auto a, auto b) {
    return a->point().y() < b->point().y() || (a->point().y() == b->point().y() && a->point().x() < b->point().x());
  });
  out.vertices.reserve(vertices.size());
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    vertices[k]->info() = std::uint32_t(k);
    out.vertices.push_back({samples.x0 + int(vertices[k]->point().x()), samples.y0 + int(vertices[k]->point().y()), 0.0f});
  }
  out.triangles.reserve(std::size_t(cdt.number_of_faces()));
  for (auto f : cdt.finite_face_handles()) {
    Triangle t{f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    out.triangles.push_back(t);
  }
  std::sort(out.triangles.begin(), out.triangles.end());
  out.surface_vertices = out.vertices.size();
  out.surface_triangles = out.triangles.size();

  std::vector<float> line;
  auto side_error = [&](const std::vector<int>& kept, bool horizontal, int fixed) {
    line.clear();
    const int n = horizontal ? w : h;
    for (int k = 0; k < n; ++k) line.push_back(float(horizontal ? height_at(k, fixed) : height_at(fixed, k)));
    return profile_error(line, kept);
  };
  double interior = 0.0;  // each face's last scan saw its final shape
  for (auto f : cdt.finite_face_handles()) interior = std::max(interior, f->info().error);
  out.max_error = std::max({interior, side_error(borders.south, true, 0), side_error(borders.north, true, h - 1),
                            side_error(borders.west, false, 0), side_error(borders.east, false, w - 1)});
  return out;
}

}  // namespace worldsmith::mesh
