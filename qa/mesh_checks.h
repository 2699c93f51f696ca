// Mesh QA: the checks a primitive gets, on the mesh as a surface.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "mesh/tin.h"

namespace worldsmith::qa {

using Vec = std::array<double, 3>;

// What a finding does to the verdict: only errors fail a file.
enum class Severity { off, info, warning, error };
const char* severity_name(Severity s);

// A primitive as QA sees it: world positions in metres (any right-handed
// axes), triangles whose indices are not trusted, optional per-vertex data.
struct QaMesh {
  std::vector<Vec> positions;
  std::vector<mesh::Triangle> triangles;
  std::vector<Vec> normals;                      // world axes; empty: none
  std::vector<std::array<double, 2>> texcoords;  // TEXCOORD_0; empty: none
  // Every other attribute's values, `attribute_stride` per vertex: two
  // vertices are duplicates only when these agree too.
  std::vector<double> attributes;
  std::size_t attribute_stride = 0;
};

struct MeshRules {
  std::size_t max_triangles = std::numeric_limits<std::size_t>::max();  // per primitive
  std::size_t max_boundary_loops = 0;                    // closed assets have none; a heightfield tile one
  double min_extent_m = 0.001, max_extent_m = 100000.0;  // the bounding box diagonal
  double normal_length_tolerance = 0.01;
  double weld_tolerance = 1e-6;  // times the bounding box diagonal: positions this close are one vertex of the surface
  bool require_normals = false, require_texcoords = false;
  bool self_intersections = true;  // the costliest check: skipped when the rules switch it off
};

// One offending element: triangle, vertex or edge ids as the check says,
// where it is (world; none for a missing attribute), the far end of a segment
// (a self-intersection's), and a measured value where the check has one.
struct QaFinding {
  std::vector<std::uint64_t> elements;
  std::optional<Vec> position, to;
  std::optional<double> value;
};

struct QaCheck {
  static constexpr std::size_t kKept = 50;  // findings kept per check; `count` has them all
  std::string name;                         // stable id: "degenerate_triangles", "winding", ...
  Severity severity = Severity::error;
  bool passed = true;     // nothing found
  std::size_t count = 0;  // offending elements
  std::string summary;
  std::vector<QaFinding> findings;
  std::optional<QaFinding> worst;  // only for checks that measure a value
  void add(QaFinding f) {
    auto finite = [](const std::optional<Vec>& p) {
      return !p || (std::isfinite((*p)[0]) && std::isfinite((*p)[1]) && std::isfinite((*p)[2]));
    };
    if (!finite(f.position)) f.position.reset();  // a NaN vertex is located by its id alone
    if (!finite(f.to)) f.to.reset();
    if (f.value && !std::isfinite(*f.value)) f.value.reset();
    passed = false;
    // The worst: the largest measured value (how far off), over every finding, kept or not.
    if (f.value && (!worst || !worst->value || std::fabs(*f.value) > std::fabs(*worst->value))) worst = f;
    if (findings.size() < kKept) findings.push_back(std::move(f));
    ++count;
  }
  bool fails() const { return !passed && severity == Severity::error; }
};

// Every per-primitive surface check, in a fixed order: indices,
// finite_positions, degenerate_triangles, duplicate_vertices,
// attribute_seams, non_manifold_edges, winding, non_manifold_vertices,
// open_boundaries, self_intersections, normals, normal_orientation,
// texcoords, scale, triangle_budget. Vertices are welded by position (within
// weld_tolerance of the box diagonal) before the surface checks, so UV and
// normal seams are not holes; triangles that fail an earlier check (bad
// indices, non-finite or degenerate) are left out of the later ones, so each
// defect is reported by the check that names it. Severities are the caller's.
std::vector<QaCheck> check_mesh(const QaMesh& mesh, const MeshRules& rules);

// Pairs of triangles (indices into `triangles`, sorted) that meet other than
// in the corners they share: CGAL's box intersection for candidates, exact
// predicates for each. Triangles must have valid indices and positive area.
std::vector<std::pair<std::size_t, std::size_t>> self_intersections(const std::vector<Vec>& positions,
                                                                    const std::vector<mesh::Triangle>& triangles);

// Where two crossing triangles meet: the end points of their intersection
// (one point twice where they touch in a point; the extreme points of a
// coplanar overlap). CGAL's exact intersection, rounded to double.
std::pair<Vec, Vec> intersection_segment(const std::array<Vec, 3>& a, const std::array<Vec, 3>& b);

}  // namespace worldsmith::qa
