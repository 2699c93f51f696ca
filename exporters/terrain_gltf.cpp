#include "exporters/terrain_gltf.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <stdexcept>

#include "exporters/gltf.h"

namespace worldsmith::exporters {

double draco_position_step(double max_error) { return std::exp2(std::floor(std::log2(max_error / 64.0))); }

double mesher_bound(double max_error, bool draco) {
  // Decoded heights are within step / 2 of the true ones; keep a hair more for float rounding.
  return draco ? max_error - 0.5 * draco_position_step(max_error) - 1e-6 * max_error : max_error;
}

namespace {

Node tile_node(const mesh::Heightfield& f, const mesh::TileMesh& t, int level, int ny, double error_bound) {
  Node node;
  const int y_from_north = ny - 1 - t.tile_y;
  node.name = "Tile_x" + std::to_string(t.tile_x) + "_y" + std::to_string(y_from_north) + "_LOD" + std::to_string(level);
  const double x0 = f.x_of(t.samples.x0), y0 = f.y_of(t.samples.y0);
  node.translation = to_gltf({x0, y0, 0.0});
  const double world_w = f.spacing() * (f.width() - 1), world_h = f.spacing() * (f.height() - 1);
  Primitive& p = node.mesh;
  for (const auto& v : t.vertices) {
    const auto g = to_gltf({f.x_of(v.i) - x0, f.y_of(v.j) - y0, double(f.at(v.i, v.j)) - double(v.drop)});
    const auto n = mesh::sample_normal(f, v.i, v.j);
    const auto gn = to_gltf({n[0], n[1], n[2]});
    for (int c = 0; c < 3; ++c) p.positions.push_back(float(g[std::size_t(c)])), p.normals.push_back(float(gn[std::size_t(c)]));
    p.texcoords.push_back(float(double(v.i) * f.spacing() / world_w));
    p.texcoords.push_back(float(double(f.height() - 1 - v.j) * f.spacing() / world_h));
  }
  for (const auto& tri : t.triangles) p.indices.insert(p.indices.end(), tri.begin(), tri.end());
  node.extras = {{"tile", {t.tile_x, y_from_north}}, {"lod", level}, {"error_bound_m", error_bound},
                 {"triangles", t.surface_triangles}};
  return node;
}

// The largest vertical error of a decoded tile against the heightfield, in world axes.
double decoded_error(const mesh::Heightfield& f, const Node& node, const Primitive& decoded) {
  std::vector<std::array<double, 3>> world(decoded.vertex_count());
  for (std::size_t v = 0; v < world.size(); ++v) {
    const auto w = from_gltf({decoded.positions[3 * v] + node.translation[0], decoded.positions[3 * v + 1] + node.translation[1],
                              decoded.positions[3 * v + 2] + node.translation[2]});
    world[v] = w;
  }
  std::vector<mesh::Triangle> tris(decoded.indices.size() / 3);
  for (std::size_t k = 0; k < tris.size(); ++k) tris[k] = {decoded.indices[3 * k], decoded.indices[3 * k + 1], decoded.indices[3 * k + 2]};
  return mesh::max_vertical_error(f, world, tris);
}

}  // namespace

TerrainLodGlb terrain_lod_glb(const mesh::Heightfield& f, const mesh::LodMesh& lod, int level, double error_bound, bool draco,
                              const std::string& generator) {
  const int ny = lod.tiles.empty() ? 0 : lod.tiles.back().tile_y + 1;
  std::vector<Node> nodes(lod.tiles.size());
  tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t k) { nodes[k] = tile_node(f, lod.tiles[k], level, ny, error_bound); });
  // Nodes in the order of their names: north row first.
  std::stable_sort(nodes.begin(), nodes.end(), [](const Node& a, const Node& b) {
    return a.extras["tile"][1] < b.extras["tile"][1] || (a.extras["tile"][1] == b.extras["tile"][1] && a.extras["tile"][0] < b.extras["tile"][0]);
  });

  TerrainLodGlb out;
  out.error_bound = error_bound;
  double step = draco ? draco_position_step(error_bound) : 0.0;
  for (int attempt = 0; attempt < 4; ++attempt, step *= 0.5) {
    for (auto& node : nodes) {
      node.draco.reset();
      if (!draco) continue;
      DracoSettings s;
      s.position_step = step;
      double ymin = 0.0, zmin = 0.0;
      for (std::size_t v = 0; v < node.mesh.vertex_count(); ++v)
        ymin = std::min(ymin, double(node.mesh.positions[3 * v + 1])), zmin = std::min(zmin, double(node.mesh.positions[3 * v + 2]));
      s.position_origin = {0.0, std::floor(ymin / step) * step, std::floor(zmin / step) * step};
      node.draco = s;
    }
    std::vector<EncodedPrimitive> encoded(nodes.size());
    std::vector<double> errors(nodes.size());
    tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t k) {
      encoded[k] = encode_primitive(nodes[k].mesh, nodes[k].draco);
      errors[k] = decoded_error(f, nodes[k], encoded[k].decoded);
    });
    double worst = 0.0;
    for (double e : errors) worst = std::max(worst, e);
    if (worst > error_bound) {
      if (!draco) throw std::runtime_error("terrain LOD" + std::to_string(level) + ": measured error " + std::to_string(worst) +
                                           " m exceeds the bound " + std::to_string(error_bound) + " m");
      continue;  // a finer grid (non-dyadic spacings are not on Draco's grid)
    }
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      nodes[k].extras["max_error_m"] = errors[k];
      const std::size_t tris = nodes[k].extras["triangles"];
      out.tiles.push_back({nodes[k].extras["tile"][0], nodes[k].extras["tile"][1], tris, errors[k]});
      out.triangles += tris;
    }
    out.bytes = assemble_glb(nodes, encoded, "Terrain", generator);
    out.max_error = worst;
    out.position_step = step;
    return out;
  }
  throw std::runtime_error("terrain LOD" + std::to_string(level) + ": Draco quantisation keeps breaking the error bound of " +
                           std::to_string(error_bound) + " m");
}

}  // namespace worldsmith::exporters
