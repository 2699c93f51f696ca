#include "qa/qa.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "exporters/files.h"
#include "exporters/gltf.h"
#include "exporters/input_file.h"
#include "exporters/road_files.h"
#include "mesh/error.h"

namespace worldsmith::qa {

namespace {

using Matrix = std::array<double, 16>;  // column-major

Vec transform(const Matrix& m, const Vec& p, double w) {
  return {m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12] * w, m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13] * w,
          m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14] * w};
}

double determinant(const Matrix& m) {
  return m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) + m[8] * (m[1] * m[6] - m[5] * m[2]);
}

// The primitive in world (glTF) axes. Normals go by the inverse transpose
// (their stored length kept, so non-unit normals still show); under a
// mirroring transform the winding flips, as glTF 3.7.4 says it does for
// rendering, so the checks see the faces a client draws.
QaMesh world_mesh(const Matrix& to_world, const exporters::Primitive& d) {
  QaMesh m;
  const std::size_t n = d.vertex_count();
  m.positions.reserve(n);
  for (std::size_t v = 0; v < n; ++v)
    m.positions.push_back(
        transform(to_world, {d.positions[3 * v], d.positions[3 * v + 1], d.positions[3 * v + 2]}, 1.0));
  const double det = determinant(to_world);
  if (d.normals.size() == d.positions.size()) {
    // The cofactor matrix is det * the inverse transpose; c[3j + i] is cofactor (i, j).
    const Matrix& a = to_world;
    const std::array<double, 9> c{a[5] * a[10] - a[6] * a[9], a[6] * a[8] - a[4] * a[10], a[4] * a[9] - a[5] * a[8],
                                  a[2] * a[9] - a[1] * a[10], a[0] * a[10] - a[2] * a[8], a[1] * a[8] - a[0] * a[9],
                                  a[1] * a[6] - a[2] * a[5],  a[2] * a[4] - a[0] * a[6],  a[0] * a[5] - a[1] * a[4]};
    const double sign = det < 0 ? -1.0 : 1.0;
    m.normals.reserve(n);
    for (std::size_t v = 0; v < n; ++v) {
      const Vec s{d.normals[3 * v], d.normals[3 * v + 1], d.normals[3 * v + 2]};
      Vec t{sign * (c[0] * s[0] + c[3] * s[1] + c[6] * s[2]), sign * (c[1] * s[0] + c[4] * s[1] + c[7] * s[2]),
            sign * (c[2] * s[0] + c[5] * s[1] + c[8] * s[2])};
      const double len = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]),
                   in = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
      if (len > 0 && std::isfinite(len))
        for (auto& x : t) x *= in / len;
      else
        t = s;
      m.normals.push_back(t);
    }
  }
  if (d.texcoords.size() == 2 * n)
    for (std::size_t v = 0; v < n; ++v) m.texcoords.push_back({d.texcoords[2 * v], d.texcoords[2 * v + 1]});
  m.triangles.reserve(d.indices.size() / 3);
  for (std::size_t k = 0; k + 2 < d.indices.size(); k += 3)
    m.triangles.push_back(det < 0 ? mesh::Triangle{d.indices[k], d.indices[k + 2], d.indices[k + 1]}
                                  : mesh::Triangle{d.indices[k], d.indices[k + 1], d.indices[k + 2]});
  return m;
}

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char text[200];
  std::snprintf(text, sizeof text, f, a, b, c);
  return text;
}

// Reader defects, the primitive mode and POSITION's min/max.
void structure_checks(const exporters::MeshPrimitive& p, const std::vector<exporters::MeshUse>& uses,
                      std::vector<QaCheck>& out) {
  QaCheck structure;
  structure.name = "structure";
  std::vector<std::string> defects = p.defects;
  if (!uses.empty()) defects.insert(defects.end(), uses.front().defects.begin(), uses.front().defects.end());
  for (const auto& d : defects) structure.add({}), structure.summary += (structure.summary.empty() ? "" : "; ") + d;
  if (structure.passed)
    structure.summary =
        std::string("accessors, buffers") + (p.draco ? " and the Draco stream" : "") + " read completely";
  out.push_back(structure);

  if (p.mode != 4 && p.mode != 5 && p.mode != 6) {
    QaCheck mode;
    mode.name = "primitive_mode";
    static const char* names[] = {"points", "lines", "a line loop", "a line strip"};
    mode.add({{std::uint64_t(p.mode)}, {}, {}, double(p.mode)});
    mode.summary = std::string(p.mode >= 0 && p.mode < 4 ? names[p.mode] : "an unknown mode") + " (" +
                   std::to_string(p.stored_indices) + " indices): not a surface, not checked as triangles";
    out.push_back(mode);
  }

  QaCheck bounds;
  bounds.name = "position_bounds";
  const auto& v = p.data.positions;
  if (!p.declared_min || !p.declared_max) {
    bounds.add({});
    bounds.summary = "POSITION has no min/max (glTF requires them)";
  } else if (!v.empty()) {
    std::array<float, 3> lo{v[0], v[1], v[2]}, hi = lo;
    for (std::size_t k = 0; k < v.size(); ++k)
      lo[k % 3] = std::min(lo[k % 3], v[k]), hi[k % 3] = std::max(hi[k % 3], v[k]);
    // Draco keeps the declared box of the data before quantisation: the decoded
    // data lies within a quantisation step of it (8 bits at the coarsest).
    double extent = 0;
    for (std::size_t c = 0; c < 3; ++c) extent = std::max(extent, double(hi[c]) - double(lo[c]));
    const double tol = p.draco ? extent / 255.0 : 0.0;
    static const char* axis = "xyz";
    for (std::size_t c = 0; c < 3; ++c) {
      const double dlo = (*p.declared_min)[c], dhi = (*p.declared_max)[c];
      const bool ok_lo = p.draco ? std::fabs(dlo - lo[c]) <= tol : float(dlo) == lo[c];
      const bool ok_hi = p.draco ? std::fabs(dhi - hi[c]) <= tol : float(dhi) == hi[c];
      if (!ok_lo)
        bounds.add({{c, 0}, {}, {}, dlo - lo[c]}), bounds.summary += std::string(bounds.summary.empty() ? "" : "; ") +
                                                                     axis[c] + " min declared " + fmt("%.9g", dlo) +
                                                                     ", data " + fmt("%.9g", lo[c]);
      if (!ok_hi)
        bounds.add({{c, 1}, {}, {}, dhi - hi[c]}), bounds.summary += std::string(bounds.summary.empty() ? "" : "; ") +
                                                                     axis[c] + " max declared " + fmt("%.9g", dhi) +
                                                                     ", data " + fmt("%.9g", hi[c]);
    }
    if (bounds.passed)
      bounds.summary = p.draco ? "POSITION min/max enclose the decoded data within its quantisation"
                               : "POSITION min/max match the data";
  } else {
    bounds.summary = "no positions";
  }
  out.push_back(bounds);
}

bool finite_all(const double* v, int n) {
  for (int k = 0; k < n; ++k)
    if (!std::isfinite(v[k])) return false;
  return true;
}

// The attributes beyond position, normal and UV: tangents, colours, skin, other UV sets, morph targets.
void attribute_checks(const exporters::MeshPrimitive& p, const QaMesh& m, int skin_joints,
                      std::vector<QaCheck>& checks) {
  const std::size_t nv = p.data.vertex_count();
  auto where = [&](std::size_t v) {
    return v < m.positions.size() ? std::optional<Vec>(m.positions[v]) : std::nullopt;
  };
  auto find = [&](const char* name) -> QaCheck& {
    for (auto& c : checks)
      if (c.name == name) return c;
    checks.emplace_back().name = name;
    return checks.back();
  };
  // Other UV sets join TEXCOORD_0's check.
  for (const auto& [name, a] : p.attributes) {
    if (name.rfind("TEXCOORD_", 0) != 0 || name == "TEXCOORD_0" || a.count() != nv) continue;
    QaCheck& c = find("texcoords");
    const std::size_t before = c.count;
    for (std::size_t v = 0; v < nv; ++v)
      if (!finite_all(&a.values[v * std::size_t(a.components)], a.components)) c.add({{v}, where(v), {}, {}});
    if (c.count > before) c.summary += "; " + std::to_string(c.count - before) + " " + name + " values are not finite";
  }
  {
    QaCheck& c = find("tangents");
    const auto it = p.attributes.find("TANGENT");
    if (it == p.attributes.end())
      c.summary = "no tangents";
    else if (it->second.components != 4 || it->second.count() != nv)
      c.add({}), c.summary = "TANGENT is not a VEC4 per vertex";
    else {
      for (std::size_t v = 0; v < nv; ++v) {
        const double* t = &it->second.values[4 * v];
        const double len = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        if (!finite_all(t, 4) || std::fabs(len - 1.0) > 0.01 || std::fabs(std::fabs(t[3]) - 1.0) > 1e-6)
          c.add({{v}, where(v), {}, len});
      }
      c.summary = c.passed ? "unit tangents with w = ±1"
                           : std::to_string(c.count) + " tangents are not unit or their w is not ±1";
    }
  }
  {
    QaCheck& c = find("colors");
    std::size_t sets = 0;
    for (const auto& [name, a] : p.attributes) {
      if (name.rfind("COLOR_", 0) != 0) continue;
      ++sets;
      if ((a.components != 3 && a.components != 4) || a.count() != nv) {
        c.add({}), c.summary = name + " is not a VEC3 or VEC4 per vertex";
        continue;
      }
      for (std::size_t v = 0; v < nv; ++v)
        for (int k = 0; k < a.components; ++k) {
          const double x = a.values[v * std::size_t(a.components) + std::size_t(k)];
          if (!(x >= 0.0 && x <= 1.0)) {
            c.add({{v}, where(v), {}, x});
            break;
          }
        }
    }
    if (c.summary.empty())
      c.summary = sets == 0  ? "no vertex colours"
                  : c.passed ? "colours within 0..1"
                             : std::to_string(c.count) + " colours are not finite or outside 0..1";
  }
  {
    QaCheck& c = find("skin");
    std::vector<double> sum(nv, 0.0);
    std::size_t sets = 0;
    for (int set = 0;; ++set) {
      const auto j = p.attributes.find("JOINTS_" + std::to_string(set)),
                 w = p.attributes.find("WEIGHTS_" + std::to_string(set));
      if (j == p.attributes.end() && w == p.attributes.end()) break;
      ++sets;
      if (j == p.attributes.end() || w == p.attributes.end()) {
        c.add({}), c.summary = "JOINTS_" + std::to_string(set) + " and WEIGHTS_" + std::to_string(set) +
                               " come in pairs; one is missing";
        continue;
      }
      if (j->second.components != 4 || w->second.components != 4 || j->second.count() != nv ||
          w->second.count() != nv) {
        c.add({}), c.summary = "JOINTS_" + std::to_string(set) + "/WEIGHTS_" + std::to_string(set) +
                               " are not a VEC4 per vertex";
        continue;
      }
      for (std::size_t v = 0; v < nv; ++v)
        for (std::size_t k = 0; k < 4; ++k) {
          const double joint = j->second.values[4 * v + k], weight = w->second.values[4 * v + k];
          if (!(weight >= 0.0))
            c.add({{v, k}, where(v), {}, weight});
          else if (skin_joints >= 0 && weight > 0 && !(joint < double(skin_joints)))
            c.add({{v, k}, where(v), {}, joint});
          sum[v] += weight;
        }
    }
    if (sets > 0 && c.passed) {
      // glTF 3.7.3.3: the weights sum to one; the Khronos validator allows
      // 2e-7 per weight of float rounding (and one step of a normalised type).
      const auto w0 = p.attributes.find("WEIGHTS_0");
      const double step = w0 == p.attributes.end()            ? 0
                          : w0->second.component_type == 5121 ? 1.0 / 255
                          : w0->second.component_type == 5123 ? 1.0 / 65535
                                                              : 0;
      const double tol = std::max(2e-7 * 4 * double(sets), step * 4 * double(sets)) + 1e-6;
      for (std::size_t v = 0; v < nv; ++v)
        if (std::fabs(sum[v] - 1.0) > tol) c.add({{v}, where(v), {}, sum[v]});
    }
    if (c.summary.empty())
      c.summary = sets == 0  ? "not skinned"
                  : c.passed ? "weights sum to 1 and name the skin's " + std::to_string(skin_joints) + " joints"
                             : std::to_string(c.count) +
                                   " vertex weights do not sum to 1, are negative, or name joints past the skin's " +
                                   std::to_string(skin_joints);
    if (sets > 0 && skin_joints < 0) c.summary += " (no node with a skin draws it)";
  }
  {
    QaCheck& c = find("morph_targets");
    for (std::size_t t = 0; t < p.targets.size(); ++t)
      for (const auto& [name, a] : p.targets[t]) {
        if (a.count() != nv) {
          c.add({{t}, {}, {}, double(a.count())});
          c.summary += (c.summary.empty() ? "" : "; ") +
                       ("target " + std::to_string(t) + " " + name + ": " + std::to_string(a.count()) + " values for " +
                        std::to_string(nv) + " vertices");
          continue;
        }
        for (std::size_t v = 0; v < nv; ++v)
          if (!finite_all(&a.values[v * std::size_t(a.components)], a.components)) c.add({{t, v}, where(v), {}, {}});
      }
    if (c.summary.empty())
      c.summary = p.targets.empty() ? "no morph targets"
                  : c.passed        ? std::to_string(p.targets.size()) + " morph targets of matching size"
                                    : std::to_string(c.count) + " morph target values are not finite";
  }
}

// Every attribute other than position, normal and UV_0, per vertex, for duplicate_vertices.
void add_attributes(const exporters::MeshPrimitive& p, QaMesh& m) {
  const std::size_t nv = p.data.vertex_count();
  std::vector<const exporters::ReadAttribute*> extra;
  for (const auto& [name, a] : p.attributes)
    if (name != "NORMAL" && name != "TEXCOORD_0" && a.components > 0 && a.count() == nv)
      extra.push_back(&a), m.attribute_stride += std::size_t(a.components);
  if (extra.empty()) return;
  m.attributes.reserve(nv * m.attribute_stride);
  for (std::size_t v = 0; v < nv; ++v)
    for (const auto* a : extra)
      m.attributes.insert(m.attributes.end(), a->values.begin() + std::ptrdiff_t(v * std::size_t(a->components)),
                          a->values.begin() + std::ptrdiff_t((v + 1) * std::size_t(a->components)));
}

bool is_terrain_tile(const nlohmann::json& extras) {
  return extras.is_object() && extras.contains("tile") && extras.contains("error_bound_m");
}

// Tiles of a set meet vertex for vertex: where two primitives' ground boxes
// (x, z) share a side, the vertices each has on that side are the same points.
QaCheck tile_borders(const std::vector<QaMesh>& meshes) {
  QaCheck c;
  c.name = "tile_borders";
  constexpr double eps = 1e-5;
  struct Box {
    double x0, z0, x1, z1;
  };
  std::vector<Box> boxes;
  for (const auto& m : meshes) {
    Box b{1e300, 1e300, -1e300, -1e300};
    for (const auto& p : m.positions)
      if (std::isfinite(p[0]) && std::isfinite(p[2]))
        b.x0 = std::min(b.x0, p[0]), b.z0 = std::min(b.z0, p[2]), b.x1 = std::max(b.x1, p[0]),
        b.z1 = std::max(b.z1, p[2]);
    boxes.push_back(b);
  }
  auto key = [](const Vec& p) {
    return std::array<long long, 3>{std::llround(p[0] / 1e-5), std::llround(p[1] / 1e-5), std::llround(p[2] / 1e-5)};
  };
  std::size_t seams = 0;
  for (std::size_t a = 0; a < meshes.size(); ++a)
    for (std::size_t b = a + 1; b < meshes.size(); ++b) {
      const Box &A = boxes[a], &B = boxes[b];
      // The shared side: a vertical line x = const or a horizontal one z = const, of positive length.
      for (int axis = 0; axis < 2; ++axis) {
        const double a_lo = axis == 0 ? A.x0 : A.z0, a_hi = axis == 0 ? A.x1 : A.z1, b_lo = axis == 0 ? B.x0 : B.z0,
                     b_hi = axis == 0 ? B.x1 : B.z1;
        double line;
        if (std::fabs(a_hi - b_lo) < eps)
          line = a_hi;
        else if (std::fabs(b_hi - a_lo) < eps)
          line = b_hi;
        else
          continue;
        const double o_lo = std::max(axis == 0 ? A.z0 : A.x0, axis == 0 ? B.z0 : B.x0),
                     o_hi = std::min(axis == 0 ? A.z1 : A.x1, axis == 0 ? B.z1 : B.x1);
        if (o_hi - o_lo < eps) continue;
        ++seams;
        // The ends of edges that run along the side: a vertex that only
        // touches it (a tile corner at the edge of a road's hole) is not part
        // of the seam.
        auto on_side = [&](const QaMesh& m, std::map<std::array<long long, 3>, std::pair<std::size_t, Vec>>& pts) {
          auto on_line = [&](const Vec& p) {
            const double across = axis == 0 ? p[0] : p[2], along = axis == 0 ? p[2] : p[0];
            return std::fabs(across - line) < eps && along > o_lo - eps && along < o_hi + eps;
          };
          for (const auto& t : m.triangles)
            for (int e = 0; e < 3; ++e) {
              const auto a = t[std::size_t(e)], b = t[std::size_t((e + 1) % 3)];
              if (a >= m.positions.size() || b >= m.positions.size() || !on_line(m.positions[a]) ||
                  !on_line(m.positions[b]))
                continue;
              pts.emplace(key(m.positions[a]), std::pair{std::size_t(a), m.positions[a]});
              pts.emplace(key(m.positions[b]), std::pair{std::size_t(b), m.positions[b]});
            }
        };
        std::map<std::array<long long, 3>, std::pair<std::size_t, Vec>> pa, pb;
        on_side(meshes[a], pa);
        on_side(meshes[b], pb);
        for (const auto& [k, v] : pa)
          if (!pb.count(k)) c.add({{a, v.first}, v.second, {}, {}});
        for (const auto& [k, v] : pb)
          if (!pa.count(k)) c.add({{b, v.first}, v.second, {}, {}});
      }
    }
  c.summary = c.passed ? std::to_string(seams) + " shared tile sides match vertex for vertex"
                       : std::to_string(c.count) + " border vertices have no partner across " + std::to_string(seams) +
                             " shared tile sides (cracks or T-junctions)";
  return c;
}

// Edges used by one triangle, as unordered pairs of exact positions.
using Edge = std::pair<Vec, Vec>;
std::vector<Edge> open_edges(const QaMesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (const auto& t : m.triangles)
    for (int e = 0; e < 3; ++e) {
      const auto a = t[std::size_t(e)], b = t[std::size_t((e + 1) % 3)];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<Edge> out;
  for (const auto& [e, n] : uses)
    if (n == 1) {
      const Vec &a = m.positions[e.first], &b = m.positions[e.second];
      out.push_back(a < b ? Edge{a, b} : Edge{b, a});
    }
  return out;
}

}  // namespace

FileReport check_file(std::string_view bytes, const std::string& name, const std::string& base_dir, const Rules& rules,
                      const mesh::Heightfield* heightfield) {
  const exporters::GltfAsset asset = exporters::read_gltf_asset(bytes, name, base_dir);
  FileReport report;
  report.path = name;
  bool terrain_extras = false, road_holes = false;
  for (const auto& uses : asset.uses)
    for (const auto& u : uses) {
      terrain_extras = terrain_extras || is_terrain_tile(u.extras);
      road_holes = road_holes || (u.extras.is_object() && u.extras.value("roads", false));
    }
  const bool terrain = rules.terrain.value_or(terrain_extras);
  auto severity = [&](const std::string& check) {
    // A terrain tile has one outline: open_boundaries is then a defect.
    if (terrain && check == "open_boundaries" && !rules.stated.count(check)) return Severity::error;
    return rules.of(check);
  };
  MeshRules mesh_rules = rules.mesh;
  mesh_rules.self_intersections = severity("self_intersections") != Severity::off;
  mesh_rules.max_boundary_loops = rules.max_boundary_loops.value_or(terrain ? 1 : 0);
  // A terrain tile cut by roads has holes, and a road may split its outline:
  // `road_seams` checks those edges instead.
  if (road_holes && !rules.max_boundary_loops) mesh_rules.max_boundary_loops = std::size_t(-1);

  const std::size_t n = asset.primitives.size();
  report.primitives.resize(n);
  std::vector<QaMesh> meshes(n);
  std::vector<char> surface_checked(n, 0);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) {
    const auto& p = asset.primitives[k];
    const auto& uses = asset.uses[std::size_t(p.mesh)];
    static const Matrix identity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    // A mesh drawn by several nodes is checked once, in its first node's frame.
    meshes[k] = world_mesh(uses.empty() ? identity : uses.front().to_world, p.data);
    auto& r = report.primitives[k];
    r.name = p.name, r.mesh = p.mesh, r.index = p.index, r.mode = p.mode;
    for (const auto& u : uses) r.nodes.push_back(u.path);
    r.vertices = meshes[k].positions.size();
    const bool surface = p.mode == 4 || p.mode == 5 || p.mode == 6;
    r.triangles = surface ? meshes[k].triangles.size() : 0;
    structure_checks(p, uses, r.checks);
    if (!surface) meshes[k].triangles.clear();
    if (p.defects.empty() && (uses.empty() || uses.front().defects.empty()) && surface) {
      surface_checked[k] = 1;
      add_attributes(p, meshes[k]);
      auto checks = check_mesh(meshes[k], mesh_rules);
      r.checks.insert(r.checks.end(), std::make_move_iterator(checks.begin()), std::make_move_iterator(checks.end()));
      int joints = -1;
      for (const auto& u : uses)
        joints = joints < 0 ? u.skin_joints : std::min(joints, u.skin_joints < 0 ? joints : u.skin_joints);
      attribute_checks(p, meshes[k], joints, r.checks);
    }
    for (auto& c : r.checks) c.severity = severity(c.name);
    std::erase_if(r.checks, [](const QaCheck& c) { return c.severity == Severity::off; });
  });

  report.lo = {1e300, 1e300, 1e300}, report.hi = {-1e300, -1e300, -1e300};
  for (std::size_t k = 0; k < n; ++k) {
    report.triangles += report.primitives[k].triangles;
    for (const auto& p : meshes[k].positions)
      if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))
        for (std::size_t c = 0; c < 3; ++c)
          report.lo[c] = std::min(report.lo[c], p[c]), report.hi[c] = std::max(report.hi[c], p[c]);
  }
  // No finite position: lo stays above hi, and the report has no bounds.
  std::size_t vertices = 0;
  for (const auto& m : meshes) vertices += m.positions.size();
  const std::size_t step = std::max<std::size_t>(1, vertices / 150);
  std::size_t at = 0;
  for (const auto& m : meshes)
    for (const auto& p : m.positions)
      if (at++ % step == 0 && std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))
        report.sample.push_back(p);

  auto& fc = report.file_checks;
  {
    QaCheck c;
    c.name = "images";
    std::size_t pixels = 0;
    for (std::size_t k = 0; k < asset.images.size(); ++k) {
      const auto& im = asset.images[k];
      pixels += std::size_t(std::max(im.width, 0)) * std::size_t(std::max(im.height, 0));
      if (!im.defect.empty())
        c.add({{k}, {}, {}, {}}), c.summary += (c.summary.empty() ? "" : "; ") + im.name + ": " + im.defect;
    }
    if (c.passed)
      c.summary = asset.images.empty() ? "no images"
                                       : std::to_string(asset.images.size()) + " images, " +
                                             fmt("%.3g", double(pixels) / 1e6) + " Mpixels, headers read";
    fc.push_back(std::move(c));
  }
  {
    QaCheck c;
    c.name = "references";
    for (const auto& b : asset.broken_references) c.add({}), c.summary += (c.summary.empty() ? "" : "; ") + b;
    if (c.passed) c.summary = "every node's mesh, skin and children exist";
    fc.push_back(std::move(c));
  }
  {
    QaCheck c;
    c.name = "compression";
    for (const auto& b : asset.decoding_defects) c.add({}), c.summary += (c.summary.empty() ? "" : "; ") + b;
    if (c.passed) c.summary = "every compressed buffer view decodes";
    fc.push_back(std::move(c));
  }
  {
    QaCheck c;
    c.name = "nothing_checked";
    std::size_t checked = 0;
    for (std::size_t k = 0; k < n; ++k)
      if (surface_checked[k]) checked += meshes[k].triangles.size();
    if (checked == 0) c.add({});
    c.summary = checked  ? std::to_string(checked) + " triangles checked"
                : n == 0 ? "the file has no mesh primitives: nothing to check"
                         : "no triangle could be checked (see structure and primitive_mode)";
    fc.push_back(std::move(c));
  }
  if (rules.max_file_triangles) {
    QaCheck c;
    c.name = "file_triangle_budget";
    if (report.triangles > *rules.max_file_triangles) c.add({{report.triangles}, {}, {}, double(report.triangles)});
    c.summary =
        std::to_string(report.triangles) + " triangles (budget " + std::to_string(*rules.max_file_triangles) + ")";
    fc.push_back(std::move(c));
  }
  if (terrain && n > 1) fc.push_back(tile_borders(meshes));
  if (heightfield) {
    // The true largest vertical error over every heightfield sample, in world axes.
    std::vector<Vec> world;
    std::vector<mesh::Triangle> tris;
    std::optional<double> bound = rules.max_error_m;
    for (std::size_t k = 0; k < n; ++k) {
      const auto base = std::uint32_t(world.size());
      for (const auto& p : meshes[k].positions) world.push_back(exporters::from_gltf(p));
      for (const auto& t : meshes[k].triangles)
        if (t[0] < meshes[k].positions.size() && t[1] < meshes[k].positions.size() && t[2] < meshes[k].positions.size())
          tris.push_back({base + t[0], base + t[1], base + t[2]});
      for (const auto& u : asset.uses[std::size_t(asset.primitives[k].mesh)])
        if (u.extras.is_object() && u.extras.contains("error_bound_m") && u.extras["error_bound_m"].is_number())
          bound = std::min(bound.value_or(1e300), u.extras["error_bound_m"].get<double>());
    }
    QaCheck c;
    c.name = "heightmap_error";
    const double e = mesh::max_vertical_error(*heightfield, world, tris);
    if (bound && !mesh::within_error_bound(e, *bound)) c.add({{}, {}, {}, e});
    c.summary = fmt("largest vertical error %.4f m over every heightmap sample", e) +
                (bound ? fmt(" (bound %.4g m)", *bound) : " (no bound stated)");
    fc.push_back(std::move(c));
  }
  for (auto& c : fc) c.severity = severity(c.name);
  std::erase_if(fc, [](const QaCheck& c) { return c.severity == Severity::off; });
  return report;
}

FileReport check_file_or_report(const std::string& path, const std::string& name, const Rules& rules,
                                const mesh::Heightfield* heightfield) {
  try {
    if (const std::string kind = exporters::irregular_file(path); !kind.empty())
      throw InputError(path + ": expected a regular file, got " + kind);
    const std::string bytes = exporters::read_file_bytes(path);
    const auto dir = std::filesystem::path(path).parent_path().string();
    return check_file(bytes, name, dir.empty() ? "." : dir, rules, heightfield);
  } catch (const InputError& e) {
    FileReport r;
    r.path = name;
    r.unreadable = e.what();
    return r;
  } catch (const std::bad_alloc&) {
    FileReport r;
    r.path = name;
    r.unreadable = name + ": needs more memory than there is to read";
    return r;
  }
}

QaCheck road_seams(std::string_view terrain_glb, std::string_view roads_glb, const std::string& name) {
  QaCheck c;
  c.name = "road_seams";
  // Terrain edges around holes: open edges that do not lie along a side of their tile.
  std::vector<Edge> terrain;
  std::size_t tiles = 0;
  for (const auto& p : exporters::read_gltf(terrain_glb, name, ".")) {
    const auto m = world_mesh(p.to_world, p.data);
    if (m.positions.empty()) continue;
    ++tiles;
    double x0 = 1e300, z0 = 1e300, x1 = -1e300, z1 = -1e300;
    for (const auto& v : m.positions)
      x0 = std::min(x0, v[0]), x1 = std::max(x1, v[0]), z0 = std::min(z0, v[2]), z1 = std::max(z1, v[2]);
    for (const auto& e : open_edges(m)) {
      const auto& [a, b] = e;
      const bool on_side = (a[0] == x0 && b[0] == x0) || (a[0] == x1 && b[0] == x1) || (a[2] == z0 && b[2] == z0) ||
                           (a[2] == z1 && b[2] == z1);
      if (!on_side) terrain.push_back(e);
    }
  }
  // Partners are the same points up to Draco's float dequantisation
  // (exporters::kSeamTolerance), found through 1 mm buckets of the edge's midpoint.
  const double tol = exporters::kSeamTolerance;
  auto bucket = [](const Edge& e, int dx, int dy, int dz) {
    return std::array<long long, 3>{std::llround(std::floor((e.first[0] + e.second[0]) * 500.0)) + dx,
                                    std::llround(std::floor((e.first[1] + e.second[1]) * 500.0)) + dy,
                                    std::llround(std::floor((e.first[2] + e.second[2]) * 500.0)) + dz};
  };
  auto close = [&](const Vec& a, const Vec& b) {
    return std::fabs(a[0] - b[0]) <= tol && std::fabs(a[1] - b[1]) <= tol && std::fabs(a[2] - b[2]) <= tol;
  };
  auto same = [&](const Edge& a, const Edge& b) {
    return (close(a.first, b.first) && close(a.second, b.second)) ||
           (close(a.first, b.second) && close(a.second, b.first));
  };
  using Index = std::map<std::array<long long, 3>, std::vector<std::size_t>>;
  auto find = [&](const Index& index, const std::vector<Edge>& edges, const Edge& e, auto&& accept) {
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          if (auto it = index.find(bucket(e, dx, dy, dz)); it != index.end())
            for (auto k : it->second)
              if (accept(k) && same(e, edges[k])) return std::ptrdiff_t(k);
    return std::ptrdiff_t(-1);
  };
  // Road outline edges; a junction's seam is open in both roads' meshes but inside the hole.
  std::vector<Edge> road_all;
  std::vector<std::size_t> owner;
  {
    std::size_t prim = 0;
    for (const auto& p : exporters::read_gltf(roads_glb, "meshes/roads.glb", ".")) {
      for (const auto& e : open_edges(world_mesh(p.to_world, p.data))) road_all.push_back(e), owner.push_back(prim);
      ++prim;
    }
  }
  Index road_at;
  for (std::size_t k = 0; k < road_all.size(); ++k) road_at[bucket(road_all[k], 0, 0, 0)].push_back(k);
  std::vector<Edge> road;
  for (std::size_t k = 0; k < road_all.size(); ++k)
    if (find(road_at, road_all, road_all[k], [&](std::size_t m) { return owner[m] != owner[k]; }) < 0)
      road.push_back(road_all[k]);
  Index terrain_at;
  for (std::size_t k = 0; k < terrain.size(); ++k) terrain_at[bucket(terrain[k], 0, 0, 0)].push_back(k);
  std::vector<char> terrain_matched(terrain.size(), 0);
  std::size_t matched = 0, unmatched_road = 0;
  for (const auto& e : road) {
    const auto k = find(terrain_at, terrain, e, [&](std::size_t m) { return !terrain_matched[m]; });
    if (k >= 0)
      terrain_matched[std::size_t(k)] = 1, ++matched;
    else
      ++unmatched_road, c.add({{}, e.first, e.second, {}});
  }
  for (std::size_t k = 0; k < terrain.size(); ++k)
    if (!terrain_matched[k]) c.add({{}, terrain[k].first, terrain[k].second, {}});
  c.summary = c.passed
                  ? std::to_string(matched) + " road outline edges are terrain hole edges, vertex for vertex, in " +
                        std::to_string(tiles) + " tiles"
                  : std::to_string(c.count) + " outline edges have no partner (" + std::to_string(unmatched_road) +
                        " road edges without terrain, the rest terrain hole edges without road)";
  return c;
}

}  // namespace worldsmith::qa
