#include "exporters/terrain_gltf.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "exporters/gltf.h"

namespace worldsmith::exporters {

double draco_position_step(double max_error) { return std::exp2(std::floor(std::log2(max_error / 64.0))); }

double position_grid(double max_error, bool roads, double spacing) {
  double step = draco_position_step(max_error);
  if (roads) step = std::min(step, mesh::kOutlineGrid);
  while (step > spacing) step *= 0.5;  // the samples stay on it (a coarse LOD of steep ground would move them)
  return step;
}

MesherBound mesher_bound(double max_error, double spacing, bool roads) {
  const double step = position_grid(max_error, roads, spacing);
  if (std::fmod(spacing, step) == 0.0) return {max_error, {step}};
  // Decoded heights are within step / 2 of the true ones; keep a hair more for float rounding.
  return {max_error - 0.5 * step - 1e-6 * max_error, {}};
}

namespace {

// Local positions are all >= 0 (the node sits at the tile's north-west corner
// at height z_base, the same for every tile of the LOD) so that Draco's
// quantisation origin is 0: Draco adds a non-zero origin in float and lands one
// ulp off the grid, differently in each tile, which would open hairline cracks.
Node tile_node(const mesh::Heightfield& f, const mesh::TileMesh& t, int level, int ny, double error_bound,
               double z_base) {
  Node node;
  const int y_from_north = ny - 1 - t.tile_y;
  node.name =
      "Tile_x" + std::to_string(t.tile_x) + "_y" + std::to_string(y_from_north) + "_LOD" + std::to_string(level);
  const double x0 = f.x_of(t.samples.x0), y1 = f.y_of(t.samples.y1 - 1);
  node.translation = to_gltf({x0, y1, z_base});
  const double world_w = f.spacing() * (f.width() - 1), world_h = f.spacing() * (f.height() - 1);
  // Where the full-resolution normal faces away from this LOD's own triangles
  // (steep detail under a coarse facet, or a skirt), the triangles' normal is used.
  std::vector<std::array<double, 3>> facing(t.vertices.size(), {0.0, 0.0, 0.0});
  auto world_of = [&](const mesh::TinVertex& v) -> std::array<double, 3> {
    return {f.origin_x() + v.x * f.spacing(), f.origin_y() + v.y * f.spacing(), double(v.z) - double(v.drop)};
  };
  for (const auto& tri : t.triangles) {
    const auto a = world_of(t.vertices[tri[0]]), b = world_of(t.vertices[tri[1]]), c = world_of(t.vertices[tri[2]]);
    const std::array<double, 3> u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const std::array<double, 3> n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    for (auto k : tri)
      for (int d = 0; d < 3; ++d) facing[k][std::size_t(d)] += n[std::size_t(d)];
  }
  Primitive& p = node.mesh;
  for (std::size_t k = 0; k < t.vertices.size(); ++k) {
    const auto& v = t.vertices[k];
    const auto w = world_of(v);
    const auto g = to_gltf({w[0] - x0, w[1] - y1, w[2] - z_base});
    const auto n = v.on_sample() ? mesh::sample_normal(f, int(v.x), int(v.y)) : mesh::normal_at(f, v.x, v.y);
    std::array<double, 3> wn{n[0], n[1], n[2]};
    const auto& fa = facing[k];
    // (Within 87 degrees of the triangles, so that Draco's normal quantisation cannot tip it over.)
    const double len = std::sqrt(fa[0] * fa[0] + fa[1] * fa[1] + fa[2] * fa[2]);
    if (len > 0.0 && wn[0] * fa[0] + wn[1] * fa[1] + wn[2] * fa[2] < 0.05 * len)
      wn = {fa[0] / len, fa[1] / len, fa[2] / len};
    const auto gn = to_gltf(wn);
    for (int c = 0; c < 3; ++c)
      p.positions.push_back(float(g[std::size_t(c)])), p.normals.push_back(float(gn[std::size_t(c)]));
    p.texcoords.push_back(float(v.x * f.spacing() / world_w));
    p.texcoords.push_back(float((double(f.height() - 1) - v.y) * f.spacing() / world_h));
  }
  for (const auto& tri : t.triangles) p.indices.insert(p.indices.end(), tri.begin(), tri.end());
  node.extras = {{"tile", {t.tile_x, y_from_north}},
                 {"lod", level},
                 {"error_bound_m", error_bound},
                 {"triangles", t.surface_triangles}};
  if (t.has_holes) node.extras["roads"] = true;
  return node;
}

// The largest vertical error of a decoded tile against the heightfield, in world axes.
double decoded_error(const mesh::Heightfield& f, const Node& node, const Primitive& decoded) {
  std::vector<std::array<double, 3>> world(decoded.vertex_count());
  for (std::size_t v = 0; v < world.size(); ++v) {
    const auto w =
        from_gltf({decoded.positions[3 * v] + node.translation[0], decoded.positions[3 * v + 1] + node.translation[1],
                   decoded.positions[3 * v + 2] + node.translation[2]});
    world[v] = w;
  }
  std::vector<mesh::Triangle> tris(decoded.indices.size() / 3);
  for (std::size_t k = 0; k < tris.size(); ++k)
    tris[k] = {decoded.indices[3 * k], decoded.indices[3 * k + 1], decoded.indices[3 * k + 2]};
  return mesh::max_vertical_error(f, world, tris);
}

}  // namespace

TerrainLodGlb terrain_lod_glb(const mesh::Heightfield& f, const mesh::LodMesh& lod, int level, double error_bound,
                              bool draco, const std::string& generator, std::vector<std::uint8_t> base_color_png) {
  const int ny = lod.tiles.empty() ? 0 : lod.tiles.back().tile_y + 1;
  // One base height for the LOD, below every vertex (skirts included), on the Draco grid.
  double lowest = double(f.range().first);
  for (const auto& t : lod.tiles)
    for (std::size_t k = t.surface_vertices; k < t.vertices.size(); ++k)
      lowest = std::min(lowest, double(t.vertices[k].z) - double(t.vertices[k].drop));
  const double unit = draco_position_step(error_bound);
  const double z_base = std::floor(lowest / unit) * unit;
  std::vector<Node> nodes(lod.tiles.size());
  tbb::parallel_for(std::size_t(0), nodes.size(),
                    [&](std::size_t k) { nodes[k] = tile_node(f, lod.tiles[k], level, ny, error_bound, z_base); });
  // Nodes in the order of their names: north row first.
  std::stable_sort(nodes.begin(), nodes.end(), [](const Node& a, const Node& b) {
    return a.extras["tile"][1] < b.extras["tile"][1] ||
           (a.extras["tile"][1] == b.extras["tile"][1] && a.extras["tile"][0] < b.extras["tile"][0]);
  });

  TerrainLodGlb out;
  out.error_bound = error_bound;
  // With roads every tile keeps the outline's grid (neighbours must quantise
  // their shared border alike), so that seam vertices decode to the road mesh's own.
  const bool roads =
      std::any_of(lod.tiles.begin(), lod.tiles.end(), [](const mesh::TileMesh& t) { return t.has_holes; });
  // Without Draco the file holds what a Draco decoder would get from the one
  // with it, vertex for vertex: the container changes, the world does not.
  double step = position_grid(error_bound, roads, f.spacing());
  // One quantisation for every tile: their shared border vertices decode alike.
  double extent = 0.0;
  for (const auto& node : nodes)
    for (float v : node.mesh.positions) extent = std::max(extent, double(v));
  for (int attempt = 0; attempt < 4; ++attempt, step *= 0.5) {
    for (auto& node : nodes) {
      DracoSettings s;
      s.position_extent = extent;
      s.position_step = step;  // origin 0: every local position is >= 0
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
    if (!mesh::within_error_bound(worst, error_bound))
      continue;                            // a finer grid (non-dyadic spacings are not on Draco's grid)
    worst = std::min(worst, error_bound);  // equal to it but for rounding
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      if (!draco) nodes[k].draco.reset();  // plain accessors of the decoded mesh
      const double error = std::min(errors[k], error_bound);
      nodes[k].extras["max_error_m"] = error;
      const std::size_t tris = nodes[k].extras["triangles"];
      out.tiles.push_back({nodes[k].extras["tile"][0], nodes[k].extras["tile"][1], tris, error});
      out.triangles += tris;
    }
    out.bytes = assemble_glb(nodes, encoded, SharedMaterial{"Terrain", std::nullopt, std::move(base_color_png), 1.0},
                             generator);
    out.max_error = worst;
    out.position_step = step;
    return out;
  }
  throw std::runtime_error("terrain LOD" + std::to_string(level) +
                           ": Draco quantisation keeps breaking the error bound of " + std::to_string(error_bound) +
                           " m");
}

}  // namespace worldsmith::exporters
