// A generated asset library for benchmarking `worldsmith qa`: N GLB files
// (default 1000) of about T triangles in all (default 14 M), the same bytes for
// the same arguments. The mix: closed props (boxes with split normals, UV
// spheres, tori, capped cylinders), rocks (noisy spheres, smooth or faceted),
// open foliage cards and terrain grids, multi-primitive kits and LOD chains;
// a quarter Draco-compressed; sizes log-uniform from 100 triangles to what
// makes the total; about 3 % with one known defect (a flipped triangle, an
// unused NaN vertex, a hole, a triangle through the surface).
//
//   worldsmith_qa_corpus OUT_DIR [--files N] [--triangles T] [--seed S]
//
// Writes OUT_DIR/<category>/<index>_<shape>.glb and OUT_DIR/corpus.json (the
// counts, and every defect with its file), and prints that summary.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <numbers>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "exporters/files.h"
#include "exporters/gltf.h"

using namespace worldsmith;
namespace fs = std::filesystem;
using nlohmann::json;
using V3 = std::array<double, 3>;
constexpr double kPi = std::numbers::pi;

namespace {

// splitmix64: the same stream on every platform (std's distributions are not).
struct Rng {
  std::uint64_t s;
  explicit Rng(std::uint64_t seed) : s(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
  double range(double a, double b) { return a + (b - a) * uniform(); }
  std::size_t below(std::size_t n) { return std::size_t(next() % n); }
  bool chance(double p) { return uniform() < p; }
};

std::uint64_t mix(std::uint64_t a, std::uint64_t b) { return Rng(a * 0x9e3779b97f4a7c15ull ^ b).next(); }

V3 add(V3 a, V3 b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
V3 sub(V3 a, V3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 mul(V3 a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
V3 cross(V3 a, V3 b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(V3 a, V3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 unit(V3 a) {
  const double l = std::sqrt(dot(a, a));
  return l > 0 ? mul(a, 1.0 / l) : V3{0, 1, 0};
}

// Value noise on the integer lattice, trilinear with a smooth step, and its fBm.
double lattice(std::uint64_t seed, long long x, long long y, long long z) {
  return double(mix(mix(mix(seed, std::uint64_t(x)), std::uint64_t(y)), std::uint64_t(z)) >> 11) * 0x1.0p-52 - 1.0;
}
double value_noise(std::uint64_t seed, V3 p) {
  const long long x = (long long)std::floor(p[0]), y = (long long)std::floor(p[1]), z = (long long)std::floor(p[2]);
  auto fade = [](double t) { return t * t * (3 - 2 * t); };
  const double fx = fade(p[0] - double(x)), fy = fade(p[1] - double(y)), fz = fade(p[2] - double(z));
  double c[2][2];
  for (int j = 0; j < 2; ++j)
    for (int k = 0; k < 2; ++k)
      c[j][k] =
          lattice(seed, x, y + j, z + k) + fx * (lattice(seed, x + 1, y + j, z + k) - lattice(seed, x, y + j, z + k));
  const double a = c[0][0] + fy * (c[1][0] - c[0][0]), b = c[0][1] + fy * (c[1][1] - c[0][1]);
  return a + fz * (b - a);
}
double fbm(std::uint64_t seed, V3 p, int octaves) {
  double sum = 0, amp = 0.5;
  for (int o = 0; o < octaves; ++o, amp *= 0.5, p = mul(p, 2.03)) sum += amp * value_noise(seed + std::uint64_t(o), p);
  return sum;
}

using exporters::Primitive;

std::uint32_t vertex(Primitive& p, V3 pos, V3 n, double u, double v) {
  p.positions.insert(p.positions.end(), {float(pos[0]), float(pos[1]), float(pos[2])});
  p.normals.insert(p.normals.end(), {float(n[0]), float(n[1]), float(n[2])});
  p.texcoords.insert(p.texcoords.end(), {float(u), float(v)});
  return std::uint32_t(p.vertex_count() - 1);
}
V3 position(const Primitive& p, std::uint32_t v) {
  return {p.positions[3 * v], p.positions[3 * v + 1], p.positions[3 * v + 2]};
}
std::size_t triangles(const Primitive& p) { return p.indices.size() / 3; }

// A (nu + 1) x (nv + 1) grid of vertices over the parameter square; columns u = 1
// (wrap_u) and rows v = 1 (wrap_v) repeat u = 0 / v = 0's positions with their
// own UVs (a UV seam), rows v = 0 / v = 1 collapse to one position (poles) with
// a fan of triangles there. Triangles face along `outward`.
struct Surface {
  int nu = 8, nv = 8;
  bool wrap_u = false, wrap_v = false, pole0 = false, pole1 = false;
  std::function<V3(double, double)> at;       // position
  std::function<V3(double, double)> outward;  // normal
};
void add_surface(Primitive& p, const Surface& s) {
  std::vector<std::uint32_t> ids(std::size_t(s.nu + 1) * std::size_t(s.nv + 1));
  for (int j = 0; j <= s.nv; ++j)
    for (int i = 0; i <= s.nu; ++i) {
      const bool pole = (j == 0 && s.pole0) || (j == s.nv && s.pole1);
      if (pole && i == s.nu) continue;  // a pole has one vertex per fan triangle: none is left unused
      double u = double(s.wrap_u ? i % s.nu : i) / s.nu, v = double(s.wrap_v ? j % s.nv : j) / s.nv;
      if (pole) u = 0;  // one position at a pole
      ids[std::size_t(j * (s.nu + 1) + i)] =
          vertex(p, s.at(u, v), s.outward(u, v), (double(i) + (pole ? 0.5 : 0.0)) / s.nu, double(j) / s.nv);
    }
  auto at = [&](int i, int j) { return ids[std::size_t(j * (s.nu + 1) + i)]; };
  // Which way round: decided once on a quad in the middle, from the intended normal.
  const int mi = s.nu / 2, mj = s.nv / 2;
  const V3 a = position(p, at(mi, mj)), b = position(p, at(mi + 1, mj)), c = position(p, at(mi, mj + 1));
  const bool flip = dot(cross(sub(b, a), sub(c, a)), s.outward((mi + 0.5) / s.nu, (mj + 0.5) / s.nv)) < 0;
  auto tri = [&](std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    if (flip) std::swap(y, z);
    p.indices.insert(p.indices.end(), {x, y, z});
  };
  for (int j = 0; j < s.nv; ++j)
    for (int i = 0; i < s.nu; ++i) {
      const bool last = j == s.nv - 1 && s.pole1;  // (i + 1, j + 1) is the pole, vertex (i, j + 1) of it
      if (!(j == 0 && s.pole0)) tri(at(i, j), at(i + 1, j), at(last ? i : i + 1, j + 1));
      if (!last) tri(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
}

// Area-weighted vertex normals over every vertex at the same position (seams included).
void smooth_normals(Primitive& p) {
  struct Key {
    std::array<std::uint32_t, 3> bits;
    bool operator==(const Key&) const = default;
  };
  struct Hash {
    std::size_t operator()(const Key& k) const { return std::size_t(mix(mix(k.bits[0], k.bits[1]), k.bits[2])); }
  };
  std::unordered_map<Key, std::uint32_t, Hash> slot;
  std::vector<std::uint32_t> of(p.vertex_count());
  for (std::uint32_t v = 0; v < p.vertex_count(); ++v) {
    Key k;
    std::memcpy(k.bits.data(), &p.positions[3 * v], 12);
    of[v] = slot.emplace(k, std::uint32_t(slot.size())).first->second;
  }
  std::vector<V3> sum(slot.size(), V3{});
  for (std::size_t t = 0; t < triangles(p); ++t) {
    const auto* ix = &p.indices[3 * t];
    const V3 n = cross(sub(position(p, ix[1]), position(p, ix[0])), sub(position(p, ix[2]), position(p, ix[0])));
    for (int k = 0; k < 3; ++k) sum[of[ix[k]]] = add(sum[of[ix[k]]], n);
  }
  for (std::uint32_t v = 0; v < p.vertex_count(); ++v) {
    const V3 n = unit(sum[of[v]]);
    for (int k = 0; k < 3; ++k) p.normals[3 * v + std::size_t(k)] = float(n[std::size_t(k)]);
  }
}

// Flat shading: three vertices of its own and the face normal for each triangle.
Primitive faceted(const Primitive& in) {
  Primitive p;
  for (std::size_t t = 0; t < triangles(in); ++t) {
    const auto* ix = &in.indices[3 * t];
    const V3 n =
        unit(cross(sub(position(in, ix[1]), position(in, ix[0])), sub(position(in, ix[2]), position(in, ix[0]))));
    for (int k = 0; k < 3; ++k)
      p.indices.push_back(vertex(p, position(in, ix[k]), n, in.texcoords[2 * ix[k]], in.texcoords[2 * ix[k] + 1]));
  }
  return p;
}

// The smallest resolution n >= 1 with count(n) >= target.
int resolution(std::size_t target, const std::function<std::size_t(int)>& count) {
  int n = 1;
  while (count(n) < target) ++n;
  return n;
}

// ---- shapes: each about `target` triangles or a little more.

Primitive uv_sphere(std::size_t target, double r) {
  const int nu = 2 * resolution(target, [](int k) { return std::size_t(2 * (2 * k) * (std::max(3, k) - 1)); });
  Surface s;
  s.nu = nu, s.nv = std::max(3, nu / 2), s.wrap_u = true, s.pole0 = s.pole1 = true;
  s.outward = [](double u, double v) {
    const double th = v * kPi, ph = u * 2 * kPi;
    return V3{std::sin(th) * std::cos(ph), std::cos(th), -std::sin(th) * std::sin(ph)};
  };
  s.at = [&](double u, double v) { return mul(s.outward(u, v), r); };
  Primitive p;
  add_surface(p, s);
  return p;
}

Primitive rock(std::size_t target, double r, std::uint64_t seed, bool flat) {
  const int nu = 2 * resolution(target, [](int k) { return std::size_t(2 * (2 * k) * (std::max(3, k) - 1)); });
  const double freq = 1.5, amount = 0.35;  // radius within r * (1 +- amount / 2): star-shaped, never folds
  Surface s;
  s.nu = nu, s.nv = std::max(3, nu / 2), s.wrap_u = true, s.pole0 = s.pole1 = true;
  auto dir = [](double u, double v) {
    const double th = v * kPi, ph = u * 2 * kPi;
    return V3{std::sin(th) * std::cos(ph), std::cos(th), -std::sin(th) * std::sin(ph)};
  };
  s.outward = dir;
  s.at = [&](double u, double v) {
    const V3 d = dir(u, v);
    const V3 squash{1.0, 0.7, 0.9};
    const double k = 1.0 + amount * fbm(seed, mul(d, freq), 5);
    return V3{d[0] * r * k * squash[0], d[1] * r * k * squash[1], d[2] * r * k * squash[2]};
  };
  Primitive p;
  add_surface(p, s);
  if (flat) return faceted(p);
  smooth_normals(p);
  return p;
}

Primitive torus(std::size_t target, double R, double r) {
  const int nv = resolution(target, [](int k) { return std::size_t(2 * (2 * std::max(3, k)) * std::max(3, k)); });
  Surface s;
  s.nu = 2 * std::max(3, nv), s.nv = std::max(3, nv), s.wrap_u = s.wrap_v = true;
  s.outward = [](double u, double v) {
    const double a = u * 2 * kPi, b = v * 2 * kPi;
    return V3{std::cos(b) * std::cos(a), std::sin(b), -std::cos(b) * std::sin(a)};
  };
  s.at = [&, R, r](double u, double v) {
    const double a = u * 2 * kPi;
    return add(V3{R * std::cos(a), 0, -R * std::sin(a)}, mul(s.outward(u, v), r));
  };
  Primitive p;
  add_surface(p, s);
  return p;
}

// Six n x n faces, each with its own vertices and flat normal (a normal seam on every edge).
Primitive box(std::size_t target, V3 half) {
  const int n = resolution(target, [](int k) { return std::size_t(12 * k * k); });
  Primitive p;
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {-1.0, 1.0}) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      Surface s;
      s.nu = s.nv = n;
      s.outward = [=](double, double) {
        V3 o{};
        o[std::size_t(axis)] = side;
        return o;
      };
      s.at = [=](double u, double v) {
        V3 q;
        q[std::size_t(axis)] = side * half[std::size_t(axis)];
        q[std::size_t(a)] = (2 * u - 1) * half[std::size_t(a)];
        q[std::size_t(b)] = (2 * v - 1) * half[std::size_t(b)];
        return q;
      };
      add_surface(p, s);
    }
  return p;
}

// A barrel: a side of nu x nv quads with a bulge, and two flat caps (fans) with their own normals.
Primitive cylinder(std::size_t target, double r, double h) {
  const int nu = 4 * resolution(target, [](int k) { return std::size_t(2 * (4 * k) * k + 2 * (4 * k)); });
  const int nv = std::max(1, nu / 4);
  auto radius = [=](double v) { return r * (1.0 + 0.08 * std::sin(v * kPi)); };
  Surface side;
  side.nu = nu, side.nv = nv, side.wrap_u = true;
  side.outward = [](double u, double) { return V3{std::cos(u * 2 * kPi), 0, -std::sin(u * 2 * kPi)}; };
  side.at = [&](double u, double v) {
    const double a = u * 2 * kPi;
    return V3{radius(v) * std::cos(a), (v - 0.5) * h, -radius(v) * std::sin(a)};
  };
  Primitive p;
  add_surface(p, side);
  for (double end : {-1.0, 1.0}) {
    const V3 n{0, end, 0};
    const auto centre = vertex(p, {0, end * h / 2, 0}, n, 0.5, 0.5);
    const auto first = std::uint32_t(p.vertex_count());
    for (int i = 0; i < nu; ++i) {
      const double a = 2 * kPi * i / nu;
      vertex(p, {r * std::cos(a), end * h / 2, -r * std::sin(a)}, n, 0.5 + 0.5 * std::cos(a), 0.5 + 0.5 * std::sin(a));
    }
    for (int i = 0; i < nu; ++i) {
      std::uint32_t b = first + std::uint32_t(i), c = first + std::uint32_t((i + 1) % nu);
      if (end < 0) std::swap(b, c);  // counter-clockwise seen from outside
      p.indices.insert(p.indices.end(), {centre, b, c});
    }
  }
  return p;
}

// A heightfield tile: n x n cells over `size` metres, fBm relief, one boundary loop.
Primitive terrain(std::size_t target, double size, double relief, std::uint64_t seed) {
  const int n = resolution(target, [](int k) { return std::size_t(2 * k * k); });
  Surface s;
  s.nu = s.nv = n;
  s.outward = [](double, double) { return V3{0, 1, 0}; };
  s.at = [=](double u, double v) {
    const double x = u * size, z = v * size;
    return V3{x, relief * fbm(seed, {x / 200.0, z / 200.0, 0.5}, 7), z};
  };
  Primitive p;
  add_surface(p, s);
  smooth_normals(p);
  return p;
}

// Foliage: leaf cards around a stem (an open tube), each card in a height band
// of its own so that none cross. Double-sided; open (a boundary per card).
Primitive foliage(std::size_t target, double height, std::uint64_t seed) {
  Rng rng(seed);
  const int cards = 4 + int(rng.below(21));
  const std::size_t per = std::max<std::size_t>(8, target / std::size_t(cards + 1));
  const int b = resolution(per, [](int k) { return std::size_t(2 * (2 * k) * k); });
  Primitive p;
  const double stem = 0.02 * height;
  Surface tube;
  tube.nu = std::max(6, b), tube.nv = std::max(1, b), tube.wrap_u = true;
  tube.outward = [](double u, double) { return V3{std::cos(u * 2 * kPi), 0, -std::sin(u * 2 * kPi)}; };
  tube.at = [&](double u, double v) {
    return V3{stem * std::cos(u * 2 * kPi), v * height, -stem * std::sin(u * 2 * kPi)};
  };
  add_surface(p, tube);
  const double band = height / cards;
  for (int k = 0; k < cards; ++k) {
    const double angle = k * 2.399963 + rng.range(-0.3, 0.3), length = height * rng.range(0.25, 0.5),
                 width = band * rng.range(1.0, 3.0);
    const double y0 = k * band + 0.05 * band, rise = 0.5 * band, droop = 0.3 * band;
    const V3 along{std::cos(angle), 0, -std::sin(angle)}, across{std::sin(angle), 0, std::cos(angle)};
    Surface card;
    card.nu = 2 * b, card.nv = b;
    card.outward = [](double, double) { return V3{0, 1, 0}; };
    card.at = [=](double u, double v) {  // u along the leaf, v across; a fold along the middle
      const double t = v - 0.5;
      const double y = y0 + rise * u - droop * u * u + 0.1 * band * std::fabs(t) * 2;
      return add(add(mul(along, 2 * stem + u * length), mul(across, t * width * (1 - 0.6 * u))), V3{0, y, 0});
    };
    add_surface(p, card);
  }
  smooth_normals(p);
  return p;
}

// ---- defects

enum class Defect { none, flipped, nan, hole, crossing };
const char* defect_name(Defect d) {
  switch (d) {
    case Defect::flipped:
      return "flipped_triangle";
    case Defect::nan:
      return "nan_position";
    case Defect::hole:
      return "hole";
    case Defect::crossing:
      return "crossing_triangle";
    default:
      return "none";
  }
}

void apply(Defect d, Primitive& p) {
  const std::size_t t = triangles(p) / 2 + 1;  // in the middle, away from a pole
  auto* ix = &p.indices[3 * t];
  switch (d) {
    case Defect::flipped:
      std::swap(ix[1], ix[2]);
      break;
    case Defect::nan:
      vertex(p, {std::nan(""), 0, 0}, {0, 1, 0}, 0, 0);
      break;  // an extra, unused vertex
    case Defect::hole:
      p.indices.erase(p.indices.begin() + std::ptrdiff_t(3 * t), p.indices.begin() + std::ptrdiff_t(3 * t + 3));
      break;
    case Defect::crossing: {  // a triangle of its own standing through the surface at triangle t
      const V3 a = position(p, ix[0]), b = position(p, ix[1]), c = position(p, ix[2]);
      const V3 centre = mul(add(add(a, b), c), 1.0 / 3), n = unit(cross(sub(b, a), sub(c, a))), e = sub(b, a);
      const double size = 3 * std::sqrt(dot(e, e));
      const V3 side = mul(unit(e), size);
      const V3 q0 = add(centre, mul(n, size)), q1 = add(sub(centre, mul(n, size)), side),
               q2 = sub(sub(centre, mul(n, size)), side);
      const V3 qn = unit(cross(sub(q1, q0), sub(q2, q0)));
      const auto v0 = vertex(p, q0, qn, 0, 0), v1 = vertex(p, q1, qn, 1, 0), v2 = vertex(p, q2, qn, 0, 1);
      p.indices.insert(p.indices.end(), {v0, v1, v2});
      break;
    }
    default:
      break;
  }
}

// ---- files

struct FileSpec {
  std::string category, shape;
  std::size_t target = 0;
  bool draco = false;
  Defect defect = Defect::none;
};

struct Made {
  std::string path;  // relative, '/'-separated
  std::size_t triangles = 0, vertices = 0, primitives = 0, bytes = 0;
  bool draco = false;
};

exporters::Node node(std::string name, Primitive mesh, V3 at = {}) {
  exporters::Node n;
  n.name = std::move(name);
  n.translation = at;
  n.mesh = std::move(mesh);
  return n;
}

// A Draco grid of a power of two at about 1 / 65536 of the mesh's extent, from its low corner.
exporters::DracoSettings draco_for(const Primitive& p) {
  V3 lo{1e30, 1e30, 1e30}, hi{-1e30, -1e30, -1e30};
  for (std::size_t v = 0; v < p.vertex_count(); ++v)
    for (std::size_t k = 0; k < 3; ++k)
      lo[k] = std::min(lo[k], double(p.positions[3 * v + k])), hi[k] = std::max(hi[k], double(p.positions[3 * v + k]));
  exporters::DracoSettings s;
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-3});
  s.position_step = std::exp2(std::floor(std::log2(extent / 65536.0)));
  s.position_origin = lo;
  return s;
}

Primitive prop(const std::string& shape, std::size_t target, Rng& rng) {
  if (shape == "box") return box(target, {rng.range(0.2, 1.5), rng.range(0.2, 1.5), rng.range(0.2, 1.5)});
  if (shape == "sphere") return uv_sphere(target, rng.range(0.1, 2.0));
  if (shape == "torus") {
    const double R = rng.range(0.3, 1.5);
    return torus(target, R, R * rng.range(0.1, 0.4));
  }
  return cylinder(target, rng.range(0.2, 0.6), rng.range(0.5, 1.5));
}

Made make_file(const fs::path& out, std::size_t index, const FileSpec& f, std::uint64_t seed) {
  Rng rng(mix(seed, index));
  std::vector<exporters::Node> nodes;
  if (f.category == "props") {
    nodes.push_back(node(f.shape, prop(f.shape, f.target, rng)));
  } else if (f.category == "rocks") {
    nodes.push_back(node(f.shape, rock(f.target, rng.range(0.3, 3.0), rng.next(), f.shape == "rock_faceted")));
  } else if (f.category == "foliage") {
    auto n = node(f.shape, foliage(f.target, rng.range(0.4, 4.0), rng.next()));
    n.double_sided = true;
    nodes.push_back(std::move(n));
  } else if (f.category == "terrain") {
    const double size = rng.range(64, 512);
    nodes.push_back(
        node(f.shape, terrain(f.target, size, size * rng.range(0.1, 0.5), rng.next()), {-size / 2, 0, -size / 2}));
  } else if (f.category == "lods") {  // one rock at three levels of detail, in the same place
    const double r = rng.range(0.3, 3.0);
    const std::uint64_t s = rng.next();
    const double share[3] = {4.0 / 7, 2.0 / 7, 1.0 / 7};
    for (int l = 0; l < 3; ++l)
      nodes.push_back(node("rock_LOD" + std::to_string(l),
                           rock(std::max<std::size_t>(50, std::size_t(double(f.target) * share[l])), r, s, false)));
  } else {  // kits: three to eight props side by side, sharing the budget
    const int count = 3 + int(rng.below(6));
    const char* shapes[] = {"box", "sphere", "torus", "cylinder"};
    for (int k = 0; k < count; ++k) {
      const std::string shape = shapes[rng.below(4)];
      nodes.push_back(node(shape + "_" + std::to_string(k),
                           prop(shape, std::max<std::size_t>(12, f.target / std::size_t(count)), rng),
                           {4.0 * k, 0, 0}));
    }
  }
  if (f.defect != Defect::none) apply(f.defect, nodes[0].mesh);

  Made m;
  std::vector<exporters::EncodedPrimitive> encoded;
  for (auto& n : nodes) {
    if (f.draco) n.draco = draco_for(n.mesh);
    encoded.push_back(exporters::encode_primitive(n.mesh, n.draco));
    m.triangles += triangles(n.mesh), m.vertices += n.mesh.vertex_count(), ++m.primitives;
  }
  m.draco = f.draco;
  char name[64];
  std::snprintf(name, sizeof name, "%05zu_%s.glb", index, f.shape.c_str());
  m.path = f.category + "/" + name;
  const std::string bytes = exporters::assemble_glb(nodes, encoded, "asset", "worldsmith_qa_corpus");
  m.bytes = bytes.size();
  fs::create_directories(out / f.category);
  exporters::write_file_atomic((out / m.path).string(), bytes);
  return m;
}

// N sizes, log-uniform from lo to a top chosen so that they sum to about `total`
// (the quantiles of that distribution, so the sum does not depend on luck), shuffled.
std::vector<std::size_t> sizes(std::size_t n, std::size_t total, Rng& rng) {
  const double mean = double(total) / double(n), lo = std::min(100.0, mean);
  auto sum = [&](double hi) {
    double s = 0;
    for (std::size_t i = 0; i < n; ++i) s += lo * std::pow(hi / lo, (double(i) + 0.5) / double(n));
    return s;
  };
  double a = lo, b = lo;
  while (sum(b) < double(total)) b *= 2;
  for (int it = 0; it < 100; ++it) (sum(0.5 * (a + b)) < double(total) ? a : b) = 0.5 * (a + b);
  std::vector<std::size_t> out(n);
  for (std::size_t i = 0; i < n; ++i)
    out[i] = std::size_t(std::llround(lo * std::pow(b / lo, (double(i) + 0.5) / double(n))));
  for (std::size_t i = n; i > 1; --i) std::swap(out[i - 1], out[rng.below(i)]);
  return out;
}

int usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s OUT_DIR [--files N] [--triangles T] [--seed S]\n", argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_dir;
  std::size_t files = 1000, total = 14'000'000;
  std::uint64_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::uint64_t {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return std::stoull(argv[++i]);
    };
    try {
      if (a == "--files")
        files = value();
      else if (a == "--triangles")
        total = value();
      else if (a == "--seed")
        seed = value();
      else if (!a.empty() && a[0] != '-' && out_dir.empty())
        out_dir = a;
      else
        return usage(argv[0]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", argv[0], e.what());
      return usage(argv[0]);
    }
  }
  if (out_dir.empty() || files == 0) return usage(argv[0]);

  // Every file's recipe first, from one stream: the corpus does not depend on the threads.
  Rng rng(seed);
  const auto target = sizes(files, total, rng);
  std::vector<FileSpec> specs(files);
  const Defect kinds[] = {Defect::flipped, Defect::nan, Defect::hole, Defect::crossing};
  std::size_t defects = 0;
  for (std::size_t i = 0; i < files; ++i) {
    auto& f = specs[i];
    f.target = target[i];
    const double c = rng.uniform();
    if (c < 0.30) {
      const char* shapes[] = {"box", "sphere", "torus", "cylinder"};
      f.category = "props", f.shape = shapes[rng.below(4)];
    } else if (c < 0.50) {
      f.category = "rocks", f.shape = rng.chance(0.3) ? "rock_faceted" : "rock";
    } else if (c < 0.70) {
      f.category = "foliage", f.shape = rng.chance(0.5) ? "bush" : "fern";
    } else if (c < 0.85) {
      f.category = "terrain", f.shape = "tile";
    } else if (c < 0.95) {
      f.category = "kits", f.shape = "kit";
    } else {
      f.category = "lods", f.shape = "rock_lods";
    }
    f.draco = rng.chance(f.category == "terrain" ? 0.5 : 0.2);
    if (rng.chance(0.03)) {
      f.defect = kinds[defects++ % 4], f.draco = false;  // plain, so the defect is exactly as made
      if (f.defect == Defect::hole && (f.category == "foliage" || f.category == "terrain"))
        f.category = "rocks", f.shape = "rock";  // a hole in a closed surface
    }
  }

  const fs::path out(out_dir);
  fs::create_directories(out);
  std::vector<Made> made(files);
  std::atomic<bool> failed{false};
  std::mutex error_mutex;
  std::string error;
  tbb::parallel_for(std::size_t(0), files, [&](std::size_t i) {
    try {
      made[i] = make_file(out, i, specs[i], seed);
    } catch (const std::exception& e) {
      std::lock_guard lock(error_mutex);
      failed = true;
      error = "file " + std::to_string(i) + " (" + specs[i].category + "/" + specs[i].shape + "): " + e.what();
    }
  });
  if (failed) {
    std::fprintf(stderr, "%s: %s\n", argv[0], error.c_str());
    return 1;
  }

  json summary = {{"seed", seed},
                  {"files", files},
                  {"triangles", 0},
                  {"vertices", 0},
                  {"primitives", 0},
                  {"bytes", 0},
                  {"draco_files", 0},
                  {"largest_file_triangles", 0},
                  {"smallest_file_triangles", std::size_t(-1)}};
  std::map<std::string, json> categories;
  json defect_list = json::array();
  std::size_t tris = 0, verts = 0, prims = 0, bytes = 0, draco = 0, largest = 0, smallest = std::size_t(-1);
  for (std::size_t i = 0; i < files; ++i) {
    const auto& m = made[i];
    tris += m.triangles, verts += m.vertices, prims += m.primitives, bytes += m.bytes, draco += m.draco;
    largest = std::max(largest, m.triangles), smallest = std::min(smallest, m.triangles);
    auto& c = categories[specs[i].category];
    if (c.is_null()) c = {{"files", 0}, {"triangles", 0}};
    c["files"] = c["files"].get<std::size_t>() + 1;
    c["triangles"] = c["triangles"].get<std::size_t>() + m.triangles;
    if (specs[i].defect != Defect::none)
      defect_list.push_back({{"file", m.path}, {"defect", defect_name(specs[i].defect)}});
  }
  summary["triangles"] = tris, summary["vertices"] = verts, summary["primitives"] = prims, summary["bytes"] = bytes;
  summary["draco_files"] = draco, summary["largest_file_triangles"] = largest,
  summary["smallest_file_triangles"] = smallest;
  summary["categories"] = categories;
  summary["defects"] = defect_list;
  const std::string text = summary.dump(1) + "\n";
  exporters::write_file_atomic((out / "corpus.json").string(), text);
  std::fwrite(text.data(), 1, text.size(), stdout);
  return 0;
}
