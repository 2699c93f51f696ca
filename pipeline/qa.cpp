#include "pipeline/qa.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>

#include "exporters/files.h"
#include "exporters/gltf.h"
#include "exporters/road_files.h"
#include "exporters/landscape.h"
#include "mesh/error.h"

namespace worldsmith::pipeline {

namespace fs = std::filesystem;
using Vec = std::array<double, 3>;

QaSettings read_qa_rules(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the rules file for reading");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw InputError(path + ": not JSON: " + e.what());
  }
  if (!j.is_object()) throw InputError(path + ": expected a JSON object of rules");
  QaSettings s;
  auto number = [&](const std::string& key, double lo) {
    const auto& v = j[key];
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo)
      throw InputError(path + ": /" + key + ": expected a number >= " + std::to_string(lo) + ", got " + v.dump());
    return v.get<double>();
  };
  auto flag = [&](const std::string& key) {
    if (!j[key].is_boolean()) throw InputError(path + ": /" + key + ": expected true or false, got " + j[key].dump());
    return j[key].get<bool>();
  };
  for (const auto& [key, value] : j.items()) {
    if (key == "max_triangles") s.rules.max_triangles = std::size_t(number(key, 1));
    else if (key == "max_file_triangles") s.max_file_triangles = std::size_t(number(key, 1));
    else if (key == "max_boundary_loops") s.rules.max_boundary_loops = std::size_t(number(key, 0));
    else if (key == "min_extent_m") s.rules.min_extent_m = number(key, 0);
    else if (key == "max_extent_m") s.rules.max_extent_m = number(key, 0);
    else if (key == "normal_length_tolerance") s.rules.normal_length_tolerance = number(key, 0);
    else if (key == "max_error_m") s.max_error_m = number(key, 0);
    else if (key == "require_normals") s.rules.require_normals = flag(key);
    else if (key == "require_texcoords") s.rules.require_texcoords = flag(key);
    else throw InputError(path + ": /" + key + ": unknown rule (known: max_triangles, max_file_triangles, max_boundary_loops, "
                                             "min_extent_m, max_extent_m, normal_length_tolerance, max_error_m, require_normals, require_texcoords)");
  }
  if (s.rules.min_extent_m > s.rules.max_extent_m) throw InputError(path + ": /min_extent_m: larger than max_extent_m");
  return s;
}

namespace {

Vec transform(const std::array<double, 16>& m, const Vec& p, double w) {
  return {m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12] * w, m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13] * w,
          m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14] * w};
}

// The primitive in world (glTF) axes, ready for the checks.
mesh::QaMesh world_mesh(const exporters::ReadPrimitive& r) {
  mesh::QaMesh m;
  const auto& d = r.data;
  for (std::size_t v = 0; v < d.vertex_count(); ++v)
    m.positions.push_back(transform(r.to_world, {d.positions[3 * v], d.positions[3 * v + 1], d.positions[3 * v + 2]}, 1.0));
  if (d.normals.size() == d.positions.size())
    for (std::size_t v = 0; v < d.vertex_count(); ++v) {
      // Normals transform by the inverse transpose; for the rotations and
      // uniform scales of scene graphs a renormalised direction is the same.
      Vec n = transform(r.to_world, {d.normals[3 * v], d.normals[3 * v + 1], d.normals[3 * v + 2]}, 0.0);
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      const double in = std::sqrt(double(d.normals[3 * v]) * d.normals[3 * v] + double(d.normals[3 * v + 1]) * d.normals[3 * v + 1] +
                                  double(d.normals[3 * v + 2]) * d.normals[3 * v + 2]);
      if (len > 0) for (auto& c : n) c *= in / len;  // keep the stored length: non-unit normals must still show
      m.normals.push_back(n);
    }
  if (d.texcoords.size() == 2 * d.vertex_count())
    for (std::size_t v = 0; v < d.vertex_count(); ++v) m.texcoords.push_back({d.texcoords[2 * v], d.texcoords[2 * v + 1]});
  for (std::size_t k = 0; k + 2 < d.indices.size(); k += 3) m.triangles.push_back({d.indices[k], d.indices[k + 1], d.indices[k + 2]});
  return m;
}

// Reader defects and POSITION min/max, the checks a file's structure gets.
void structure_checks(const exporters::ReadPrimitive& r, std::vector<mesh::QaCheck>& out) {
  mesh::QaCheck structure;
  structure.name = "structure";
  for (const auto& d : r.defects) structure.add({{}, {}}), structure.summary += (structure.summary.empty() ? "" : "; ") + d;
  if (r.mode != 4) structure.add({{}, {}}), structure.summary += "mode " + std::to_string(r.mode) + " is not triangles (not checked further)";
  if (structure.passed) structure.summary = std::string("accessors, buffers") + (r.draco ? " and the Draco stream" : "") + " read completely";
  out.push_back(structure);

  mesh::QaCheck bounds;
  bounds.name = "position_bounds";
  const auto& p = r.data.positions;
  if (!r.declared_min || !r.declared_max) {
    bounds.add({{}, {}});
    bounds.summary = "POSITION has no min/max";
  } else if (!p.empty()) {
    std::array<float, 3> lo{p[0], p[1], p[2]}, hi = lo;
    for (std::size_t k = 0; k < p.size(); ++k) lo[k % 3] = std::min(lo[k % 3], p[k]), hi[k % 3] = std::max(hi[k % 3], p[k]);
    for (int c = 0; c < 3; ++c)
      if (float((*r.declared_min)[std::size_t(c)]) != lo[std::size_t(c)] || float((*r.declared_max)[std::size_t(c)]) != hi[std::size_t(c)]) {
        bounds.add({{std::uint64_t(c)}, {}});
      }
    bounds.summary = bounds.passed ? "POSITION min/max match the data" : "POSITION min/max differ from the data in " + std::to_string(bounds.count) + " components";
  }
  out.push_back(bounds);
}

// Tiles of a set meet vertex for vertex: where two primitives' ground boxes
// (x, z) share a side, the vertices each has on that side are the same points.
mesh::QaCheck tile_borders(const std::vector<mesh::QaMesh>& meshes) {
  mesh::QaCheck c;
  c.name = "tile_borders";
  constexpr double eps = 1e-5;
  struct Box { double x0, z0, x1, z1; };
  std::vector<Box> boxes;
  for (const auto& m : meshes) {
    Box b{1e300, 1e300, -1e300, -1e300};
    for (const auto& p : m.positions)
      if (std::isfinite(p[0]) && std::isfinite(p[2])) b.x0 = std::min(b.x0, p[0]), b.z0 = std::min(b.z0, p[2]), b.x1 = std::max(b.x1, p[0]), b.z1 = std::max(b.z1, p[2]);
    boxes.push_back(b);
  }
  auto key = [](const Vec& p) { return std::array<long long, 3>{std::llround(p[0] / 1e-5), std::llround(p[1] / 1e-5), std::llround(p[2] / 1e-5)}; };
  std::size_t seams = 0;
  for (std::size_t a = 0; a < meshes.size(); ++a)
    for (std::size_t b = a + 1; b < meshes.size(); ++b) {
      const Box &A = boxes[a], &B = boxes[b];
      // The shared side: a vertical line x = const or a horizontal one z = const, of positive length.
      for (int axis = 0; axis < 2; ++axis) {
        const double a_lo = axis == 0 ? A.x0 : A.z0, a_hi = axis == 0 ? A.x1 : A.z1, b_lo = axis == 0 ? B.x0 : B.z0, b_hi = axis == 0 ? B.x1 : B.z1;
        double line;
        if (std::fabs(a_hi - b_lo) < eps) line = a_hi;
        else if (std::fabs(b_hi - a_lo) < eps) line = b_hi;
        else continue;
        const double o_lo = std::max(axis == 0 ? A.z0 : A.x0, axis == 0 ? B.z0 : B.x0), o_hi = std::min(axis == 0 ? A.z1 : A.x1, axis == 0 ? B.z1 : B.x1);
        if (o_hi - o_lo < eps) continue;
        ++seams;
        // The ends of edges that run along the side: a vertex that only
        // touches it (a tile corner at the edge of a road's hole) is not part
        // of the seam.
        auto on_side = [&](const mesh::QaMesh& m, std::map<std::array<long long, 3>, std::pair<std::size_t, Vec>>& pts) {
          auto on_line = [&](const Vec& p) {
            const double across = axis == 0 ? p[0] : p[2], along = axis == 0 ? p[2] : p[0];
            return std::fabs(across - line) < eps && along > o_lo - eps && along < o_hi + eps;
          };
          for (const auto& t : m.triangles)
            for (int e = 0; e < 3; ++e) {
              const auto a = t[std::size_t(e)], b = t[std::size_t((e + 1) % 3)];
              if (a >= m.positions.size() || b >= m.positions.size() || !on_line(m.positions[a]) || !on_line(m.positions[b])) continue;
              pts.emplace(key(m.positions[a]), std::pair{std::size_t(a), m.positions[a]});
              pts.emplace(key(m.positions[b]), std::pair{std::size_t(b), m.positions[b]});
            }
        };
        std::map<std::array<long long, 3>, std::pair<std::size_t, Vec>> pa, pb;
        on_side(meshes[a], pa);
        on_side(meshes[b], pb);
        for (const auto& [k, v] : pa)
          if (!pb.count(k)) c.add({{a, v.first}, v.second});
        for (const auto& [k, v] : pb)
          if (!pa.count(k)) c.add({{b, v.first}, v.second});
      }
    }
  c.summary = c.passed ? std::to_string(seams) + " shared tile sides match vertex for vertex"
                       : std::to_string(c.count) + " border vertices have no partner across " + std::to_string(seams) + " shared tile sides (cracks or T-junctions)";
  return c;
}

}  // namespace

namespace {

// Edges used by one triangle, as unordered pairs of exact positions.
using Edge = std::pair<Vec, Vec>;
std::vector<Edge> open_edges(const mesh::QaMesh& m) {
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

mesh::QaCheck road_seams(std::string_view terrain_glb, std::string_view roads_glb, const std::string& name) {
  mesh::QaCheck c;
  c.name = "road_seams";
  // Terrain edges around holes: open edges that do not lie along a side of their tile.
  std::vector<Edge> terrain;
  std::size_t tiles = 0;
  for (const auto& p : exporters::read_gltf(terrain_glb, name, ".")) {
    const auto m = world_mesh(p);
    if (m.positions.empty()) continue;
    ++tiles;
    double x0 = 1e300, z0 = 1e300, x1 = -1e300, z1 = -1e300;
    for (const auto& v : m.positions) x0 = std::min(x0, v[0]), x1 = std::max(x1, v[0]), z0 = std::min(z0, v[2]), z1 = std::max(z1, v[2]);
    for (const auto& e : open_edges(m)) {
      const auto& [a, b] = e;
      const bool on_side = (a[0] == x0 && b[0] == x0) || (a[0] == x1 && b[0] == x1) || (a[2] == z0 && b[2] == z0) || (a[2] == z1 && b[2] == z1);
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
  auto close = [&](const Vec& a, const Vec& b) { return std::fabs(a[0] - b[0]) <= tol && std::fabs(a[1] - b[1]) <= tol && std::fabs(a[2] - b[2]) <= tol; };
  auto same = [&](const Edge& a, const Edge& b) {
    return (close(a.first, b.first) && close(a.second, b.second)) || (close(a.first, b.second) && close(a.second, b.first));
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
      for (const auto& e : open_edges(world_mesh(p))) road_all.push_back(e), owner.push_back(prim);
      ++prim;
    }
  }
  Index road_at;
  for (std::size_t k = 0; k < road_all.size(); ++k) road_at[bucket(road_all[k], 0, 0, 0)].push_back(k);
  std::vector<Edge> road;
  for (std::size_t k = 0; k < road_all.size(); ++k)
    if (find(road_at, road_all, road_all[k], [&](std::size_t m) { return owner[m] != owner[k]; }) < 0) road.push_back(road_all[k]);
  Index terrain_at;
  for (std::size_t k = 0; k < terrain.size(); ++k) terrain_at[bucket(terrain[k], 0, 0, 0)].push_back(k);
  std::vector<char> terrain_matched(terrain.size(), 0);
  std::size_t matched = 0, unmatched_road = 0;
  for (const auto& e : road) {
    const auto k = find(terrain_at, terrain, e, [&](std::size_t m) { return !terrain_matched[m]; });
    if (k >= 0) terrain_matched[std::size_t(k)] = 1, ++matched;
    else ++unmatched_road, c.add({{}, e.first});
  }
  for (std::size_t k = 0; k < terrain.size(); ++k)
    if (!terrain_matched[k]) c.add({{}, terrain[k].first});
  c.summary = c.passed ? std::to_string(matched) + " road outline edges are terrain hole edges, vertex for vertex, in " + std::to_string(tiles) + " tiles"
                       : std::to_string(c.count) + " outline edges have no partner (" + std::to_string(unmatched_road) +
                             " road edges without terrain, the rest terrain hole edges without road)";
  return c;
}

exporters::QaFileReport qa_file(std::string_view bytes, const std::string& name, const std::string& base_dir, const QaSettings& s) {
  const auto prims = exporters::read_gltf(bytes, name, base_dir);
  exporters::QaFileReport report;
  report.path = name;
  report.primitives.resize(prims.size());
  std::vector<mesh::QaMesh> meshes(prims.size());
  tbb::parallel_for(std::size_t(0), prims.size(), [&](std::size_t k) {
    meshes[k] = world_mesh(prims[k]);
    auto& p = report.primitives[k];
    p.name = prims[k].name;
    p.vertices = meshes[k].positions.size();
    p.triangles = meshes[k].triangles.size();
    structure_checks(prims[k], p.checks);
    if (!prims[k].defects.empty()) return;  // the data is incomplete: the structure check says why
    // A terrain tile cut by roads (extras "roads") has holes, and a road may
    // split its outline: `road_seams` checks those edges instead.
    mesh::QaRules rules = s.rules;
    if (prims[k].extras.is_object() && prims[k].extras.value("roads", false)) rules.max_boundary_loops = std::size_t(-1);
    auto checks = mesh::check_mesh(meshes[k], rules);
    p.checks.insert(p.checks.end(), checks.begin(), checks.end());
  });
  report.ground_box = {1e300, 1e300, -1e300, -1e300};
  for (std::size_t k = 0; k < prims.size(); ++k) {
    report.triangles += report.primitives[k].triangles;
    for (const auto& p : meshes[k].positions)
      if (std::isfinite(p[0]) && std::isfinite(p[2]))
        report.ground_box = {std::min(report.ground_box[0], p[0]), std::min(report.ground_box[1], p[2]), std::max(report.ground_box[2], p[0]),
                             std::max(report.ground_box[3], p[2])};
  }
  if (report.ground_box[0] > report.ground_box[2]) report.ground_box = {};
  if (prims.size() > 1) report.set_checks.push_back(tile_borders(meshes));
  if (s.max_file_triangles) {
    mesh::QaCheck c;
    c.name = "file_triangle_budget";
    if (report.triangles > *s.max_file_triangles) c.add({{report.triangles}, {}});
    c.summary = std::to_string(report.triangles) + " triangles (budget " + std::to_string(*s.max_file_triangles) + ")";
    report.set_checks.push_back(c);
  }
  if (s.heightfield) {
    // The true largest vertical error over every heightfield sample, in world axes.
    std::vector<Vec> world;
    std::vector<mesh::Triangle> tris;
    std::optional<double> bound = s.max_error_m;
    for (std::size_t k = 0; k < prims.size(); ++k) {
      const auto base = std::uint32_t(world.size());
      for (const auto& p : meshes[k].positions) world.push_back(exporters::from_gltf(p));
      for (const auto& t : meshes[k].triangles)
        if (t[0] < meshes[k].positions.size() && t[1] < meshes[k].positions.size() && t[2] < meshes[k].positions.size())
          tris.push_back({base + t[0], base + t[1], base + t[2]});
      if (prims[k].extras.is_object() && prims[k].extras.contains("error_bound_m") && prims[k].extras["error_bound_m"].is_number())
        bound = std::min(bound.value_or(1e300), prims[k].extras["error_bound_m"].get<double>());
    }
    mesh::QaCheck c;
    c.name = "heightmap_error";
    const double e = mesh::max_vertical_error(*s.heightfield, world, tris);
    if (bound && !(e <= *bound)) c.add({{}, {}});
    char text[200];
    std::snprintf(text, sizeof text, "largest vertical error %.4f m over every heightmap sample%s", e,
                  bound ? (" (bound " + std::to_string(*bound) + " m)").c_str() : " (no bound stated)");
    c.summary = text;
    report.set_checks.push_back(c);
  }
  return report;
}

bool run_qa_command(const QaCommand& c, Log& log) {
  QaSettings settings = c.rules ? read_qa_rules(*c.rules) : QaSettings{};
  std::vector<std::string> files;
  for (const auto& in : c.inputs) {
    if (fs::is_directory(in)) {
      std::vector<std::string> found;
      for (const auto& e : fs::recursive_directory_iterator(in)) {
        const auto ext = e.path().extension().string();
        if (e.is_regular_file() && (ext == ".glb" || ext == ".gltf" || ext == ".GLB" || ext == ".GLTF")) found.push_back(e.path().string());
      }
      std::sort(found.begin(), found.end());
      if (found.empty()) throw InputError(in + ": no .glb or .gltf files in this directory");
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::exists(in)) {
      files.push_back(in);
    } else {
      throw InputError(in + ": no such file or directory");
    }
  }
  mesh::Heightfield field;
  if (c.heightmap) {
    if (!(c.z_max > c.z_min)) throw InputError("--z-range: expected MIN MAX with MIN < MAX");
    if (!(c.spacing > 0)) throw InputError("--spacing: expected a positive number of metres");
    const auto h = exporters::read_heightmap16(*c.heightmap);
    field = mesh::Heightfield(h.width, h.height, c.spacing, 0.0, 0.0);
    for (int row = 0; row < h.height; ++row)  // row 0 is the north edge
      for (int i = 0; i < h.width; ++i)
        field.at(i, h.height - 1 - row) = exporters::heightmap_metres(h.values[std::size_t(row) * std::size_t(h.width) + std::size_t(i)], c.z_min, c.z_max);
    settings.heightfield = &field;
  }
  log.stage_begin("qa");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<exporters::QaFileReport> reports(files.size());
  std::vector<std::string> unreadable(files.size());
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(std::size_t(0), files.size(), [&](std::size_t k) {
    try {
      const std::string bytes = exporters::read_file_bytes(files[k]);
      const auto dir = fs::path(files[k]).parent_path().string();
      reports[k] = qa_file(bytes, files[k], dir.empty() ? "." : dir, settings);
    } catch (const InputError& e) {
      unreadable[k] = e.what();
    }
    log.progress(double(++done) / double(files.size()));
  });
  log.stage_end(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  std::string errors;
  for (const auto& u : unreadable)
    if (!u.empty()) errors += (errors.empty() ? "" : "\n") + u;
  if (!errors.empty()) throw InputError(errors);

  const std::string text = c.json ? exporters::qa_json(reports) : exporters::qa_table(reports);
  std::fwrite(text.data(), 1, text.size(), stdout);
  if (!c.out_dir.empty()) {
    exporters::OutputDir out(c.out_dir);
    out.write("report.json", exporters::qa_json(reports));
    out.write("report.html", exporters::qa_html(reports));
  }
  bool all = true;
  for (const auto& r : reports) all = all && r.passed();
  return all;
}

}  // namespace worldsmith::pipeline
