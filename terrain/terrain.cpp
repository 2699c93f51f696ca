// Terrain generation: layouts (Voronoi, tile grid, mask, climate), smooth
// partition-of-unity blending, the thesis's Gaussian mode, base heightmaps.
#include "terrain/terrain.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

namespace worldsmith::terrain {
namespace {

std::uint32_t seed_lo(std::int64_t s) { return std::uint32_t(std::uint64_t(s)); }
std::uint32_t seed_hi(std::int64_t s) { return std::uint32_t(std::uint64_t(s) >> 32); }
float unit(std::uint32_t h) { return float(h >> 8) * (1.0f / 16777216.0f); }  // [0, 1)

// Sum of `octaves` octaves of one basis; frequencies/amplitudes per octave, each
// octave with its own seed and lattice offset (so octaves never share lattice points).
void fbm(NoiseBasis basis, OctaveShape shape, std::int64_t seed, int octaves, double amplitude, double persistence,
         double frequency, double lacunarity, const std::vector<OctaveOverride>& overrides, const float* x,
         const float* y, std::size_t n, float* acc) {
  double amp = amplitude, freq = frequency;
  for (int k = 0; k < octaves; ++k) {
    Octave o;
    o.amplitude = float(amp);
    o.frequency = float(freq);
    for (const auto& ov : overrides)
      if (ov.octave == k) {
        if (ov.amplitude) o.amplitude = float(*ov.amplitude);
        if (ov.frequency) o.frequency = float(*ov.frequency);
      }
    o.seed = hash3(seed_lo(seed), seed_hi(seed), std::uint32_t(k));
    o.offset_x = 256.0f * unit(hash3(o.seed, 1u, 0x9e37u));
    o.offset_y = 256.0f * unit(hash3(o.seed, 2u, 0x9e37u));
    accumulate_octave(basis, shape, o, x, y, n, acc);
    amp *= persistence;
    freq *= lacunarity;
  }
}

// p += amplitude * (fbm_x(p), fbm_y(p)) with two decorrelated Perlin fields.
void warp(const Warp& w, std::size_t n, float* x, float* y) {
  std::vector<float> dx(n, 0.0f), dy(n, 0.0f);
  fbm(NoiseBasis::perlin, OctaveShape::plain, w.seed * 2 + 1, w.octaves, w.amplitude, w.persistence, w.frequency,
      w.lacunarity, {}, x, y, n, dx.data());
  fbm(NoiseBasis::perlin, OctaveShape::plain, w.seed * 2 + 2, w.octaves, w.amplitude, w.persistence, w.frequency,
      w.lacunarity, {}, x, y, n, dy.data());
  for (std::size_t k = 0; k < n; ++k) x[k] += dx[k], y[k] += dy[k];
}

// The largest displacement a warp can make (|noise| <= 1 per octave).
double warp_bound(const std::optional<Warp>& w) {
  if (!w) return 0.0;
  double a = 0.0, amp = w->amplitude;
  for (int k = 0; k < w->octaves; ++k, amp *= w->persistence) a += amp;
  return a * std::sqrt(2.0);
}

void evaluate_noise(const NoiseLayer& s, const float* x, const float* y, std::size_t n, float* out) {
  std::vector<float> px(x, x + n), py(y, y + n), acc(n, 0.0f);
  const float ox = float(s.offset[0]), oy = float(s.offset[1]);
  for (std::size_t k = 0; k < n; ++k) px[k] += ox, py[k] += oy;
  if (s.domain_warp) warp(*s.domain_warp, n, px.data(), py.data());
  fbm(s.basis, s.modifier, s.seed, s.octaves, s.amplitude, s.persistence, s.frequency, s.lacunarity, s.octave_overrides,
      px.data(), py.data(), n, acc.data());
  if (s.cutoff)
    for (auto& v : acc) v = std::max(v, float(*s.cutoff));
  if (s.inverted_cutoff)
    for (auto& v : acc) v = std::min(v, float(*s.inverted_cutoff));
  for (std::size_t k = 0; k < n; ++k) out[k] += acc[k];
}

double smoothstep01(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Voronoi sites (or climate points) with their biotopes. The weight of site k at a
// point q is raw_k / sum(raw), raw_k = prod_j S(signed distance of q to the
// bisector of k and j / width), S a smoothstep: a partition of unity that is
// smooth across every bisector and exactly one deep inside a cell.
struct SiteSet {
  std::vector<double> x, y;
  std::vector<int> biotope;
};

// The mask layout's weights: per biotope, at mask resolution, blurred once per world.
struct MaskWeights {
  int w = 0, h = 0;
  std::vector<std::vector<float>> per_biotope;
};

}  // namespace

void add_noise_layer(const NoiseLayer& layer, const float* x, const float* y, std::size_t n, float* out) {
  evaluate_noise(layer, x, y, n, out);
}

void evaluate_biotope(const Biotope& b, const float* x, const float* y, std::size_t n, float* out) {
  std::vector<float> acc(n, 0.0f);
  for (const auto& layer : b.noise) evaluate_noise(layer, x, y, n, acc.data());
  const float base = float(b.base_height), scale = float(b.height_scale);
  for (std::size_t k = 0; k < n; ++k) out[k] = base + scale * acc[k];
}

struct TerrainGenerator::Prepared {
  int nb = 0;
  double width = 0.0;  // blend width in layout units (metres, or climate units)
  bool hard = false;   // gaussian mode: one biotope per sample before the filter
  SiteSet sites;       // Voronoi kinds, or climate points
  MaskWeights mask;
  std::vector<double> pair_width;  // Voronoi kinds with a max_border_slope: nb x nb widths, `width` the largest
};

namespace {

// Per-biotope weights of one point from a set of candidate sites. Only sites within
// `width` of the nearest can have weight, and only sites within `width` of those can
// shape it (every other factor is exactly 0 or 1), so most samples touch one site.
// pair_width (nb x nb, or empty): the width across each border by the biotopes on its sides.
void site_weights(const SiteSet& s, const std::vector<int>& cand, const std::vector<double>& inv2, double qx, double qy,
                  double width, bool hard, std::vector<double>& d2, std::vector<double>& per_biotope,
                  const std::vector<double>& pair_width = {}) {
  const std::size_t c = cand.size();
  std::size_t nearest = 0;
  for (std::size_t a = 0; a < c; ++a) {
    const double dx = qx - s.x[std::size_t(cand[a])], dy = qy - s.y[std::size_t(cand[a])];
    d2[a] = dx * dx + dy * dy;
    if (d2[a] < d2[nearest]) nearest = a;
  }
  const int nearest_biotope = s.biotope[std::size_t(cand[nearest])];
  if (hard || width <= 0.0 || c == 1) {
    per_biotope[std::size_t(nearest_biotope)] = 1.0;
    return;
  }
  // Generous margins: a factor the exact formula would make < 1 is never skipped.
  const double reach = std::sqrt(d2[nearest]) + width * (1.0 + 1e-6) + 1e-6;
  const double reach2 = reach * reach;
  bool one_biotope = true;
  for (std::size_t a = 0; a < c; ++a)
    if (d2[a] < reach2 && s.biotope[std::size_t(cand[a])] != nearest_biotope) one_biotope = false;
  if (one_biotope) {  // what the general path computes too: sum / sum == 1 exactly
    per_biotope[std::size_t(nearest_biotope)] = 1.0;
    return;
  }
  double total = 0.0;
  for (std::size_t a = 0; a < c; ++a) {
    if (d2[a] >= reach2) continue;  // raw is exactly 0
    double raw = 1.0;
    for (std::size_t b = 0; b < c && raw > 0.0; ++b) {
      if (a == b) continue;
      const double dist = (d2[b] - d2[a]) * inv2[a * c + b];  // > 0 on a's side of the bisector
      const double wab = pair_width.empty()
                             ? width
                             : pair_width[std::size_t(s.biotope[std::size_t(cand[a])]) * per_biotope.size() +
                                          std::size_t(s.biotope[std::size_t(cand[b])])];
      if (dist >= 0.5 * wab) continue;
      raw *= smoothstep01(dist / wab + 0.5);
    }
    if (raw > 0.0) per_biotope[std::size_t(s.biotope[std::size_t(cand[a])])] += raw, total += raw;
  }
  for (double& w : per_biotope) w /= total;
}

// Box blur of radius r along rows then columns (clamped edges), in place.
void box_blur(std::vector<float>& v, int w, int h, int r) {
  if (r <= 0) return;
  std::vector<float> tmp(v.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int k = -r; k <= r; ++k) s += v[std::size_t(y) * std::size_t(w) + std::size_t(std::clamp(x + k, 0, w - 1))];
      tmp[std::size_t(y) * std::size_t(w) + std::size_t(x)] = float(s / (2 * r + 1));
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int k = -r; k <= r; ++k)
        s += tmp[std::size_t(std::clamp(y + k, 0, h - 1)) * std::size_t(w) + std::size_t(x)];
      v[std::size_t(y) * std::size_t(w) + std::size_t(x)] = float(s / (2 * r + 1));
    }
}

// Largest-remainder rounding of weights (summing to 1) to 8-bit values summing to 255.
void quantise(const float* w, int n, std::uint8_t* q) {
  for (int b = 0; b < n; ++b)
    if (w[b] == 1.0f) {  // the common case: one biotope
      for (int o = 0; o < n; ++o) q[o] = o == b ? 255 : 0;
      return;
    }
  int sum = 0;
  double frac[64];
  for (int b = 0; b < n; ++b) {
    const double s = std::clamp(double(w[b]), 0.0, 1.0) * 255.0;
    q[b] = std::uint8_t(std::floor(s));
    frac[b] = s - q[b];
    sum += q[b];
  }
  while (sum < 255) {
    int best = -1;
    for (int b = 0; b < n; ++b)
      if (q[b] < 255 && (best < 0 || frac[b] > frac[best])) best = b;
    ++q[best];
    frac[best] = -1.0;
    ++sum;
  }
  while (sum > 255) {
    int best = -1;
    for (int b = 0; b < n; ++b)
      if (q[b] > 0 && (best < 0 || frac[b] < frac[best])) best = b;
    --q[best];
    frac[best] = 2.0;
    --sum;
  }
}

// The world's sample grid, as a Heightfield of it places samples, without
// the heights: tiles of a window of the world take positions from it.
struct WorldGrid {
  int w = 0, h = 0;
  double step = 1.0, ox = 0.0, oy = 0.0;
  int width() const { return w; }
  int height() const { return h; }
  double spacing() const { return step; }
  double origin_x() const { return ox; }
  double origin_y() const { return oy; }
  double x_of(int i) const { return ox + double(i) * step; }  // as mesh::Heightfield::x_of
  double y_of(int j) const { return oy + double(j) * step; }
};

// Nested lerps, not mesh::bilinear's weighted sum: the two round differently,
// and the heights keep their bits.
float sample_base(const BaseHeightmap& b, const WorldGrid& hf, int i, int j) {
  const mesh::Image16& r = b.raster;
  const double u = hf.width() > 1 ? double(i) * (r.width - 1) / (hf.width() - 1) : 0.0;
  const double v = hf.height() > 1 ? double(mesh::grid_row(j, hf.height())) * (r.height - 1) / (hf.height() - 1) : 0.0;
  const int u0 = std::min(int(u), r.width - 2 < 0 ? 0 : r.width - 2),
            v0 = std::min(int(v), r.height - 2 < 0 ? 0 : r.height - 2);
  const int u1 = std::min(u0 + 1, r.width - 1), v1 = std::min(v0 + 1, r.height - 1);
  const double fu = u - u0, fv = v - v0;
  const double a = r.at(u0, v0) + fu * (r.at(u1, v0) - r.at(u0, v0));
  const double c = r.at(u0, v1) + fu * (r.at(u1, v1) - r.at(u0, v1));
  const double value = a + fv * (c - a);
  return float(b.range_m[0] + value / 65535.0 * (b.range_m[1] - b.range_m[0]));
}

// One tile's samples, row-major: the rect and each sample's world position.
struct TileSamples {
  WorldGrid field;
  mesh::Rect rect;
  int tw = 0, th = 0;
  std::size_t n = 0;
  std::vector<float> x, y;
};

TileSamples tile_samples(const WorldGrid& hf, const mesh::Rect& rect) {
  TileSamples s{hf, rect, rect.width(), rect.height(), std::size_t(rect.width()) * std::size_t(rect.height()), {}, {}};
  s.x.resize(s.n);
  s.y.resize(s.n);
  for (int j = 0; j < s.th; ++j)
    for (int i = 0; i < s.tw; ++i) {
      s.x[std::size_t(j) * std::size_t(s.tw) + std::size_t(i)] = float(hf.x_of(rect.x0 + i));
      s.y[std::size_t(j) * std::size_t(s.tw) + std::size_t(i)] = float(hf.y_of(rect.y0 + j));
    }
  return s;
}

std::vector<float> base_heights(const BaseHeightmap& b, const TileSamples& s) {
  std::vector<float> base(s.n);
  for (std::size_t k = 0; k < s.n; ++k)
    base[k] = sample_base(b, s.field, s.rect.x0 + int(k % std::size_t(s.tw)), s.rect.y0 + int(k / std::size_t(s.tw)));
  return base;
}

// Per-biotope weights of a tile's samples, nb x n biotope-major, and the biotopes
// with weight somewhere in the tile (only those are evaluated).
struct TileWeights {
  TileWeights(std::size_t nb, std::size_t n) : n(n), w(nb * n, 0.0f), present(nb, 0) {}
  float& at(std::size_t b, std::size_t k) { return w[b * n + k]; }
  float at(std::size_t b, std::size_t k) const { return w[b * n + k]; }
  std::size_t n;
  std::vector<float> w;
  std::vector<char> present;
};

// 0.5 / |site u - site v| for each ordered pair of candidates: turns a difference
// of squared distances into the signed distance to their bisector.
std::vector<double> bisector_factors(const SiteSet& s, const std::vector<int>& cand, double min_distance) {
  const std::size_t c = cand.size();
  std::vector<double> inv2(c * c, 0.0);
  for (std::size_t u = 0; u < c; ++u)
    for (std::size_t v = 0; v < c; ++v)
      if (u != v)
        inv2[u * c + v] =
            0.5 / std::max(min_distance, std::hypot(s.x[std::size_t(cand[u])] - s.x[std::size_t(cand[v])],
                                                    s.y[std::size_t(cand[u])] - s.y[std::size_t(cand[v])]));
  return inv2;
}

// Mask layout: the blurred per-biotope masks, bilinear at each sample (nearest
// pixel in gaussian mode), normalised. Nested lerps, not mesh::bilinear: the two
// round differently, and the weights keep their bits.
void mask_weights(const MaskWeights& m, bool hard, const TileSamples& s, TileWeights& w) {
  const WorldGrid& hf = s.field;
  const std::size_t nb = w.present.size();
  const double ex = (hf.width() - 1) * hf.spacing(), ey = (hf.height() - 1) * hf.spacing();
  std::vector<double> per(nb);
  for (std::size_t k = 0; k < s.n; ++k) {
    const int i = s.rect.x0 + int(k % std::size_t(s.tw)), j = s.rect.y0 + int(k / std::size_t(s.tw));
    const double u = std::clamp((hf.x_of(i) - hf.origin_x()) / std::max(ex, 1e-9) * m.w - 0.5, 0.0, m.w - 1.0);
    const double v = std::clamp((hf.origin_y() + ey - hf.y_of(j)) / std::max(ey, 1e-9) * m.h - 0.5, 0.0, m.h - 1.0);
    const int u0 = int(u), v0 = int(v), u1 = std::min(u0 + 1, m.w - 1), v1 = std::min(v0 + 1, m.h - 1);
    const double fu = hard ? std::round(u - u0) : u - u0, fv = hard ? std::round(v - v0) : v - v0;
    double total = 0.0;
    for (std::size_t b = 0; b < nb; ++b) {
      const auto& g = m.per_biotope[b];
      auto at = [&](int x, int y) { return double(g[std::size_t(y) * std::size_t(m.w) + std::size_t(x)]); };
      const double a = at(u0, v0) + fu * (at(u1, v0) - at(u0, v0)), c = at(u0, v1) + fu * (at(u1, v1) - at(u0, v1));
      per[b] = std::max(0.0, a + fv * (c - a));
      total += per[b];
    }
    for (std::size_t b = 0; b < nb; ++b) w.at(b, k) = float(per[b] / total), w.present[b] |= per[b] > 0.0;
  }
}

// Climate layout: each sample's temperature (from altitude and latitude) and
// moisture are its point in climate space; the biotopes' climate points are the sites.
// `base` is the tile's base heights (the altitude then), empty without a base heightmap.
void climate_weights(const SiteSet& points, double width, bool hard, const ClimateModel& c, double origin_y,
                     const std::vector<float>& base, const TileSamples& s, TileWeights& w) {
  const std::size_t n = s.n, nb = w.present.size();
  std::vector<float> alt(n, 0.0f), moist(n, 0.0f);
  if (!base.empty())
    alt = base;
  else
    evaluate_noise(c.altitude, s.x.data(), s.y.data(), n, alt.data());
  evaluate_noise(c.moisture, s.x.data(), s.y.data(), n, moist.data());
  std::vector<int> cand(nb);
  std::iota(cand.begin(), cand.end(), 0);
  const std::vector<double> inv2 = bisector_factors(points, cand, 1e-12);
  std::vector<double> d2(nb), per(nb);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = c.sea_level_temperature_c - c.lapse_rate_c_per_km * std::max(0.0f, alt[k]) / 1000.0 -
                     c.latitude_gradient_c_per_km * (s.y[k] - origin_y) / 1000.0;
    const double m = std::clamp(0.5 + 0.5 * double(moist[k]), 0.0, 1.0);
    std::fill(per.begin(), per.end(), 0.0);
    site_weights(points, cand, inv2, t / c.temperature_span_c, m, width, hard, d2, per);
    for (std::size_t b = 0; b < nb; ++b) w.at(b, k) = float(per[b]), w.present[b] |= per[b] > 0.0;
  }
}

// The sites that can shape weights in the box [x0, x1] x [y0, y1], into cand:
// those within (nearest possible + 2 * width) of it. Returns the one biotope that
// can have weight there, or -1 if several can.
int block_candidates(const SiteSet& sites, double width, double x0, double x1, double y0, double y1,
                     std::vector<double>& mind, std::vector<int>& cand) {
  const std::size_t ns = sites.x.size();
  double nearest_max = 1e300;
  for (std::size_t s = 0; s < ns; ++s) {
    const double sx = sites.x[s], sy = sites.y[s];
    mind[s] = std::hypot(std::max({x0 - sx, 0.0, sx - x1}), std::max({y0 - sy, 0.0, sy - y1}));
    nearest_max = std::min(nearest_max, std::hypot(std::max(std::fabs(sx - x0), std::fabs(sx - x1)),
                                                   std::max(std::fabs(sy - y0), std::fabs(sy - y1))));
  }
  cand.clear();
  int only = -2;
  for (std::size_t s = 0; s < ns; ++s) {
    if (mind[s] <= nearest_max + 2.0 * width + 1e-6) cand.push_back(int(s));
    if (mind[s] <= nearest_max + width + 1e-6) only = (only == -2 || only == sites.biotope[s]) ? sites.biotope[s] : -1;
  }
  return only;
}

// Voronoi kinds (random, manual, tile grid), in blocks of 32 x 32 samples. Sites
// that can have weight in a block, and sites that can shape those weights, are
// within (nearest possible + 2 * width) of it, widened by the warp; most blocks
// have one biotope only.
void voronoi_weights(const SiteSet& sites, double blend_width, const std::vector<double>& pair_width, bool hard,
                     const std::optional<Warp>& border_warp, const TileSamples& s, TileWeights& w) {
  const WorldGrid& hf = s.field;
  const std::size_t nb = w.present.size();
  const double R = warp_bound(border_warp), width = hard ? 0.0 : blend_width;
  constexpr int kBlock = 32;
  std::vector<double> mind(sites.x.size()), d2, per(nb);
  std::vector<int> cand;
  std::vector<float> qx, qy;
  std::vector<std::size_t> idx;
  for (int by = 0; by < s.th; by += kBlock)
    for (int bx = 0; bx < s.tw; bx += kBlock) {
      const int ex = std::min(bx + kBlock, s.tw), ey = std::min(by + kBlock, s.th);
      idx.clear();
      for (int j = by; j < ey; ++j)
        for (int i = bx; i < ex; ++i) idx.push_back(std::size_t(j) * std::size_t(s.tw) + std::size_t(i));
      // First against the block widened by the largest warp, then against the box
      // of the actually warped positions.
      int only = block_candidates(sites, width, hf.x_of(s.rect.x0 + bx) - R, hf.x_of(s.rect.x0 + ex - 1) + R,
                                  hf.y_of(s.rect.y0 + by) - R, hf.y_of(s.rect.y0 + ey - 1) + R, mind, cand);
      if (only < 0) {
        qx.resize(idx.size());
        qy.resize(idx.size());
        for (std::size_t m = 0; m < idx.size(); ++m) qx[m] = s.x[idx[m]], qy[m] = s.y[idx[m]];
        if (border_warp) {
          warp(*border_warp, idx.size(), qx.data(), qy.data());
          auto [x_lo, x_hi] = std::minmax_element(qx.begin(), qx.end());
          auto [y_lo, y_hi] = std::minmax_element(qy.begin(), qy.end());
          only = block_candidates(sites, width, *x_lo, *x_hi, *y_lo, *y_hi, mind, cand);
        }
      }
      if (only >= 0) {
        for (std::size_t k : idx) w.at(std::size_t(only), k) = 1.0f;
        w.present[std::size_t(only)] = 1;
        continue;
      }
      const std::vector<double> inv2 = bisector_factors(sites, cand, 1e-9);
      d2.resize(cand.size());
      for (std::size_t m = 0; m < idx.size(); ++m) {
        std::fill(per.begin(), per.end(), 0.0);
        site_weights(sites, cand, inv2, qx[m], qy[m], width, hard, d2, per, pair_width);
        for (std::size_t b = 0; b < nb; ++b) w.at(b, idx[m]) = float(per[b]), w.present[b] |= per[b] > 0.0;
      }
    }
}

// Heights: the weighted sum of the biotopes' heights (each on the base heights
// if it adds to them), each biotope evaluated only on the row spans where its
// weight > 0.
std::vector<float> blend_heights(const std::vector<Biotope>& biotopes, const std::vector<float>& base,
                                 const TileSamples& s, const TileWeights& w) {
  const int tw = s.tw;
  std::vector<float> acc(s.n, 0.0f), hb(static_cast<std::size_t>(tw));
  for (std::size_t b = 0; b < biotopes.size(); ++b) {
    if (!w.present[b]) continue;
    const Biotope& bt = biotopes[b];
    const bool add_base = !base.empty() && bt.base_mode == BaseMode::add;
    for (int j = 0; j < s.th; ++j) {
      const std::size_t row = std::size_t(j) * std::size_t(tw);
      int first = tw, last = -1;
      for (int i = 0; i < tw; ++i)
        if (w.at(b, row + std::size_t(i)) > 0.0f) first = std::min(first, i), last = i;
      if (last < first) continue;
      const std::size_t len = std::size_t(last - first + 1), off = row + std::size_t(first);
      evaluate_biotope(bt, s.x.data() + off, s.y.data() + off, len, hb.data());
      for (std::size_t i = 0; i < len; ++i) {
        const float wt = w.at(b, off + i);
        if (wt > 0.0f) acc[off + i] += wt * (add_base ? base[off + i] + hb[i] : hb[i]);
      }
    }
  }
  return acc;
}

// `out` holds the samples from world sample `at` on.
void write_heights(const std::vector<float>& heights, const TileSamples& s, std::array<int, 2> at,
                   mesh::Heightfield& out) {
  for (int j = 0; j < s.th; ++j)
    std::copy_n(heights.data() + std::size_t(j) * std::size_t(s.tw), s.tw,
                &out.at(s.rect.x0 - at[0], s.rect.y0 + j - at[1]));
}

// The 8-bit layers: each sample's weights rounded to sum to 255.
void write_layers(const TileWeights& w, const TileSamples& s, std::array<int, 2> at, int out_width,
                  std::vector<std::vector<std::uint8_t>>& layers) {
  const std::size_t nb = w.present.size(), field_w = std::size_t(out_width);
  if (std::count(w.present.begin(), w.present.end(), 1) == 1) {  // one biotope: 255 and zeros
    const std::size_t only = std::size_t(std::find(w.present.begin(), w.present.end(), 1) - w.present.begin());
    for (std::size_t b = 0; b < nb; ++b)
      for (int j = 0; j < s.th; ++j)
        std::fill_n(layers[b].data() + std::size_t(s.rect.y0 + j - at[1]) * field_w + std::size_t(s.rect.x0 - at[0]),
                    s.tw, b == only ? 255 : 0);
    return;
  }
  std::vector<float> wk(nb);
  std::vector<std::uint8_t> q(nb);
  for (int j = 0; j < s.th; ++j)
    for (int i = 0; i < s.tw; ++i) {
      const std::size_t k = std::size_t(j) * std::size_t(s.tw) + std::size_t(i);
      for (std::size_t b = 0; b < nb; ++b) wk[b] = w.at(b, k);
      quantise(wk.data(), int(nb), q.data());
      const std::size_t g = std::size_t(s.rect.y0 + j - at[1]) * field_w + std::size_t(s.rect.x0 + i - at[0]);
      for (std::size_t b = 0; b < nb; ++b) layers[b][g] = q[b];
    }
}

}  // namespace

TerrainGenerator::TerrainGenerator(const TerrainParams& params) : params_(params), prep_(std::make_unique<Prepared>()) {
  Prepared& p = *prep_;
  p.nb = int((*params.biotopes).size());
  p.hard = params.blend->mode == BlendMode::gaussian;
  p.width = params.blend->width;
  const Layout& l = *params.layout;
  const double x0 = params.origin[0], y0 = params.origin[1];
  const double ex = (params.width - 1) * params.spacing, ey = (params.height - 1) * params.spacing;
  switch (l.kind) {
    case LayoutKind::random_voronoi: {
      // Sites from a counter-based hash; every biotope gets count / nb sites, in a
      // hashed order so that neighbouring indices are not neighbouring biotopes.
      std::vector<int> order(std::size_t(l.count));
      std::iota(order.begin(), order.end(), 0);
      std::sort(order.begin(), order.end(), [&](int a, int b) {
        return std::pair(hash3(seed_lo(l.seed), std::uint32_t(a), 77u), a) <
               std::pair(hash3(seed_lo(l.seed), std::uint32_t(b), 77u), b);
      });
      for (int k = 0; k < l.count; ++k) {
        p.sites.x.push_back(x0 + ex * unit(hash3(seed_lo(l.seed), seed_hi(l.seed) ^ 0x51u, std::uint32_t(k))));
        p.sites.y.push_back(y0 + ey * unit(hash3(seed_lo(l.seed), seed_hi(l.seed) ^ 0xa7u, std::uint32_t(k))));
        p.sites.biotope.push_back(order[std::size_t(k)] % p.nb);
      }
      break;
    }
    case LayoutKind::manual_voronoi:
    case LayoutKind::tile_grid:
      for (const Site& s : l.sites)
        p.sites.x.push_back(s.x), p.sites.y.push_back(s.y), p.sites.biotope.push_back(s.biotope);
      break;
    case LayoutKind::climate:
      p.width = l.climate.blend_width;
      for (int b = 0; b < p.nb; ++b) {
        p.sites.x.push_back((*params.biotopes)[std::size_t(b)].climate->temperature_c / l.climate.temperature_span_c);
        p.sites.y.push_back((*params.biotopes)[std::size_t(b)].climate->moisture);
        p.sites.biotope.push_back(b);
      }
      break;
    case LayoutKind::mask: {
      MaskWeights& m = p.mask;
      m.w = l.mask.width;
      m.h = l.mask.height;
      const double px_m = std::max(ex / std::max(1, m.w), ey / std::max(1, m.h));
      // Three box passes of radius r approximate a Gaussian of sigma ~ r: a band ~ width wide.
      const int r = p.hard ? 0 : int(std::lround(params.blend->width / (4.0 * px_m)));
      m.per_biotope.assign(std::size_t(p.nb), std::vector<float>(l.mask.values.size(), 0.0f));
      for (std::size_t k = 0; k < l.mask.values.size(); ++k)
        m.per_biotope[std::size_t(l.mask_biotope_of_value[l.mask.values[k]])][k] = 1.0f;
      tbb::parallel_for(0, p.nb, [&](int b) {
        for (int pass = 0; pass < 3; ++pass) box_blur(m.per_biotope[std::size_t(b)], m.w, m.h, r);
      });
      break;
    }
  }
  const bool voronoi =
      l.kind == LayoutKind::random_voronoi || l.kind == LayoutKind::manual_voronoi || l.kind == LayoutKind::tile_grid;
  if (voronoi && !p.hard && params.blend->max_border_slope) {
    // Each biotope's mean height over a 64 x 64 lattice of the world; a border is
    // at least as wide as its two sides' difference over the slope allowed.
    constexpr int kLattice = 64;
    std::vector<float> lx, ly;
    for (int j = 0; j < kLattice; ++j)
      for (int i = 0; i < kLattice; ++i)
        lx.push_back(float(x0 + ex * (i + 0.5) / kLattice)), ly.push_back(float(y0 + ey * (j + 0.5) / kLattice));
    std::vector<double> mean(std::size_t(p.nb), 0.0);
    std::vector<float> hb(lx.size());
    for (int b = 0; b < p.nb; ++b) {
      evaluate_biotope((*params.biotopes)[std::size_t(b)], lx.data(), ly.data(), lx.size(), hb.data());
      for (float v : hb) mean[std::size_t(b)] += v;
      mean[std::size_t(b)] /= double(hb.size());
    }
    const double base = p.width;
    p.pair_width.assign(std::size_t(p.nb) * std::size_t(p.nb), base);
    for (int a = 0; a < p.nb; ++a)
      for (int b = 0; b < p.nb; ++b) {
        const double w =
            std::max(base, std::abs(mean[std::size_t(a)] - mean[std::size_t(b)]) / *params.blend->max_border_slope);
        p.pair_width[std::size_t(a) * std::size_t(p.nb) + std::size_t(b)] = w;
        p.width = std::max(p.width, w);
      }
  }
}

TerrainGenerator::~TerrainGenerator() = default;

Terrain TerrainGenerator::allocate() const { return allocate({0, 0, params_.width, params_.height}); }

Terrain TerrainGenerator::allocate(const mesh::Rect& window) const {
  Terrain t;
  t.heights = mesh::Heightfield(window.width(), window.height(), params_.spacing,
                                params_.origin[0] + window.x0 * params_.spacing,
                                params_.origin[1] + window.y0 * params_.spacing);
  t.layers.assign((*params_.biotopes).size(), std::vector<std::uint8_t>(t.heights.size(), 0));
  return t;
}

void TerrainGenerator::generate_tile(const mesh::Rect& rect, Terrain& out, std::array<int, 2> at) const {
  const Prepared& p = *prep_;
  const Layout& l = *params_.layout;
  const WorldGrid world{params_.width, params_.height, params_.spacing, params_.origin[0], params_.origin[1]};
  const TileSamples s = tile_samples(world, rect);
  // The imported base heights, read once: the climate layout and the heights use them.
  const std::vector<float> base =
      params_.base_heightmap ? base_heights(*params_.base_heightmap, s) : std::vector<float>();
  TileWeights w(std::size_t(p.nb), s.n);
  switch (l.kind) {
    case LayoutKind::random_voronoi:
    case LayoutKind::manual_voronoi:
    case LayoutKind::tile_grid:
      voronoi_weights(p.sites, p.width, p.pair_width, p.hard, l.border_warp, s, w);
      break;
    case LayoutKind::mask:
      mask_weights(p.mask, p.hard, s, w);
      break;
    case LayoutKind::climate:
      climate_weights(p.sites, p.width, p.hard, l.climate, params_.origin[1], base, s, w);
      break;
  }
  write_heights(blend_heights(*params_.biotopes, base, s, w), s, at, out.heights);
  write_layers(w, s, at, out.heights.width(), out.layers);
}

void TerrainGenerator::finish(Terrain& t, const std::function<void(double)>& progress) const {
  const Blend& bs = *params_.blend;
  if (bs.mode != BlendMode::gaussian || bs.passes == 0 || bs.range == 0) return;
  const int w = t.heights.width(), h = t.heights.height();
  const std::size_t nb = t.layers.size();
  auto dominant = [&](std::size_t k) {
    std::size_t best = 0;
    for (std::size_t b = 1; b < nb; ++b)
      if (t.layers[b][k] > t.layers[best][k]) best = b;
    return best;
  };
  // Samples within `range` (Chebyshev) of a biotope border get filtered, as in the thesis.
  std::vector<std::uint8_t> border(std::size_t(w) * std::size_t(h), 0), region(border.size(), 0), tmp(border.size(), 0);
  tbb::parallel_for(0, h, [&](int j) {
    for (int i = 0; i < w; ++i) {
      const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i), d = dominant(k);
      if ((i + 1 < w && dominant(k + 1) != d) || (j + 1 < h && dominant(k + std::size_t(w)) != d) ||
          (i > 0 && dominant(k - 1) != d) || (j > 0 && dominant(k - std::size_t(w)) != d))
        border[k] = 1;
    }
  });
  const int r = bs.range;
  tbb::parallel_for(0, h, [&](int j) {
    int last = -1 << 30;
    std::vector<int> next(std::size_t(w), 1 << 30);
    for (int i = w - 1, nx = 1 << 30; i >= 0; --i) {
      if (border[std::size_t(j) * std::size_t(w) + std::size_t(i)]) nx = i;
      next[std::size_t(i)] = nx;
    }
    for (int i = 0; i < w; ++i) {
      if (border[std::size_t(j) * std::size_t(w) + std::size_t(i)]) last = i;
      tmp[std::size_t(j) * std::size_t(w) + std::size_t(i)] = (i - last <= r || next[std::size_t(i)] - i <= r) ? 1 : 0;
    }
  });
  tbb::parallel_for(0, w, [&](int i) {
    for (int j = 0; j < h; ++j) {
      bool hit = false;
      for (int y = std::max(0, j - r); y <= std::min(h - 1, j + r) && !hit; ++y)
        hit = tmp[std::size_t(y) * std::size_t(w) + std::size_t(i)];
      region[std::size_t(j) * std::size_t(w) + std::size_t(i)] = hit;
    }
  });
  const int kr = bs.kernel / 2;
  std::vector<double> kernel(std::size_t(2 * kr + 1));
  double ksum = 0;
  for (int k = -kr; k <= kr; ++k) ksum += kernel[std::size_t(k + kr)] = std::exp(-0.5 * k * k / (bs.sigma * bs.sigma));
  for (double& k : kernel) k /= ksum;
  std::vector<float> cur(t.heights.data().begin(), t.heights.data().end()), mid(cur.size()), nxt(cur.size());
  for (int pass = 0; pass < bs.passes; ++pass) {
    tbb::parallel_for(0, h, [&](int j) {
      for (int i = 0; i < w; ++i) {
        double s = 0;
        for (int k = -kr; k <= kr; ++k)
          s += kernel[std::size_t(k + kr)] *
               cur[std::size_t(j) * std::size_t(w) + std::size_t(std::clamp(i + k, 0, w - 1))];
        mid[std::size_t(j) * std::size_t(w) + std::size_t(i)] = float(s);
      }
    });
    tbb::parallel_for(0, h, [&](int j) {
      for (int i = 0; i < w; ++i) {
        const std::size_t k0 = std::size_t(j) * std::size_t(w) + std::size_t(i);
        if (!region[k0]) {
          nxt[k0] = cur[k0];
          continue;
        }
        double s = 0;
        for (int k = -kr; k <= kr; ++k)
          s += kernel[std::size_t(k + kr)] *
               mid[std::size_t(std::clamp(j + k, 0, h - 1)) * std::size_t(w) + std::size_t(i)];
        nxt[k0] = float(s);
      }
    });
    std::swap(cur, nxt);
    if (progress) progress(double(pass + 1) / bs.passes);
  }
  std::copy(cur.begin(), cur.end(), t.heights.data().begin());
}

Terrain generate_terrain(const TerrainParams& params, int tile_size, const std::function<void(double)>& progress) {
  TerrainGenerator gen(params);
  Terrain t = gen.allocate();
  const auto tiles = mesh::tile_grid(params.width, params.height, tile_size);
  std::atomic<int> done{0};
  const bool gaussian = params.blend->mode == BlendMode::gaussian;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tiles.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      gen.generate_tile(tiles[k].core, t);
      const int d = ++done;
      if (progress) progress((gaussian ? 0.5 : 1.0) * d / double(tiles.size()));
    }
  });
  gen.finish(t, [&](double f) {
    if (progress) progress(0.5 + 0.5 * f);
  });
  return t;
}

}  // namespace worldsmith::terrain
