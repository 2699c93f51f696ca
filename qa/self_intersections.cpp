// The one translation unit with CGAL's Polygon Mesh Processing.
#define CGAL_LINKED_WITH_TBB 1
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/intersections.h>

#include "qa/mesh_checks.h"

namespace worldsmith::qa {

std::vector<std::pair<std::size_t, std::size_t>> self_intersections(const std::vector<Vec>& positions,
                                                                    const std::vector<mesh::Triangle>& triangles) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
  SurfaceMesh sm;
  sm.reserve(SurfaceMesh::size_type(positions.size()), SurfaceMesh::size_type(triangles.size() * 3 / 2 + 3),
             SurfaceMesh::size_type(triangles.size()));
  std::vector<SurfaceMesh::Vertex_index> vi;
  vi.reserve(positions.size());
  for (const auto& p : positions) vi.push_back(sm.add_vertex(Kernel::Point_3(p[0], p[1], p[2])));
  std::vector<std::size_t> source;  // face index -> triangle
  source.reserve(triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t)
    if (sm.add_face(vi[triangles[t][0]], vi[triangles[t][1]], vi[triangles[t][2]]) != SurfaceMesh::null_face()) source.push_back(t);
  std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections<CGAL::Parallel_if_available_tag>(sm, std::back_inserter(pairs));
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& [a, b] : pairs) out.push_back(std::minmax(source[std::size_t(a.idx())], source[std::size_t(b.idx())]));
  std::sort(out.begin(), out.end());  // parallel search: a fixed order for the report
  return out;
}

std::pair<Vec, Vec> intersection_segment(const std::array<Vec, 3>& a, const std::array<Vec, 3>& b) {
  using K = CGAL::Exact_predicates_exact_constructions_kernel;
  auto point = [](const Vec& p) { return K::Point_3(p[0], p[1], p[2]); };
  auto back = [](const K::Point_3& p) { return Vec{CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())}; };
  const K::Triangle_3 ta(point(a[0]), point(a[1]), point(a[2])), tb(point(b[0]), point(b[1]), point(b[2]));
  const auto result = CGAL::intersection(ta, tb);
  if (!result) return {a[0], a[0]};  // touching only where they share corners (not reported as crossing)
  if (const auto* p = boost::get<K::Point_3>(&*result)) return {back(*p), back(*p)};
  if (const auto* s = boost::get<K::Segment_3>(&*result)) return {back(s->source()), back(s->target())};
  // A coplanar overlap (triangle or polygon): its two points farthest apart.
  std::vector<K::Point_3> pts;
  if (const auto* t = boost::get<K::Triangle_3>(&*result)) pts = {t->vertex(0), t->vertex(1), t->vertex(2)};
  else if (const auto* v = boost::get<std::vector<K::Point_3>>(&*result)) pts = *v;
  std::pair<Vec, Vec> best{a[0], a[0]};
  double far = -1;
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = i + 1; j < pts.size(); ++j) {
      const double d = CGAL::to_double(CGAL::squared_distance(pts[i], pts[j]));
      if (d > far) far = d, best = {back(pts[i]), back(pts[j])};
    }
  return best;
}

}  // namespace worldsmith::qa
