#include "scatter/asset.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "mesh/seed.h"

namespace worldsmith::scatter {

double AssetMesh::radius() const {
  double r2 = 0.0;
  for (const auto& p : positions) r2 = std::max(r2, double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]);
  return std::sqrt(r2);
}

std::array<std::array<float, 3>, 2> AssetMesh::bounds() const {
  std::array<std::array<float, 3>, 2> b{{{0, 0, 0}, {0, 0, 0}}};
  if (positions.empty()) return b;
  b = {positions[0], positions[0]};
  for (const auto& p : positions)
    for (int a = 0; a < 3; ++a) b[0][a] = std::min(b[0][a], p[a]), b[1][a] = std::max(b[1][a], p[a]);
  return b;
}

namespace {

constexpr double kPi = std::numbers::pi;

constexpr auto mix = mesh::splitmix64_mix;

std::uint32_t add_vertex(AssetMesh& m, double x, double y, double z) {
  m.positions.push_back({float(x), float(y), float(z)});
  return std::uint32_t(m.positions.size() - 1);
}

// A closed n-sided prism (radius r, z0..z1) or, with r1 = 0, a cone; counter-clockwise from outside.
void add_frustum(AssetMesh& m, int n, double r0, double z0, double r1, double z1) {
  const auto base = std::uint32_t(m.positions.size());
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * kPi * k / n;
    add_vertex(m, r0 * std::cos(a), r0 * std::sin(a), z0);
  }
  const std::uint32_t bottom = add_vertex(m, 0, 0, z0);
  if (r1 > 0.0) {
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * kPi * k / n;
      add_vertex(m, r1 * std::cos(a), r1 * std::sin(a), z1);
    }
    const std::uint32_t top = add_vertex(m, 0, 0, z1);
    const auto up = base + std::uint32_t(n) + 1;
    for (std::uint32_t k = 0; k < std::uint32_t(n); ++k) {
      const std::uint32_t k1 = (k + 1) % std::uint32_t(n);
      m.triangles.push_back({base + k, base + k1, up + k1});
      m.triangles.push_back({base + k, up + k1, up + k});
      m.triangles.push_back({top, up + k, up + k1});
      m.triangles.push_back({bottom, base + k1, base + k});
    }
  } else {
    const std::uint32_t apex = add_vertex(m, 0, 0, z1);
    for (std::uint32_t k = 0; k < std::uint32_t(n); ++k) {
      const std::uint32_t k1 = (k + 1) % std::uint32_t(n);
      m.triangles.push_back({base + k, base + k1, apex});
      m.triangles.push_back({bottom, base + k1, base + k});
    }
  }
}

// An icosphere subdivided once (42 vertices, 80 triangles), each vertex pushed
// out by a hashed lump of up to `lump`, scaled by (sx, sy, sz) and lifted by dz.
AssetMesh lumpy_sphere(std::uint64_t seed, double lump, double sx, double sy, double sz, double dz) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<std::array<double, 3>> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                          {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::uint32_t, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
  auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
    const auto key = std::minmax(a, b);
    if (auto it = mid.find(key); it != mid.end()) return it->second;
    v.push_back({(v[a][0] + v[b][0]) / 2, (v[a][1] + v[b][1]) / 2, (v[a][2] + v[b][2]) / 2});
    return mid[key] = std::uint32_t(v.size() - 1);
  };
  std::vector<std::array<std::uint32_t, 3>> g;
  for (const auto& tri : f) {
    const auto ab = midpoint(tri[0], tri[1]), bc = midpoint(tri[1], tri[2]), ca = midpoint(tri[2], tri[0]);
    g.insert(g.end(), {{tri[0], ab, ca}, {tri[1], bc, ab}, {tri[2], ca, bc}, {ab, bc, ca}});
  }
  AssetMesh m;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const double len = std::sqrt(v[k][0] * v[k][0] + v[k][1] * v[k][1] + v[k][2] * v[k][2]);
    const double r = 1.0 + lump * (double(mix(seed * 131 + k) >> 11) / double(1ull << 53) * 2.0 - 1.0);
    add_vertex(m, sx * r * v[k][0] / len, sy * r * v[k][1] / len, sz * r * v[k][2] / len + dz);
  }
  m.triangles = g;  // counter-clockwise seen from outside
  return m;
}

Asset make_tree() {
  Asset a;
  a.name = "builtin:tree";
  add_frustum(a.collision, 6, 0.25, -0.5, 0.18, 2.3);  // the trunk, sunk half a metre
  a.render = a.collision;
  add_frustum(a.render, 8, 2.2, 2.4, 0.0, 8.5);  // the crown, clear of the trunk: no self-intersection
  a.color = {0.05f, 0.16f, 0.04f};
  return a;
}

Asset make_grass() {
  Asset a;
  a.name = "builtin:grass";
  for (int k = 0; k < 3; ++k) {  // three blades fanning out from the centre, leaning outwards; none crosses another
    const double ang = 2.0 * kPi * k / 3.0, c = std::cos(ang), s = std::sin(ang);
    const auto b = std::uint32_t(a.render.positions.size());
    add_vertex(a.render, 0.04 * c, 0.04 * s, -0.05);
    add_vertex(a.render, 0.22 * c, 0.22 * s, -0.05);
    add_vertex(a.render, 0.36 * c, 0.36 * s, 0.55);
    add_vertex(a.render, 0.16 * c, 0.16 * s, 0.6);
    a.render.triangles.push_back({b, b + 1, b + 2});
    a.render.triangles.push_back({b, b + 2, b + 3});
  }
  a.collision = a.render;
  a.color = {0.12f, 0.3f, 0.05f};
  return a;
}

}  // namespace

std::optional<Asset> builtin_asset(std::string_view name) {
  if (name == "tree") return make_tree();
  if (name == "grass") return make_grass();
  Asset a;
  if (name == "rock") {
    a.render = lumpy_sphere(1, 0.22, 1.0, 0.8, 0.6, 0.1);
    a.color = {0.25f, 0.24f, 0.22f};
  } else if (name == "bush") {
    a.render = lumpy_sphere(2, 0.15, 0.8, 0.8, 0.6, 0.35);
    a.color = {0.09f, 0.22f, 0.05f};
  } else {
    return std::nullopt;
  }
  a.name = "builtin:" + std::string(name);
  a.collision = a.render;
  return a;
}

const std::vector<std::string>& builtin_asset_names() {
  static const std::vector<std::string> names = {"tree", "rock", "bush", "grass"};
  return names;
}

}  // namespace worldsmith::scatter
