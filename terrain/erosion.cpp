#include "terrain/erosion.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <stdexcept>
#include <cmath>

#include "mesh/bilinear.h"
#include "terrain/drainage.h"

namespace worldsmith::terrain {

namespace {

constexpr double kDegree = M_PI / 180.0;

// The coarse grid's nodes sit on full-grid samples: node I at sample min(I * factor, n - 1).
struct CoarseAxis {
  int factor = 1, nodes = 1, samples = 1;
  int sample_of(int node) const { return std::min(node * factor, samples - 1); }
};

CoarseAxis coarse_axis(int samples, int factor) { return {factor, (samples - 1 + factor - 1) / factor + 1, samples}; }

// One material property blended with the biotope weights at sample k.
double blend(const std::vector<std::vector<std::uint8_t>>& layers, const std::vector<Material>& materials,
             std::size_t k, double Material::*field) {
  if (layers.empty()) return Material{}.*field;
  double v = 0.0;
  for (std::size_t b = 0; b < layers.size(); ++b)
    v += double(layers[b][k]) / 255.0 * (b < materials.size() ? materials[b] : Material{}).*field;
  return v;
}

// Material moves down every slope steeper than the talus angle, from each cell
// to each of its 8 neighbours in proportion to the excess (Jacobi: every cell
// from the previous iterate, so the order of rows cannot matter). The exchange
// between two cells is antisymmetric: no material is made or lost.
template <typename Real>
void talus(std::vector<Real>& h, const std::vector<float>& tan_talus, int w, int ht, double cell, int iterations) {
  const Real rate = Real(0.12);  // below 1/8: stable with 8 neighbours
  const Real half_len[8] = {Real(0.5 * cell),
                            Real(0.5 * cell),
                            Real(0.5 * cell),
                            Real(0.5 * cell),
                            Real(0.5 * cell * std::sqrt(2.0)),
                            Real(0.5 * cell * std::sqrt(2.0)),
                            Real(0.5 * cell * std::sqrt(2.0)),
                            Real(0.5 * cell * std::sqrt(2.0))};
  std::ptrdiff_t offset[8];
  for (int n = 0; n < 8; ++n) offset[n] = std::ptrdiff_t(kD8y[n]) * w + kD8x[n];
  // The exchange with neighbour m: the excess over the pair's limit, either way.
  auto exchange = [&](std::size_t k, std::size_t m, int n) {
    const Real limit = (Real(tan_talus[k]) + Real(tan_talus[m])) * half_len[n];
    const Real d = h[k] - h[m];
    return rate * (std::max(Real(0), -d - limit) - std::max(Real(0), d - limit));
  };
  std::vector<Real> next(h.size());
  for (int it = 0; it < iterations; ++it) {
    tbb::parallel_for(0, ht, [&](int j) {
      auto edge = [&](int i) {  // a sample on the grid's edge: only the neighbours that exist
        const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i);
        Real change = 0;
        for (int n = 0; n < 8; ++n) {
          const int x = i + kD8x[n], y = j + kD8y[n];
          if (x >= 0 && y >= 0 && x < w && y < ht)
            change += exchange(k, std::size_t(y) * std::size_t(w) + std::size_t(x), n);
        }
        next[k] = h[k] + change;
      };
      if (j == 0 || j == ht - 1 || w < 3) {
        for (int i = 0; i < w; ++i) edge(i);
        return;
      }
      edge(0);
      // Inside the grid: each direction in turn along the row, so the loop
      // vectorises; every cell still sums its 8 exchanges in the same order.
      const std::size_t row = std::size_t(j) * std::size_t(w);
      Real* out = next.data() + row;
      const Real* z = h.data() + row;
      const float* t = tan_talus.data() + row;
      for (int i = 1; i < w - 1; ++i) out[i] = 0;
      for (int n = 0; n < 8; ++n) {
        const Real* zn = z + offset[n];
        const float* tn = t + offset[n];
        const Real hl = half_len[n];
        for (int i = 1; i < w - 1; ++i) {
          const Real limit = (Real(t[i]) + Real(tn[i])) * hl;
          const Real d = z[i] - zn[i];
          // max(0, x) as (x + |x|) / 2, exact in floating point and free of branches
          const Real up = -d - limit, down = d - limit;
          out[i] += rate * ((up + std::abs(up)) * Real(0.5) - (down + std::abs(down)) * Real(0.5));
        }
      }
      for (int i = 1; i < w - 1; ++i) out[i] = z[i] + out[i];
      edge(w - 1);
    });
    h.swap(next);
  }
}

// Hillslope creep: explicit diffusion with zero flux through the edges, in as
// many substeps as stability asks.
void diffuse(std::vector<double>& h, int w, int ht, double cell, double kappa_dt) {
  if (kappa_dt <= 0) return;
  const double r_total = kappa_dt / (cell * cell);
  const int substeps = std::max(1, int(std::ceil(r_total / 0.2)));
  const double r = r_total / substeps;
  std::vector<double> next(h.size());
  for (int s = 0; s < substeps; ++s) {
    tbb::parallel_for(0, ht, [&](int j) {
      for (int i = 0; i < w; ++i) {
        const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i);
        const double c = h[k];
        const double e = i + 1 < w ? h[k + 1] : c, west = i > 0 ? h[k - 1] : c;
        const double n = j + 1 < ht ? h[k + std::size_t(w)] : c, south = j > 0 ? h[k - std::size_t(w)] : c;
        next[k] = c + r * ((e - c) + (west - c) + (n - c) + (south - c));
      }
    });
    h.swap(next);
  }
}

// One implicit stream-power step with deposition (Yuan et al. 2019, their
// Gauss-Seidel form): the sediment a cell receives is the net erosion of the
// cells upstream in the previous iterate.
void stream_power_step(std::vector<double>& h, std::span<const double> filled, const Drainage& d,
                       const std::vector<double>& k_dt, const std::vector<double>& g, double m) {
  const std::size_t n = h.size();
  const std::vector<double> before = h;
  std::vector<double> f(n, 0.0), sediment(n);
  for (std::size_t i = 0; i < n; ++i)
    if (d.receiver(i) != i) f[i] = k_dt[i] * std::pow(d.area(i), m) / d.length(i);
  const std::vector<std::uint32_t> stack = stack_order(d);
  const double cell_area = d.cell * d.cell;
  for (int iteration = 0; iteration < 3; ++iteration) {
    std::fill(sediment.begin(), sediment.end(), 0.0);
    for (std::size_t s = n; s-- > 0;) {  // upstream first
      const std::uint32_t i = stack[s];
      if (d.receiver(i) != i) sediment[d.receiver(i)] += sediment[i] + (before[i] - h[i]) * cell_area;
    }
    for (std::size_t s = 0; s < n; ++s) {  // downstream first: each receiver already has its new height
      const std::uint32_t i = stack[s];
      const std::uint32_t r = d.receiver(i);
      if (r == i) continue;
      const double base = before[i] + g[i] * std::max(0.0, sediment[i]) / d.area(i);
      if (base > h[r])
        h[i] = (base + f[i] * h[r]) / (1.0 + f[i]);
      else  // a pit: sediment settles, up to the level where the pit spills
        h[i] = std::min(base, std::max(before[i], filled[i]));
    }
  }
}

}  // namespace

struct CoarseGrid::Nodes {
  CoarseAxis ax, ay;
  std::vector<double> sum;     // tent-weighted sums of the rows' restrictions, per node
  std::vector<double> weight;  // per node row: the sum of its tent weights
  std::vector<double> k_dt, g;
  std::vector<float> tan_talus;
  std::vector<double> uplift;  // the materials' factor per node
};

CoarseGrid::CoarseGrid(int width, int height, double spacing, const ErosionParams& p)
    : params_(p), width_(width), height_(height), spacing_(spacing), nodes_(std::make_unique<Nodes>()) {
  if (width < 3 || height < 3) return;
  factor_ = p.cell > 0 ? std::max(1, int(std::lround(p.cell / spacing)))
                       : std::max(2, int(std::ceil(std::max(width, height) / 512.0)));
  Nodes& n = *nodes_;
  n.ax = coarse_axis(width, factor_), n.ay = coarse_axis(height, factor_);
  const std::size_t cn = std::size_t(n.ax.nodes) * std::size_t(n.ay.nodes);
  n.sum.assign(cn, 0.0), n.weight.assign(std::size_t(n.ay.nodes), 0.0);
  n.k_dt.resize(cn), n.g.resize(cn), n.tan_talus.resize(cn), n.uplift.resize(cn);
}

CoarseGrid::~CoarseGrid() = default;

// Tent weights (the transpose of the bilinear interpolation that brings the
// change back), x then y: each row onto the node columns, then the rows onto
// the node rows in ascending order, so that rows given in any blocks sum alike.
void CoarseGrid::add_rows(const mesh::Heightfield& rows, const std::vector<std::vector<std::uint8_t>>& layers, int j0) {
  if (rows.width() != width_ || j0 != next_row_ || j0 + rows.height() > height_)
    throw std::logic_error("CoarseGrid::add_rows: rows out of order");
  next_row_ += rows.height();
  if (factor_ == 0) return;
  Nodes& n = *nodes_;
  const int cw = n.ax.nodes, f = factor_, rh = rows.height();
  auto tent = [](const CoarseAxis& a, int node, auto&& value) {
    const int c = a.sample_of(node);
    double sum = 0.0, weight = 0.0;
    for (int s = std::max(0, c - a.factor + 1); s <= std::min(a.samples - 1, c + a.factor - 1); ++s) {
      const double t = 1.0 - std::abs(s - c) / double(a.factor);
      sum += t * value(s), weight += t;
    }
    return sum / weight;
  };
  std::vector<double> across(std::size_t(rh) * std::size_t(cw));
  tbb::parallel_for(0, rh, [&](int r) {
    for (int I = 0; I < cw; ++I)
      across[std::size_t(r) * std::size_t(cw) + std::size_t(I)] =
          tent(n.ax, I, [&](int s) { return double(rows.at(s, r)); });
  });
  // The node rows each row weighs into, with its weight: at most two.
  auto weighs_into = [&](int j, auto&& use) {
    for (int J = std::max(0, j / f - 1); J <= std::min(n.ay.nodes - 1, j / f + 2); ++J) {
      const int c = n.ay.sample_of(J);
      if (std::abs(j - c) <= f - 1) use(J, 1.0 - std::abs(j - c) / double(f));
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, cw, 256), [&](const tbb::blocked_range<int>& cols) {
    for (int r = 0; r < rh; ++r)
      weighs_into(j0 + r, [&](int J, double t) {
        for (int I = cols.begin(); I < cols.end(); ++I)
          n.sum[std::size_t(J) * std::size_t(cw) + std::size_t(I)] +=
              t * across[std::size_t(r) * std::size_t(cw) + std::size_t(I)];
      });
  });
  for (int r = 0; r < rh; ++r) weighs_into(j0 + r, [&](int J, double t) { n.weight[std::size_t(J)] += t; });
  // Each node's material: the blend weights at its own sample.
  const ErosionParams& p = params_;
  for (int J = std::max(0, j0 / f - 1); J < n.ay.nodes; ++J) {
    const int row = n.ay.sample_of(J) - j0;
    if (row >= rh) break;
    if (row < 0) continue;
    for (int I = 0; I < cw; ++I) {
      const std::size_t c = std::size_t(J) * std::size_t(cw) + std::size_t(I);
      const std::size_t k = std::size_t(row) * std::size_t(width_) + std::size_t(n.ax.sample_of(I));
      n.k_dt[c] = p.stream_power * blend(layers, p.materials, k, &Material::erodibility);
      n.g[c] = p.deposition * blend(layers, p.materials, k, &Material::deposition);
      n.tan_talus[c] = float(std::tan(blend(layers, p.materials, k, &Material::talus_deg) * kDegree));
      n.uplift[c] = blend(layers, p.materials, k, &Material::uplift);
    }
  }
}

CoarseErosion CoarseGrid::erode(const std::function<void(double)>& progress) {
  CoarseErosion out;
  if (factor_ == 0) return out;
  if (next_row_ != height_) throw std::logic_error("CoarseGrid::erode: not every row was added");
  Nodes& n = *nodes_;
  const ErosionParams& p = params_;
  const int cw = n.ax.nodes, ch = n.ay.nodes;
  const std::size_t cn = std::size_t(cw) * std::size_t(ch);
  const double cell = factor_ * spacing_;
  out.factor = factor_, out.width = cw, out.height = ch, out.cell = cell;
  std::vector<double> coarse_raw(cn);
  for (std::size_t c = 0; c < cn; ++c) coarse_raw[c] = n.sum[c] / n.weight[c / std::size_t(cw)];
  // Uplift per step: inside the grid only, its edges are the base level.
  std::vector<double> uplift;
  if (p.uplift > 0 || p.base_uplift > 0) {
    const auto [lo, hi] = std::minmax_element(coarse_raw.begin(), coarse_raw.end());
    const double range = *hi > *lo ? *hi - *lo : 1.0;
    uplift.assign(cn, 0.0);
    for (int J = 1; J + 1 < ch; ++J)
      for (int I = 1; I + 1 < cw; ++I) {
        const std::size_t c = std::size_t(J) * std::size_t(cw) + std::size_t(I);
        uplift[c] = n.uplift[c] * (p.base_uplift + p.uplift * (coarse_raw[c] - *lo) / range);
      }
  }
  std::vector<double> hc = coarse_raw;
  for (int step = 0; step < p.steps; ++step) {
    for (std::size_t c = 0; c < uplift.size(); ++c) hc[c] += uplift[c];
    const auto filled = priority_flood<double>(hc, cw, ch);
    const Drainage d = drain<double>(filled, cw, ch, cell);
    stream_power_step(hc, filled, d, n.k_dt, n.g, p.area_exponent);
    diffuse(hc, cw, ch, cell, p.diffusion);
    talus(hc, n.tan_talus, cw, ch, cell, p.talus_iterations);
    if (progress) progress((step + 1) / double(p.steps));
  }
  out.change.resize(cn);
  for (std::size_t c = 0; c < cn; ++c) out.change[c] = hc[c] - coarse_raw[c];
  if (p.channel_area > 0) {
    const Drainage d = drain<double>(priority_flood<double>(hc, cw, ch), cw, ch, cell);
    out.log_area.resize(cn);
    for (std::size_t c = 0; c < cn; ++c) out.log_area[c] = std::log(d.area(c));
  }
  out.blended = std::move(coarse_raw);
  return out;
}

CoarseErosion erode_coarse(const mesh::Heightfield& heights, const std::vector<std::vector<std::uint8_t>>& layers,
                           const ErosionParams& p, const std::function<void(double)>& progress) {
  CoarseGrid grid(heights.width(), heights.height(), heights.spacing(), p);
  grid.add_rows(heights, layers, 0);
  return grid.erode(progress);
}

int fine_halo(const ErosionParams& p) { return p.fine_talus_iterations; }

void erode_fine(const mesh::Heightfield& blended, const mesh::Rect& rect,
                const std::vector<std::vector<std::uint8_t>>& layers, const ErosionParams& p,
                const CoarseErosion& coarse, mesh::Heightfield& out, const WorldWindow& window) {
  // World sample (i, j) is the fields' (i - ox, j - oy).
  const int ox = window.at[0], oy = window.at[1], fw = blended.width();
  const int w = window.world_width ? window.world_width : fw;
  const int ht = window.world_height ? window.world_height : blended.height();
  if (coarse.change.empty()) {
    for (int j = rect.y0; j < rect.y1; ++j)
      for (int i = rect.x0; i < rect.x1; ++i) out.at(i - ox, j - oy) = blended.at(i - ox, j - oy);
    return;
  }
  // Jacobi talus is exact a pass further in per pass: the rectangle grown by
  // fine_halo, clipped to the world (whose edges are real), is enough.
  const int halo = fine_halo(p);
  const mesh::Rect r{std::max(0, rect.x0 - halo), std::max(0, rect.y0 - halo), std::min(w, rect.x1 + halo),
                     std::min(ht, rect.y1 + halo)};
  if (r.x0 < ox || r.y0 < oy || r.x1 > ox + fw || r.y1 > oy + blended.height())
    throw std::logic_error("erode_fine: the window does not hold the rectangle and its halo");
  const int rw = r.width(), rh = r.height();
  const CoarseAxis ax = coarse_axis(w, coarse.factor), ay = coarse_axis(ht, coarse.factor);
  const int cw = ax.nodes, ch = ay.nodes;
  std::vector<float> z(std::size_t(rw) * std::size_t(rh)), tan_talus(z.size());
  // The coarse change, bilinear between the nodes, onto every sample.
  tbb::parallel_for(r.y0, r.y1, [&](int j) {
    const int J = std::min(j / coarse.factor, ch - 2);
    const double b = double(j - ay.sample_of(J)) / double(ay.sample_of(J + 1) - ay.sample_of(J));
    for (int i = r.x0; i < r.x1; ++i) {
      const int I = std::min(i / coarse.factor, cw - 2);
      const double a = double(i - ax.sample_of(I)) / double(ax.sample_of(I + 1) - ax.sample_of(I));
      auto node = [&](const std::vector<double>& v) {
        return [&](int x, int y) { return v[std::size_t(y) * std::size_t(cw) + std::size_t(x)]; };
      };
      const std::size_t k = std::size_t(j - r.y0) * std::size_t(rw) + std::size_t(i - r.x0);
      const double here = blended.at(i - ox, j - oy);
      double dz = mesh::bilinear_cell(node(coarse.change), I, J, I + 1, J + 1, a, b);
      if (!coarse.log_area.empty()) {
        // The bed keeps of the blended detail finer than the coarse grid
        // A0 / (A + A0), A between the nodes geometric (rivers' areas span decades).
        const double area = std::exp(mesh::bilinear_cell(node(coarse.log_area), I, J, I + 1, J + 1, a, b));
        const double detail = here - mesh::bilinear_cell(node(coarse.blended), I, J, I + 1, J + 1, a, b);
        dz -= detail * area / (area + p.channel_area);
      }
      z[k] = float(here + dz);
      const std::size_t g = std::size_t(j - oy) * std::size_t(fw) + std::size_t(i - ox);
      tan_talus[k] = float(std::tan(blend(layers, p.materials, g, &Material::talus_deg) * kDegree));
    }
  });
  talus(z, tan_talus, rw, rh, blended.spacing(), p.fine_talus_iterations);
  for (int j = rect.y0; j < rect.y1; ++j)
    for (int i = rect.x0; i < rect.x1; ++i)
      out.at(i - ox, j - oy) = z[std::size_t(j - r.y0) * std::size_t(rw) + std::size_t(i - r.x0)];
}

ErosionResult erosion_result(const mesh::Heightfield& blended, const mesh::Heightfield& eroded,
                             const CoarseErosion& coarse) {
  ErosionResult out;
  out.coarse_width = coarse.width, out.coarse_height = coarse.height, out.coarse_cell = coarse.cell;
  const std::size_t n = eroded.size();
  out.eroded.resize(n), out.deposited.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double dz = double(eroded.data()[k]) - double(blended.data()[k]);
    out.eroded[k] = float(std::max(0.0, -dz));
    out.deposited[k] = float(std::max(0.0, dz));
  }
  out.surface = drain_surface(eroded.data(), eroded.width(), eroded.height(), eroded.spacing());
  return out;
}

ErosionResult erode(mesh::Heightfield& heights, const std::vector<std::vector<std::uint8_t>>& layers,
                    const ErosionParams& p, const std::function<void(double)>& progress) {
  const int w = heights.width(), ht = heights.height();
  if (w < 3 || ht < 3) return {};
  const CoarseErosion coarse = erode_coarse(heights, layers, p, [&](double f) {
    if (progress) progress(0.8 * f);
  });
  const mesh::Heightfield blended = heights;
  erode_fine(blended, {0, 0, w, ht}, layers, p, coarse, heights);
  if (progress) progress(0.95);
  ErosionResult out = erosion_result(blended, heights, coarse);
  if (progress) progress(1.0);
  return out;
}

}  // namespace worldsmith::terrain
