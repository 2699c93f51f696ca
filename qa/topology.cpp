#include "qa/topology.h"

// OpenMesh's VectorT default constructor leaves its values unset by design; GCC 12 warns where it is inlined here.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <mutex>
#include <OpenMesh/Core/System/omstream.hh>

#include <cmath>

namespace worldsmith::qa {

namespace {
struct Traits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
};
using OMesh = OpenMesh::TriMesh_ArrayKernelT<Traits>;
}  // namespace

std::string TopologyReport::summary() const {
  return std::to_string(vertices) + " vertices, " + std::to_string(faces) + " faces, " +
         std::to_string(rejected_faces) + " rejected faces, " + std::to_string(non_manifold_vertices) +
         " non-manifold vertices, " + std::to_string(boundary_loops) + " boundary loops, " +
         std::to_string(degenerate_faces) + " degenerate, " + std::to_string(flipped_faces) + " flipped, " +
         std::to_string(isolated_vertices) + " isolated vertices";
}

TopologyReport check_topology(std::span<const std::array<double, 3>> positions,
                              std::span<const mesh::Triangle> triangles, std::optional<std::array<double, 3>> up,
                              std::size_t check_up_faces) {
  TopologyReport r;
  r.vertices = positions.size();
  r.faces = triangles.size();
  silence_openmesh();  // the report counts what OpenMesh would print about each refused face
  OMesh m;
  std::vector<OMesh::VertexHandle> vh;
  vh.reserve(positions.size());
  for (const auto& p : positions) vh.push_back(m.add_vertex(OMesh::Point(p[0], p[1], p[2])));
  for (std::size_t k = 0; k < triangles.size(); ++k) {
    const auto& t = triangles[k];
    const auto& a = positions[t[0]];
    const auto& b = positions[t[1]];
    const auto& c = positions[t[2]];
    const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    const std::array<double, 3> n{uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
    const double area2 = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (area2 < 2e-12) ++r.degenerate_faces;
    if (up && k < check_up_faces && n[0] * (*up)[0] + n[1] * (*up)[1] + n[2] * (*up)[2] <= 0.0) ++r.flipped_faces;
    // OpenMesh refuses (invalid handle) a face that would make an edge non-manifold or flip its neighbour's winding.
    if (!m.add_face(vh[t[0]], vh[t[1]], vh[t[2]]).is_valid()) ++r.rejected_faces;
  }
  for (auto v : m.vertices()) {
    if (m.is_isolated(v))
      ++r.isolated_vertices;
    else if (!m.is_manifold(v))
      ++r.non_manifold_vertices;
  }
  // Boundary loops: walk each unvisited boundary half-edge around its hole.
  std::vector<char> seen(m.n_halfedges(), 0);
  for (auto h : m.halfedges()) {
    if (!m.is_boundary(h) || seen[std::size_t(h.idx())]) continue;
    ++r.boundary_loops;
    auto g = h;
    do {
      seen[std::size_t(g.idx())] = 1;
      g = m.next_halfedge_handle(g);
    } while (g != h && !seen[std::size_t(g.idx())]);
  }
  return r;
}

void silence_openmesh() {
  static std::once_flag once;
  std::call_once(once, [] { omerr().disable(); });
}

}  // namespace worldsmith::qa
