#include "qa/mesh_checks.h"

#include "qa/topology.h"

// OpenMesh's VectorT default constructor leaves its values unset by design; GCC 12 warns where it is inlined here.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

namespace worldsmith::qa {

using mesh::Triangle;

namespace {

Vec sub(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double length(const Vec& a) { return std::sqrt(dot(a, a)); }
struct EdgeUse {
  std::uint32_t count = 0, forward = 0;  // uses, and uses in the direction low -> high
  std::uint32_t triangles[2] = {0, 0};   // the first two
};

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  return (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
}

struct OmTraits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
};
using OMesh = OpenMesh::TriMesh_ArrayKernelT<OmTraits>;

}  // namespace

const char* severity_name(Severity s) {
  switch (s) {
    case Severity::off:
      return "off";
    case Severity::info:
      return "info";
    case Severity::warning:
      return "warning";
    default:
      return "error";
  }
}

namespace {

// Positions within `tol` (per axis) of an earlier one become that vertex:
// cells 8 tol wide, neighbours looked up only across a near cell side.
std::vector<std::uint32_t> weld(const std::vector<Vec>& p, const std::vector<char>& bad, double tol) {
  std::vector<std::uint32_t> rep(p.size());
  for (std::uint32_t v = 0; v < p.size(); ++v) rep[v] = v;
  const double cell = tol > 0 ? 8 * tol : 0;
  auto key_of = [&](const std::array<long long, 3>& c) {
    std::uint64_t h = 1469598103934665603ull;
    for (long long x : c) h = (h ^ std::uint64_t(x)) * 1099511628211ull, h ^= h >> 29;
    return h;
  };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells;
  cells.reserve(p.size());
  std::unordered_map<Vec, std::uint32_t, decltype([](const Vec& v) {
                       std::uint64_t h = 0, u;
                       for (double c : v) std::memcpy(&u, &c, 8), h = (h ^ u) * 1099511628211ull, h ^= h >> 31;
                       return std::size_t(h);
                     })>
      exact;
  if (cell == 0) exact.reserve(p.size());
  for (std::uint32_t v = 0; v < p.size(); ++v) {
    if (bad[v]) continue;
    if (cell == 0) {
      rep[v] = exact.emplace(p[v], v).first->second;
      continue;
    }
    std::array<long long, 3> c;
    std::array<int, 3> lo{}, hi{};
    for (int k = 0; k < 3; ++k) {
      const double f = p[v][std::size_t(k)] / cell;
      c[std::size_t(k)] = (long long)std::floor(f);
      const double in = f - double(c[std::size_t(k)]);
      lo[std::size_t(k)] = in * 8 < 1.0 ? -1 : 0, hi[std::size_t(k)] = in * 8 > 7.0 ? 1 : 0;
    }
    bool found = false;
    for (int dx = lo[0]; dx <= hi[0] && !found; ++dx)
      for (int dy = lo[1]; dy <= hi[1] && !found; ++dy)
        for (int dz = lo[2]; dz <= hi[2] && !found; ++dz) {
          const auto it = cells.find(key_of({c[0] + dx, c[1] + dy, c[2] + dz}));
          if (it == cells.end()) continue;
          for (auto r : it->second)
            if (std::fabs(p[r][0] - p[v][0]) <= tol && std::fabs(p[r][1] - p[v][1]) <= tol &&
                std::fabs(p[r][2] - p[v][2]) <= tol) {
              rep[v] = r, found = true;
              break;
            }
        }
    if (!found) cells[key_of(c)].push_back(v);
  }
  return rep;
}

// A check by its stable name, with nothing found yet.
QaCheck named(const char* name) {
  QaCheck c;
  c.name = name;
  return c;
}

// The box of the finite positions; its diagonal is the mesh's size.
struct Box {
  Vec lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  double diagonal = 0.0;
  bool empty() const { return lo[0] > hi[0]; }
};

// The mesh as a surface: each vertex's representative among those at its
// position, and the live triangles on the representatives.
struct Welded {
  std::vector<std::uint32_t> rep;
  std::vector<Triangle> triangles;  // indexed like the mesh's; only the live ones set
};

Vec centroid(const std::vector<Vec>& p, const Triangle& tri) {
  Vec c{};
  for (auto v : tri)
    for (std::size_t k = 0; k < 3; ++k) c[k] += p[v][k] / 3.0;
  return c;
}

QaCheck check_indices(const QaMesh& m, std::vector<std::uint32_t>& live) {
  QaCheck indices = named("indices");
  const std::size_t nv = m.positions.size();
  live.reserve(m.triangles.size());
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tri = m.triangles[t];
    if (tri[0] >= nv || tri[1] >= nv || tri[2] >= nv)
      indices.add({{t}, {}, {}, {}});
    else
      live.push_back(t);
  }
  indices.summary =
      indices.passed ? "every index names a vertex"
                     : std::to_string(indices.count) + " triangles index past the " + std::to_string(nv) + " vertices";
  return indices;
}

// Marks the vertices that are NaN or infinite; the triangles using one leave.
QaCheck check_finite_positions(const QaMesh& m, std::vector<char>& bad_vertex, std::vector<std::uint32_t>& live) {
  QaCheck finite = named("finite_positions");
  const std::size_t nv = m.positions.size();
  bad_vertex.assign(nv, 0);
  for (std::uint32_t v = 0; v < nv; ++v)
    if (!std::isfinite(m.positions[v][0]) || !std::isfinite(m.positions[v][1]) || !std::isfinite(m.positions[v][2]))
      bad_vertex[v] = 1, finite.add({{v}, {}, {}, {}});
  std::erase_if(live, [&](std::uint32_t t) {
    return bad_vertex[m.triangles[t][0]] || bad_vertex[m.triangles[t][1]] || bad_vertex[m.triangles[t][2]];
  });
  finite.summary =
      finite.passed ? "all positions finite" : std::to_string(finite.count) + " vertices are NaN or infinite";
  return finite;
}

Box finite_box(const QaMesh& m, const std::vector<char>& bad_vertex) {
  Box b;
  for (std::uint32_t v = 0; v < m.positions.size(); ++v)
    if (!bad_vertex[v])
      for (std::size_t k = 0; k < 3; ++k)
        b.lo[k] = std::min(b.lo[k], m.positions[v][k]), b.hi[k] = std::max(b.hi[k], m.positions[v][k]);
  b.diagonal = b.empty() ? 0.0 : length(sub(b.hi, b.lo));
  return b;
}

// One vertex per position, so that UV and normal seams are not holes.
Welded weld_surface(const QaMesh& m, const std::vector<char>& bad_vertex, double tol,
                    const std::vector<std::uint32_t>& live) {
  Welded w;
  w.rep = weld(m.positions, bad_vertex, tol);
  w.triangles.resize(m.triangles.size());
  for (auto t : live) w.triangles[t] = {w.rep[m.triangles[t][0]], w.rep[m.triangles[t][1]], w.rep[m.triangles[t][2]]};
  return w;
}

// Zero-area triangles leave. Fills each live triangle's face normal (twice the
// area, along the normal) on the way, for the normal checks.
QaCheck check_degenerate(const QaMesh& m, const Welded& w, std::vector<std::uint32_t>& live,
                         std::vector<Vec>& face_normal) {
  QaCheck degenerate = named("degenerate_triangles");
  face_normal.assign(m.triangles.size(), Vec{});
  std::erase_if(live, [&](std::uint32_t t) {
    const auto& tri = w.triangles[t];
    face_normal[t] =
        cross(sub(m.positions[tri[1]], m.positions[tri[0]]), sub(m.positions[tri[2]], m.positions[tri[0]]));
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] || length(face_normal[t]) < 2e-12) {
      degenerate.add({{t}, centroid(m.positions, tri), {}, length(face_normal[t]) / 2});
      return true;
    }
    return false;
  });
  degenerate.summary = degenerate.passed
                           ? "no zero-area triangles"
                           : std::to_string(degenerate.count) + " triangles have (nearly) zero area or repeat a corner";
  return degenerate;
}

// Same position and every attribute the same.
bool same_vertex(const QaMesh& m, std::uint32_t a, std::uint32_t b) {
  const std::size_t stride = m.attribute_stride;
  return m.positions[a] == m.positions[b] && (a >= m.normals.size() || m.normals[a] == m.normals[b]) &&
         (a >= m.texcoords.size() || m.texcoords[a] == m.texcoords[b]) &&
         (stride == 0 || std::equal(m.attributes.begin() + std::ptrdiff_t(a * stride),
                                    m.attributes.begin() + std::ptrdiff_t((a + 1) * stride),
                                    m.attributes.begin() + std::ptrdiff_t(b * stride)));
}

// A hash of the bits of the vertex's position and attributes (the other
// attributes only when every vertex has them).
std::uint64_t vertex_hash(const QaMesh& m, std::uint32_t v, bool full_attributes) {
  auto mix = [](std::uint64_t h, double d) {
    std::uint64_t u;
    std::memcpy(&u, &d, 8);
    h ^= u + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    return h;
  };
  std::uint64_t h = 0;
  for (double c : m.positions[v]) h = mix(h, c);
  if (v < m.normals.size())
    for (double c : m.normals[v]) h = mix(h, c);
  if (v < m.texcoords.size())
    for (double c : m.texcoords[v]) h = mix(h, c);
  if (full_attributes)
    for (std::size_t k = 0; k < m.attribute_stride; ++k) h = mix(h, m.attributes[v * m.attribute_stride + k]);
  return h;
}

// A vertex that should have been shared. Sorted by a hash of the bits, equal
// hashes compared exactly.
QaCheck check_duplicates(const QaMesh& m, const std::vector<char>& bad_vertex, const std::vector<std::uint32_t>& rep) {
  QaCheck duplicates = named("duplicate_vertices");
  const std::size_t nv = m.positions.size(), stride = m.attribute_stride;
  const bool full_attributes = m.attributes.size() == nv * stride;
  // Only the vertices of a welded group (members and their representative) can repeat another.
  std::vector<char> grouped(nv, 0);
  for (std::uint32_t v = 0; v < nv; ++v)
    if (!bad_vertex[v] && rep[v] != v) grouped[v] = grouped[rep[v]] = 1;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> order;
  for (std::uint32_t v = 0; v < nv; ++v)
    if (grouped[v]) order.push_back({vertex_hash(m, v, full_attributes), v});
  std::sort(order.begin(), order.end());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i + 1;
    while (j < order.size() && order[j].first == order[i].first) ++j;
    for (std::size_t a = i; a < j; ++a)
      for (std::size_t b = i; b < a; ++b)
        if ((full_attributes || stride == 0) && same_vertex(m, order[b].second, order[a].second)) {
          duplicates.add({{order[b].second, order[a].second}, m.positions[order[a].second], {}, {}});
          break;
        }
    i = j;
  }
  duplicates.summary =
      duplicates.passed ? "no duplicate vertices"
                        : std::to_string(duplicates.count) + " vertices repeat another's position and every attribute";
  return duplicates;
}

QaCheck check_seams(const QaMesh& m, const std::vector<char>& bad_vertex, const std::vector<std::uint32_t>& rep) {
  QaCheck seams = named("attribute_seams");
  const std::size_t nv = m.positions.size();
  std::vector<std::uint32_t> members(nv, 0);
  for (std::uint32_t v = 0; v < nv; ++v)
    if (!bad_vertex[v]) ++members[rep[v]];
  std::size_t split = 0;
  for (std::uint32_t v = 0; v < nv; ++v)
    if (members[v] > 1) ++split, seams.add({{v, members[v]}, m.positions[v], {}, double(members[v])});
  seams.summary = split == 0 ? "one vertex per position"
                             : std::to_string(split) +
                                   " positions carry several vertices (UV, normal or other attribute seams), welded "
                                   "for the surface checks";
  return seams;
}

// Every welded edge of the live triangles, with its uses.
using EdgeUses = std::unordered_map<std::uint64_t, EdgeUse>;
EdgeUses edge_uses(const Welded& w, const std::vector<std::uint32_t>& live) {
  EdgeUses edges;
  edges.reserve(live.size() * 2);
  for (auto t : live)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = w.triangles[t][std::size_t(e)], b = w.triangles[t][std::size_t((e + 1) % 3)];
      EdgeUse& u = edges[edge_key(a, b)];
      if (u.count < 2) u.triangles[u.count] = t;
      ++u.count;
      u.forward += a < b;
    }
  return edges;
}

// Triangles on a bad edge leave the later checks. Across a winding edge only
// the one with more bad edges goes (a flipped triangle has three), so the
// hole it leaves is its own.
std::vector<char> off_bad_edges(const Welded& w, const std::vector<std::uint32_t>& live, const EdgeUses& edges,
                                const std::vector<std::uint64_t>& bad) {
  std::vector<char> excluded(w.triangles.size(), 0);
  std::unordered_map<std::uint32_t, int> bad_edge_count;
  for (auto k : bad) {
    const EdgeUse& u = edges.at(k);
    for (int i = 0; i < std::min<int>(int(u.count), 2); ++i) ++bad_edge_count[u.triangles[i]];
  }
  std::unordered_map<std::uint64_t, char> over_shared;  // every triangle on such an edge goes
  for (auto k : bad) {
    const EdgeUse& u = edges.at(k);
    if (u.count > 2) {
      over_shared[k] = 1;
    } else {
      const auto a = u.triangles[0], b = u.triangles[1];
      excluded[bad_edge_count[a] > bad_edge_count[b] || (bad_edge_count[a] == bad_edge_count[b] && a > b) ? a : b] = 1;
    }
  }
  if (!over_shared.empty())
    for (auto t : live)
      for (int e = 0; e < 3; ++e)
        if (over_shared.count(edge_key(w.triangles[t][std::size_t(e)], w.triangles[t][std::size_t((e + 1) % 3)])))
          excluded[t] = 1;
  return excluded;
}

// Edges of more than two triangles, and edges whose two triangles run them
// the same way (opposite winding).
std::array<QaCheck, 2> check_edges(const QaMesh& m, const Welded& w, std::vector<std::uint32_t>& live) {
  QaCheck non_manifold_edges = named("non_manifold_edges"), winding = named("winding");
  const EdgeUses edges = edge_uses(w, live);
  std::vector<std::uint64_t> bad;
  for (const auto& [k, u] : edges)
    if (u.count > 2 || (u.count == 2 && u.forward != 1)) bad.push_back(k);
  std::sort(bad.begin(), bad.end());  // findings in a stable order
  const std::vector<char> excluded = off_bad_edges(w, live, edges, bad);
  for (auto k : bad) {
    const EdgeUse& u = edges.at(k);
    const auto a = std::uint32_t(k >> 32), b = std::uint32_t(k & 0xffffffffu);
    std::vector<std::uint64_t> ids{u.triangles[0], u.triangles[1]};
    if (u.count > 2)
      non_manifold_edges.add({ids, m.positions[a], m.positions[b], double(u.count)});
    else
      winding.add({ids, m.positions[a], m.positions[b], {}});
  }
  non_manifold_edges.summary = non_manifold_edges.passed ? "every edge has at most two triangles"
                                                         : std::to_string(non_manifold_edges.count) +
                                                               " edges are shared by more than two triangles";
  winding.summary = winding.passed ? "neighbours agree on winding"
                                   : std::to_string(winding.count) + " edges join triangles of opposite winding";
  std::erase_if(live, [&](std::uint32_t t) { return excluded[t] != 0; });
  return {std::move(non_manifold_edges), std::move(winding)};
}

// The live triangles into OpenMesh's half-edge structure, with a vertex per
// mesh vertex so that its indices are ours. A face it refuses would pinch a
// vertex: a finding. Returns the triangles it took.
std::vector<std::uint32_t> add_faces(OMesh& om, const QaMesh& m, const std::vector<char>& bad_vertex, const Welded& w,
                                     const std::vector<std::uint32_t>& live, QaCheck& pinched) {
  const std::size_t nv = m.positions.size();
  om.reserve(nv, live.size() * 3 / 2 + 3, live.size());
  std::vector<OMesh::VertexHandle> vh(nv);
  for (std::uint32_t v = 0; v < nv; ++v)
    vh[v] = bad_vertex[v] || w.rep[v] != v
                ? om.add_vertex(OMesh::Point(0, 0, 0))  // isolated
                : om.add_vertex(OMesh::Point(m.positions[v][0], m.positions[v][1], m.positions[v][2]));
  std::vector<std::uint32_t> in_mesh;
  for (auto t : live) {
    const auto& tri = w.triangles[t];
    if (om.add_face(vh[tri[0]], vh[tri[1]], vh[tri[2]]).is_valid())
      in_mesh.push_back(t);
    else
      pinched.add({{t}, centroid(m.positions, tri), {}, {}});
  }
  return in_mesh;
}

// The boundary loops, less the holes left by triangles an earlier check took
// out: those are that check's finding, not open boundaries.
QaCheck check_boundaries(const OMesh& om, const QaMesh& m, const std::vector<std::uint32_t>& rep,
                         const std::vector<std::uint32_t>& in_mesh, const MeshRules& rules) {
  QaCheck boundaries = named("open_boundaries");
  const std::size_t nv = m.positions.size();
  std::vector<char> kept(m.triangles.size(), 0), near_removed(nv, 0);
  for (auto t : in_mesh) kept[t] = 1;
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
    if (!kept[t])
      for (auto v : m.triangles[t])
        if (v < nv) near_removed[rep[v]] = 1;
  std::vector<char> seen(om.n_halfedges(), 0);
  std::size_t loops = 0;
  std::vector<QaFinding> loop_findings;
  for (auto h : om.halfedges()) {
    if (!om.is_boundary(h) || seen[std::size_t(h.idx())]) continue;
    const auto p = om.point(om.from_vertex_handle(h));
    std::size_t length = 0;
    bool from_removed = false;
    for (auto g = h; !seen[std::size_t(g.idx())]; g = om.next_halfedge_handle(g)) {
      seen[std::size_t(g.idx())] = 1, ++length;
      const auto v = std::size_t(om.from_vertex_handle(g).idx());
      from_removed = from_removed || (v < nv && near_removed[v]);
    }
    if (from_removed) continue;
    ++loops;
    loop_findings.push_back(
        {{std::uint64_t(om.from_vertex_handle(h).idx()), length}, Vec{p[0], p[1], p[2]}, {}, double(length)});
  }
  if (loops > rules.max_boundary_loops)
    for (auto& f : loop_findings) boundaries.add(std::move(f));
  boundaries.summary = std::to_string(loops) + " boundary loop" + (loops == 1 ? "" : "s") + " (at most " +
                       std::to_string(rules.max_boundary_loops) + " allowed)";
  return boundaries;
}

// OpenMesh: the half-edge structure finds vertices whose triangles do not
// form one fan, and walks the boundary loops. Sets the triangles it took,
// the surface the later checks see.
std::array<QaCheck, 2> check_fans_and_boundaries(const QaMesh& m, const std::vector<char>& bad_vertex, const Welded& w,
                                                 const std::vector<std::uint32_t>& live, const MeshRules& rules,
                                                 std::vector<std::uint32_t>& in_mesh) {
  QaCheck pinched = named("non_manifold_vertices");
  silence_openmesh();
  OMesh om;
  in_mesh = add_faces(om, m, bad_vertex, w, live, pinched);
  for (auto v : om.vertices())
    if (!om.is_isolated(v) && !om.is_manifold(v)) {
      const auto p = om.point(v);
      pinched.add({{std::uint64_t(v.idx())}, Vec{p[0], p[1], p[2]}, {}, {}});
    }
  QaCheck boundaries = check_boundaries(om, m, w.rep, in_mesh, rules);
  pinched.summary = pinched.passed ? "every vertex has one fan of triangles"
                                   : std::to_string(pinched.count) + " vertices are pinched";
  return {std::move(pinched), std::move(boundaries)};
}

QaCheck check_self_intersections(const QaMesh& m, const Welded& w, const std::vector<std::uint32_t>& in_mesh,
                                 const MeshRules& rules) {
  QaCheck intersections = named("self_intersections");
  std::vector<Triangle> tris;
  if (rules.self_intersections)
    for (auto t : in_mesh) tris.push_back(w.triangles[t]);
  auto corners = [&](std::uint32_t t) {
    return std::array<Vec, 3>{m.positions[w.triangles[t][0]], m.positions[w.triangles[t][1]],
                              m.positions[w.triangles[t][2]]};
  };
  for (const auto& [a, b] : self_intersections(m.positions, tris)) {
    const auto ta = in_mesh[a], tb = in_mesh[b];
    if (intersections.findings.size() < QaCheck::kKept) {
      const auto [from, to] = intersection_segment(corners(ta), corners(tb));
      intersections.add({{ta, tb}, from, to, length(sub(to, from))});
    } else {
      intersections.add({});
    }
  }
  intersections.summary =
      intersections.passed ? "no triangles cross" : std::to_string(intersections.count) + " pairs of triangles cross";
  return intersections;
}

// Unit length, and facing the side their triangles face.
std::array<QaCheck, 2> check_normals(const QaMesh& m, const std::vector<Vec>& face_normal,
                                     const std::vector<std::uint32_t>& in_mesh, const MeshRules& rules) {
  QaCheck normals = named("normals"), orientation = named("normal_orientation");
  if (m.normals.empty()) {
    if (rules.require_normals)
      normals.add({}), normals.summary = "no NORMAL attribute";
    else
      normals.summary = "no normals (not required: glTF clients compute flat normals)";
    orientation.summary = "no normals";
    return {std::move(normals), std::move(orientation)};
  }
  // Against the faces that use the vertex as stored (not welded): a seam vertex faces its own side.
  const std::size_t nv = m.positions.size();
  std::vector<Vec> face_sum(nv, Vec{});
  for (auto t : in_mesh)
    for (auto v : m.triangles[t])
      for (std::size_t k = 0; k < 3; ++k) face_sum[v][k] += face_normal[t][k];
  for (std::uint32_t v = 0; v < nv && v < m.normals.size(); ++v) {
    const Vec& n = m.normals[v];
    const bool finite_n = std::isfinite(n[0]) && std::isfinite(n[1]) && std::isfinite(n[2]);
    const double len = finite_n ? length(n) : std::nan("");
    if (!finite_n || std::fabs(len - 1.0) > rules.normal_length_tolerance)
      normals.add({{v}, m.positions[v], {}, len});
    else if (dot(n, face_sum[v]) < 0.0)
      orientation.add({{v}, m.positions[v], {}, dot(n, face_sum[v]) / length(face_sum[v])});
  }
  normals.summary =
      normals.passed ? "unit normals" : std::to_string(normals.count) + " normals are not finite unit vectors";
  orientation.summary =
      orientation.passed ? "normals agree with the winding"
                         : std::to_string(orientation.count) + " normals point against the side their triangles face";
  return {std::move(normals), std::move(orientation)};
}

QaCheck check_texcoords(const QaMesh& m, const MeshRules& rules) {
  QaCheck texcoords = named("texcoords");
  if (m.texcoords.empty()) {
    if (rules.require_texcoords)
      texcoords.add({}), texcoords.summary = "no TEXCOORD_0 attribute";
    else
      texcoords.summary = "no UVs (not required)";
    return texcoords;
  }
  for (std::uint32_t v = 0; v < m.texcoords.size(); ++v)
    if (!std::isfinite(m.texcoords[v][0]) || !std::isfinite(m.texcoords[v][1]))
      texcoords.add({{v}, m.positions[v], {}, {}});
  texcoords.summary =
      texcoords.passed ? "UVs present and finite" : std::to_string(texcoords.count) + " UVs are not finite";
  return texcoords;
}

QaCheck check_scale(const Box& box, const MeshRules& rules) {
  QaCheck scale = named("scale");
  char text[160];
  std::snprintf(text, sizeof text, "%.4g m across (allowed %.3g..%.3g m)", box.diagonal, rules.min_extent_m,
                rules.max_extent_m);
  scale.summary = text;
  if (box.empty())
    scale.summary = "no finite positions";  // finite_positions says so
  else if (box.diagonal < rules.min_extent_m || box.diagonal > rules.max_extent_m)
    scale.add({{}, box.lo, {}, box.diagonal});
  return scale;
}

QaCheck check_budget(const QaMesh& m, const MeshRules& rules) {
  QaCheck budget = named("triangle_budget");
  if (m.triangles.size() > rules.max_triangles) budget.add({{m.triangles.size()}, {}, {}, double(m.triangles.size())});
  budget.summary = std::to_string(m.triangles.size()) + " triangles" +
                   (rules.max_triangles == std::numeric_limits<std::size_t>::max()
                        ? ""
                        : " (budget " + std::to_string(rules.max_triangles) + ")");
  return budget;
}

template <std::size_t N>
void append(std::vector<QaCheck>& out, std::array<QaCheck, N>&& checks) {
  for (QaCheck& c : checks) out.push_back(std::move(c));
}

}  // namespace

// Each family of checks in the header's order. A triangle that fails one
// leaves `live`, so the later checks do not report it again.
std::vector<QaCheck> check_mesh(const QaMesh& m, const MeshRules& rules) {
  std::vector<QaCheck> out;
  std::vector<std::uint32_t> live;  // triangles that pass the checks so far
  out.push_back(check_indices(m, live));
  std::vector<char> bad_vertex;
  out.push_back(check_finite_positions(m, bad_vertex, live));
  const Box box = finite_box(m, bad_vertex);
  const Welded w = weld_surface(m, bad_vertex, rules.weld_tolerance * box.diagonal, live);
  std::vector<Vec> face_normal;
  out.push_back(check_degenerate(m, w, live, face_normal));
  out.push_back(check_duplicates(m, bad_vertex, w.rep));
  out.push_back(check_seams(m, bad_vertex, w.rep));
  append(out, check_edges(m, w, live));
  std::vector<std::uint32_t> in_mesh;  // the live triangles OpenMesh took
  append(out, check_fans_and_boundaries(m, bad_vertex, w, live, rules, in_mesh));
  out.push_back(check_self_intersections(m, w, in_mesh, rules));
  append(out, check_normals(m, face_normal, in_mesh, rules));
  out.push_back(check_texcoords(m, rules));
  out.push_back(check_scale(box, rules));
  out.push_back(check_budget(m, rules));
  return out;
}

}  // namespace worldsmith::qa
