// Mesh QA: the checks a mesh pack should pass before an engine sees it.
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "mesh/tin.h"

namespace worldsmith::mesh {

// A primitive as QA sees it: world positions in metres (any right-handed
// axes), triangles whose indices are not trusted, optional per-vertex data.
struct QaMesh {
  std::vector<std::array<double, 3>> positions;
  std::vector<Triangle> triangles;
  std::vector<std::array<double, 3>> normals;    // world axes; empty: none
  std::vector<std::array<double, 2>> texcoords;  // empty: none
};

struct QaRules {
  std::size_t max_triangles = std::numeric_limits<std::size_t>::max();  // per primitive
  std::size_t max_boundary_loops = 1;     // a heightfield tile has one; closed assets 0
  double min_extent_m = 0.01, max_extent_m = 100000.0;  // the bounding box diagonal
  double normal_length_tolerance = 0.01;
  bool require_normals = true, require_texcoords = true;
};

// One offending element: triangle or vertex ids, and where it is (world).
struct QaFinding {
  std::vector<std::uint64_t> elements;
  std::array<double, 3> position{};
};

struct QaCheck {
  std::string name;  // stable id: "degenerate_triangles", "winding", ...
  bool passed = true;
  std::size_t count = 0;  // offending elements (findings keep the first 50)
  std::string summary;
  std::vector<QaFinding> findings;
  void add(QaFinding f) {
    passed = false;
    if (findings.size() < 50) findings.push_back(std::move(f));
    ++count;
  }
};

// Every per-primitive check, in a fixed order: indices, finite_positions,
// degenerate_triangles, duplicate_vertices, non_manifold_edges, winding,
// non_manifold_vertices, open_boundaries, self_intersections, normals,
// texcoords, scale, triangle_budget. Triangles that fail an earlier check
// (bad indices, non-finite or degenerate) are left out of the later ones, so
// each defect is reported by the check that names it.
std::vector<QaCheck> check_mesh(const QaMesh& mesh, const QaRules& rules);

// Pairs of triangles (indices into `triangles`) that intersect other than in a
// shared edge or vertex: CGAL's Polygon Mesh Processing on the faces that form
// a valid halfedge mesh. Triangles must be valid and non-degenerate.
std::vector<std::pair<std::size_t, std::size_t>> self_intersections(const std::vector<std::array<double, 3>>& positions,
                                                                    const std::vector<Triangle>& triangles);

}  // namespace worldsmith::mesh
