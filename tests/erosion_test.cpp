// Drainage, erosion and the landform measures: every cell drains, rivers cut
// and fill while talus keeps mass, the same bits at any thread count; and the
// measures read a real DEM as the literature does.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>

#include "exporters/landscape.h"
#include "terrain/drainage.h"
#include "terrain/erosion.h"
#include "terrain/flood_reference.h"
#include "terrain/landform.h"
#include "terrain/masks.h"

using namespace worldsmith;

namespace {

// Hills with closed pits: a sum of sines, no trend to an edge.
mesh::Heightfield bumpy(int n, double spacing = 4.0) {
  mesh::Heightfield h(n, n, spacing, 0.0, 0.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      h.at(i, j) = float(40.0 * std::sin(i * 0.11) * std::cos(j * 0.07) + 25.0 * std::sin((i + 2 * j) * 0.031) +
                         60.0 * std::exp(-((i - n / 2.0) * (i - n / 2.0) + (j - n / 3.0) * (j - n / 3.0)) / 400.0));
  return h;
}

// An n x n grid of distinct heights shuffled far below its edge: one pit of
// (n - 2)² cells, full of smaller ones.
std::vector<float> one_big_pit(int n) {
  std::vector<float> z(std::size_t(n) * n);
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = -1000.0f + 0.01f * float(i);
  std::shuffle(z.begin(), z.end(), std::mt19937(3));
  for (int k = 0; k < n; ++k)
    for (std::size_t e : {std::size_t(k), std::size_t(n - 1) * n + k, std::size_t(k) * n, std::size_t(k) * n + n - 1})
      z[e] = 100.0f + 0.5f * float(e);
  return z;
}

template <typename A, typename B>
bool same_bits(const A& a, const B& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}

}  // namespace

TEST(Drainage, EveryCellDrainsToTheEdgeAfterItsReceiver) {
  const mesh::Heightfield h = bumpy(97);
  const auto s = terrain::drain_surface(h.data(), h.width(), h.height(), h.spacing());
  const auto& d = s.drainage;
  const std::size_t n = h.size();
  const auto stack = terrain::stack_order(d);
  ASSERT_EQ(stack.size(), n);
  std::vector<std::size_t> position(n, n);
  for (std::size_t k = 0; k < n; ++k) position[stack[k]] = k;
  double outlet_area = 0.0;
  std::size_t raised = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_LT(position[i], n) << "cell " << i << " is not in the stack";
    const float filled = s.filled.at(i, h.data()[i]);
    EXPECT_EQ(s.filled.raised(i), filled > h.data()[i]);
    raised += filled > h.data()[i] + 0.5f;
    const int x = int(i % 97), y = int(i / 97);
    const bool edge = x == 0 || y == 0 || x == 96 || y == 96;
    if (d.receiver(i) == i) {
      EXPECT_TRUE(edge) << "an inner cell " << i << " has no receiver";
      outlet_area += d.area(i);
    } else {
      EXPECT_LT(position[d.receiver(i)], position[i]);
      const std::size_t r = d.receiver(i);
      EXPECT_LE(s.filled.at(r, h.data()[r]), filled);  // down the filled surface, or across a flat
      if (!s.filled.raised(i)) EXPECT_LT(s.filled.at(r, h.data()[r]), filled) << "cell " << i;
    }
  }
  EXPECT_GT(raised, 0u) << "the test surface should have pits";
  EXPECT_EQ(outlet_area, double(n) * 16.0);  // every cell's water leaves once, counted exactly
  // Each cell drains itself and all its donors: summed up the stack, the counts agree.
  std::vector<std::uint32_t> up(n, 1);
  for (std::size_t k = n; k-- > 0;)
    if (d.receiver(stack[k]) != stack[k]) up[d.receiver(stack[k])] += up[stack[k]];
  EXPECT_EQ(up, d.drained);
}

TEST(Drainage, TheExactFillIsTheOneSurfaceWithoutPitsWhateverTheOrder) {
  const int w = 61, h = 47;
  std::vector<float> z(std::size_t(w) * h);
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = 0.5f * float(i % 40);  // level ground as well as pits
  std::shuffle(z.begin(), z.end(), std::mt19937(7));
  const auto f = terrain::fill_depressions<float>(z, w, h);
  std::size_t raised = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = std::size_t(y) * w + x;
      raised += f[i] > z[i];
      if (x == 0 || y == 0 || x == w - 1 || y == h - 1) {
        EXPECT_EQ(f[i], z[i]);
        continue;
      }
      float lowest = std::numeric_limits<float>::max();
      for (int k = 0; k < 8; ++k)
        lowest = std::min(lowest, f[i + std::size_t(terrain::kD8y[k] * w + terrain::kD8x[k])]);
      EXPECT_EQ(f[i], std::max(z[i], lowest)) << "cell " << i << " is a pit or raised too far";
    }
  EXPECT_GT(raised, 100u);
  // Transposed, the flood meets the cells in another order: the same surface.
  std::vector<float> zt(z.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) zt[std::size_t(x) * h + y] = z[std::size_t(y) * w + x];
  const auto ft = terrain::fill_depressions<float>(zt, h, w);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) ASSERT_EQ(ft[std::size_t(x) * h + y], f[std::size_t(y) * w + x]);
}

TEST(Drainage, TheFillByTilesHasTheOneFloodsBits) {
  auto expect_same = [](const std::vector<float>& z, int w, int h, int tile) {
    const auto whole = terrain::fill_depressions<float>(z, w, h);
    const auto tiled = terrain::fill_depressions_tiled(z, w, h, tile);
    EXPECT_TRUE(same_bits(whole, tiled)) << w << " x " << h << " in tiles of " << tile;
  };
  for (auto [w, h] : {std::pair{61, 47}, {200, 7}, {7, 200}, {3, 3}, {64, 64}})
    for (int tile : {3, 4, 5, 8, 13, 1024}) {
      std::vector<float> z(std::size_t(w) * h);
      for (std::size_t i = 0; i < z.size(); ++i) z[i] = 0.5f * float(i % 40);  // pits and level ground
      std::shuffle(z.begin(), z.end(), std::mt19937(unsigned(w * 31 + h + tile)));
      expect_same(z, w, h, tile);
    }
  // Smooth ground with pits, and one depression of 88,804 cells across 25 tiles.
  const mesh::Heightfield b = bumpy(97);
  expect_same(std::vector<float>(b.data().begin(), b.data().end()), 97, 97, 16);
  const int n = 300;
  const std::vector<float> sea = one_big_pit(n);
  expect_same(sea, n, n, 60);
}

TEST(Drainage, TheSurfaceFilledInPlaceIsKeptWhereRaisedAndTheGroundPutBack) {
  const int w = 1100, h = 1030;  // 2 x 2 of the fill's tiles
  std::vector<float> z(std::size_t(w) * h);
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = 0.25f * float(i % 97);
  std::shuffle(z.begin(), z.end(), std::mt19937(11));
  std::vector<float> ground = z;
  const terrain::FilledSurface f = terrain::fill_surface_in_place(ground, w, h);
  EXPECT_TRUE(ground == z) << "the ground is not put back";
  const auto whole = terrain::fill_depressions<float>(z, w, h);
  std::size_t raised = 0, wrong = 0;
  for (std::size_t i = 0; i < z.size(); ++i) {
    raised += whole[i] > z[i];
    wrong += f.raised(i) != (whole[i] > z[i]) || f.at(i, z[i]) != whole[i];
  }
  EXPECT_EQ(wrong, 0u);
  EXPECT_EQ(f.raised_cells(), raised);
  EXPECT_GT(raised, z.size() / 10);
}

TEST(Drainage, AFlatDrainsToItsOutletGatheringDownItsMiddle) {
  // Walls 10 m high round a level floor of 41 x 21 cells at 0 m, which opens
  // through one cell in the middle of its east wall onto the world's edge.
  const int w = 45, h = 25;
  std::vector<float> z(std::size_t(w) * h, 10.0f);
  auto at = [&](int x, int y) { return std::size_t(y) * w + x; };
  for (int y = 2; y <= 22; ++y)
    for (int x = 2; x <= 42; ++x) z[at(x, y)] = 0.0f;
  z[at(43, 12)] = z[at(44, 12)] = 0.0f;
  const auto s = terrain::drain_surface(z, w, h, 1.0);
  const auto& d = s.drainage;
  for (int y = 1; y < h - 1; ++y)
    for (int x = 1; x < w - 1; ++x) {
      std::uint32_t c = std::uint32_t(at(x, y));
      for (std::size_t steps = 0; d.receiver(c) != c && steps < z.size(); ++steps) c = d.receiver(c);
      if (z[at(x, y)] == 0.0f) EXPECT_EQ(c, at(44, 12)) << "floor cell " << x << ", " << y;
    }
  // The western half's water gathers on the middle row rather than running
  // east in parallel lines: by the floor's middle it is nearly all there.
  const std::uint32_t west = 20 * 21;
  EXPECT_GE(d.drained[at(22, 12)], west * 8 / 10);
  EXPECT_GE(d.drained[at(44, 12)], 41u * 21u + 1u);
}

TEST(Drainage, APitFillsToItsSpillPoint) {
  // A bowl of 9 x 9 cells, rim 10 m, a notch at 5 m on the east side, bottom 0 m.
  std::vector<double> z(81, 10.0);
  for (int y = 1; y < 8; ++y)
    for (int x = 1; x < 8; ++x) z[std::size_t(y * 9 + x)] = 0.0;
  z[4 * 9 + 8] = 5.0;
  const auto f = terrain::priority_flood<double>(z, 9, 9);
  for (int y = 1; y < 8; ++y)
    for (int x = 1; x < 8; ++x) {
      EXPECT_GT(f[std::size_t(y * 9 + x)], 5.0);
      EXPECT_LT(f[std::size_t(y * 9 + x)], 5.0 + 1e-9);
    }
  EXPECT_EQ(f[0], 10.0);
}

template <typename Real>
void expect_textbook_flood(int w, int h, unsigned seed) {
  std::vector<Real> z(std::size_t(w) * std::size_t(h));
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = Real(0.37) * Real(i) - Real(40);  // below, at and above 0
  std::mt19937 rng(seed);
  std::shuffle(z.begin(), z.end(), rng);  // pits everywhere
  EXPECT_TRUE(same_bits(terrain::priority_flood<Real>(z, w, h), terrain::textbook_flood<Real>(z, w, h)))
      << w << " x " << h;
}

TEST(Drainage, TheFloodGivesTheTextbookBits) {
  for (auto [w, h] : {std::pair{61, 47}, {1, 30}, {30, 1}, {2, 2}, {3, 200}}) {
    expect_textbook_flood<float>(w, h, unsigned(w * 1000 + h));
    expect_textbook_flood<double>(w, h, unsigned(w * 1000 + h));
  }
  // One pit of 88,804 cells: the flood's queue of raised cells runs long.
  const int n = 300;
  const std::vector<float> sea = one_big_pit(n);
  EXPECT_TRUE(same_bits(terrain::priority_flood<float>(sea, n, n), terrain::textbook_flood<float>(sea, n, n)));
  // Raised cells near zero step through the subnormals and across zero.
  std::vector<float> bowl(25, 1.0f);
  for (int y = 1; y < 4; ++y)
    for (int x = 1; x < 4; ++x) bowl[std::size_t(y * 5 + x)] = -1.0f;
  const float tiny = std::numeric_limits<float>::denorm_min();
  bowl[2] = 0.0f, bowl[10] = -tiny;  // the spill point, west
  const auto ours = terrain::priority_flood<float>(bowl, 5, 5);
  EXPECT_TRUE(same_bits(ours, terrain::textbook_flood<float>(bowl, 5, 5)));
  EXPECT_TRUE(ours[11] == 0.0f && std::signbit(ours[11]));  // one step up from -tiny is -0
  EXPECT_EQ(ours[12], tiny);                                // and the next is +tiny
}

TEST(Erosion, CutsAndFillsIdenticallyOnOneAndTwoThreads) {
  const mesh::Heightfield raw = bumpy(129, 2.0);
  terrain::ErosionParams p;
  p.steps = 12;
  p.cell = 4.0;
  auto run = [&](int threads) {
    mesh::Heightfield h = raw;
    terrain::ErosionResult e;
    tbb::task_arena(threads).execute([&] { e = terrain::erode(h, {}, p); });
    return std::pair(h, e);
  };
  const auto [h1, e1] = run(1);
  const auto [h2, e2] = run(2);
  ASSERT_EQ(h1.size(), h2.size());
  EXPECT_EQ(std::memcmp(h1.data().data(), h2.data().data(), h1.size() * sizeof(float)), 0);
  EXPECT_EQ(e1.eroded, e2.eroded);
  EXPECT_EQ(e1.coarse_width, 65);
  const double cut = std::accumulate(e1.eroded.begin(), e1.eroded.end(), 0.0);
  const double fill = std::accumulate(e1.deposited.begin(), e1.deposited.end(), 0.0);
  EXPECT_GT(cut, 0.0);
  EXPECT_GT(fill, 0.0);  // the pits and valley floors receive sediment
  // The masks have one value per sample; the flow mask grows down the drainage.
  const auto masks = terrain::terrain_masks(h1, e1);
  ASSERT_EQ(masks.size(), 5u);
  for (const auto& m : masks) EXPECT_EQ(m.values.size(), h1.size()) << m.name;
  const auto& d = e1.surface.drainage;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d.receiver(i) != i) EXPECT_LE(masks[0].values[i], masks[0].values[d.receiver(i)]);
  }
}

TEST(Erosion, TalusBringsAWallDownKeepingItsMass) {
  // A 60 m wall, far steeper than 35 degrees, and no rivers or creep.
  mesh::Heightfield h(65, 65, 1.0, 0.0, 0.0);
  for (int j = 0; j < 65; ++j)
    for (int i = 0; i < 65; ++i) h.at(i, j) = i < 32 ? 60.0f : 0.0f;
  const double before = std::accumulate(h.data().begin(), h.data().end(), 0.0);
  terrain::ErosionParams p;
  p.stream_power = 0.0, p.diffusion = 0.0, p.steps = 150, p.cell = 2.0;
  terrain::erode(h, {}, p);
  const double after = std::accumulate(h.data().begin(), h.data().end(), 0.0);
  // Talus moves ground exactly; the coarse change is interpolated back, which is near mass-exact only.
  EXPECT_NEAR(after, before, 1e-3 * before);
  double steepest = 0.0;
  for (int j = 0; j < 65; ++j)
    for (int i = 0; i < 65; ++i) steepest = std::max<double>(steepest, terrain::slope_at(h, i, j));
  std::printf("wall: steepest %.3f, >45 deg %.4f, >60 deg %.4f\n", steepest,
              terrain::measure_landform(h, {}).steeper_than_45, terrain::measure_landform(h, {}).steeper_than_60);
  EXPECT_LT(steepest, 1.3);  // from 30 (60 m over 2 m); the talus angle's 0.70 is not reached (50 degrees left)
}

TEST(Landform, ARealDemHasNoCliffsAndConcaveRivers) {
  const auto img =
      exporters::read_heightmap16(std::string(WORLDSMITH_SOURCE_DIR) + "/tests/data/dem/jacksboro_fault_dem.png");
  mesh::Heightfield h(img.width, img.height, 80.0, 0.0, 0.0);
  for (int r = 0; r < img.height; ++r)
    for (int x = 0; x < img.width; ++x) h.at(x, mesh::grid_row(r, img.height)) = 236.0f + float(img.at(x, r));
  const auto f = terrain::measure_landform(h, {});
  std::printf("DEM: >45 deg %.4f, >60 deg %.4f, pits %.4f, theta %.3f r2 %.3f\n", f.steeper_than_45, f.steeper_than_60,
              f.pit_area, f.concavity, f.concavity_r2);
  EXPECT_EQ(f.steeper_than_60, 0.0);
  EXPECT_GT(f.concavity, 0.1);
  EXPECT_LT(f.concavity, 0.8);
  EXPECT_GT(f.concavity_r2, 0.8);
}

TEST(Erosion, UpliftRaisesAllButTheEdgesAsTheMaterialsSay) {
  // No rivers, creep or talus: the coarse grid's change is the uplift alone.
  // West of x = 80 the ground rises, east of it the material keeps it down.
  const mesh::Heightfield blended = bumpy(161, 1.0);
  std::vector<std::vector<std::uint8_t>> layers(2, std::vector<std::uint8_t>(blended.size()));
  for (std::size_t k = 0; k < blended.size(); ++k)
    layers[0][k] = k % 161 < 80 ? 255 : 0, layers[1][k] = 255 - layers[0][k];
  terrain::ErosionParams p;
  p.steps = 5, p.stream_power = 0.0, p.diffusion = 0.0, p.talus_iterations = 0, p.cell = 4.0;
  p.base_uplift = 0.5, p.uplift = 2.0;
  p.materials = {terrain::Material{}, terrain::Material{}};
  p.materials[1].uplift = 0.0;
  const auto c = terrain::erode_coarse(blended, layers, p);
  ASSERT_EQ(c.width, 41);
  double lo = 1e30, hi = -1e30;
  for (double v : c.blended) lo = std::min(lo, v), hi = std::max(hi, v);
  for (int J = 0; J < c.height; ++J)
    for (int I = 0; I < c.width; ++I) {
      const std::size_t k = std::size_t(J) * std::size_t(c.width) + std::size_t(I);
      const bool edge = I == 0 || J == 0 || I == c.width - 1 || J == c.height - 1;
      const double expected = edge || I * 4 >= 80 ? 0.0 : 5 * (0.5 + 2.0 * (c.blended[k] - lo) / (hi - lo));
      ASSERT_NEAR(c.change[k], expected, 1e-9) << I << ", " << J;
    }
}

TEST(Erosion, ATileErodedAloneEqualsTheSameTileOfTheWholeWorld) {
  // What a tile job does: the coarse pass once, then the fine pass of its own
  // rectangle from the blended heights of that rectangle and its halo only.
  const mesh::Heightfield blended = bumpy(161, 1.0);
  terrain::ErosionParams p;
  p.steps = 6, p.uplift = 1.0, p.base_uplift = 0.1;  // beds worn to the coarse grid's drainage as well
  mesh::Heightfield whole = blended;
  terrain::erode(whole, {}, p);
  const auto coarse = terrain::erode_coarse(blended, {}, p);
  const int halo = terrain::fine_halo(p);
  for (const mesh::Rect rect :
       {mesh::Rect{40, 50, 90, 110}, mesh::Rect{0, 0, 33, 161}, mesh::Rect{120, 130, 161, 161}}) {
    // Only the halo's samples are known to the tile; everything else is poisoned.
    mesh::Heightfield known(161, 161, 1.0, 0.0, 0.0), out(161, 161, 1.0, 0.0, 0.0);
    for (int j = 0; j < 161; ++j)
      for (int i = 0; i < 161; ++i) {
        const bool near = i >= rect.x0 - halo && i < rect.x1 + halo && j >= rect.y0 - halo && j < rect.y1 + halo;
        known.at(i, j) = near ? blended.at(i, j) : std::nanf("");
      }
    terrain::erode_fine(known, rect, {}, p, coarse, out);
    // And in arrays of the tile and its halo alone, as a tile job holds them.
    const mesh::Rect win{std::max(0, rect.x0 - halo), std::max(0, rect.y0 - halo), std::min(161, rect.x1 + halo),
                         std::min(161, rect.y1 + halo)};
    mesh::Heightfield small(win.width(), win.height(), 1.0, win.x0, win.y0), small_out = small;
    for (int j = win.y0; j < win.y1; ++j)
      for (int i = win.x0; i < win.x1; ++i) small.at(i - win.x0, j - win.y0) = blended.at(i, j);
    terrain::erode_fine(small, rect, {}, p, coarse, small_out, {{win.x0, win.y0}, 161, 161});
    for (int j = rect.y0; j < rect.y1; ++j)
      for (int i = rect.x0; i < rect.x1; ++i) {
        ASSERT_EQ(std::memcmp(&out.at(i, j), &whole.at(i, j), sizeof(float)), 0)
            << "sample " << i << ", " << j << " of tile " << rect.x0 << "," << rect.y0;
        ASSERT_EQ(std::memcmp(&small_out.at(i - win.x0, j - win.y0), &whole.at(i, j), sizeof(float)), 0)
            << "sample " << i << ", " << j << " of the window of tile " << rect.x0 << "," << rect.y0;
      }
  }
  // With half the halo the tile comes out wrong: the comparison above can fail. (Talus carries a
  // change one sample per pass only where the slope exceeds the limit, so the last samples of the
  // halo rarely matter; the halo is the bound, not the measured reach.)
  const mesh::Rect rect{40, 50, 90, 110};
  mesh::Heightfield known = blended, out(161, 161, 1.0, 0.0, 0.0);
  for (int j = 0; j < 161; ++j)
    for (int i = 0; i < 161; ++i)
      if (i < rect.x0 - halo / 2 || i >= rect.x1 + halo / 2 || j < rect.y0 - halo / 2 || j >= rect.y1 + halo / 2)
        known.at(i, j) = 0.0f;
  terrain::erode_fine(known, rect, {}, p, coarse, out);
  bool differs = false;
  for (int j = rect.y0; j < rect.y1; ++j)
    for (int i = rect.x0; i < rect.x1; ++i) differs |= out.at(i, j) != whole.at(i, j);
  EXPECT_TRUE(differs);
}
