// The one translation unit with CGAL's Polygon Mesh Processing.
#define CGAL_LINKED_WITH_TBB 1
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include "mesh/mesh_checks.h"

namespace worldsmith::mesh {

std::vector<std::pair<std::size_t, std::size_t>> self_intersections(const std::vector<std::array<double, 3>>& positions,
                                                                    const std::vector<Triangle>& triangles) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> vi;
  vi.reserve(positions.size());
  for (const auto& p : positions) vi.push_back(sm.add_vertex(Kernel::Point_3(p[0], p[1], p[2])));
  std::vector<std::size_t> source;  // face index -> triangle
  for (std::size_t t = 0; t < triangles.size(); ++t)
    if (sm.add_face(vi[triangles[t][0]], vi[triangles[t][1]], vi[triangles[t][2]]) != SurfaceMesh::null_face()) source.push_back(t);
  std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections<CGAL::Parallel_if_available_tag>(sm, std::back_inserter(pairs));
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& [a, b] : pairs) out.push_back(std::minmax(source[std::size_t(a.idx())], source[std::size_t(b.idx())]));
  std::sort(out.begin(), out.end());  // parallel search: a fixed order for the report
  return out;
}

}  // namespace worldsmith::mesh
