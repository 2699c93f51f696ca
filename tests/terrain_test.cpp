// Terrain: tiled == whole, blending requirement (smooth passes, Gaussian fails),
// layer sums, layouts, base heightmaps.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "terrain/terrain.h"
#include "test_util.h"

using namespace worldsmith;
using namespace worldsmith::pipeline;
using terrain::Terrain;

namespace {

bool same_bits(const terrain::Terrain& a, const Terrain& b) {
  if (a.heights.size() != b.heights.size() || a.layers != b.layers) return false;
  return std::memcmp(a.heights.data().data(), b.heights.data().data(), a.heights.size() * sizeof(float)) == 0;
}

terrain::Terrain whole(const WorldSpec& s) {
  terrain::TerrainGenerator g(pipeline::terrain_params(s));
  terrain::Terrain t = g.allocate();
  g.generate_tile({0, 0, s.width, s.height}, t);
  g.finish(t);
  return t;
}

const char* kFourBiotopes = R"({"size": 253,
  "biotopes": [
    {"name": "a", "noise": {"type": "perlin", "octaves": 6, "amplitude": 40, "frequency": 0.01, "modifier": "ridged"}},
    {"name": "b", "base_height": 30, "noise": [{"type": "simplex", "seed": 4, "octaves": 4, "amplitude": 10, "frequency": 0.02},
                                               {"type": "cellular", "seed": 5, "amplitude": 3, "frequency": 0.03}]},
    {"name": "c", "noise": {"type": "value", "seed": 9, "octaves": 3, "amplitude": 20, "frequency": 0.015, "cutoff": -5,
                             "domain_warp": {"amplitude": 15, "frequency": 0.01}}},
    {"name": "d", "base_height": -10, "noise": {"type": "cellular_f2_f1", "seed": 1, "octaves": 2, "amplitude": 8, "frequency": 0.02, "inverted_cutoff": 2}}
  ],
  "layout": {"type": "random_voronoi", "count": 9, "seed": 5, "border_warp": {"amplitude": 20, "frequency": 0.01}},
  "blend": {"width": 40}})";

}  // namespace

TEST(Terrain, TiledBuildEqualsWholeBuildBitForBit) {
  const WorldSpec s = wstest::spec_from(kFourBiotopes);
  const terrain::Terrain ref = whole(s);
  for (int tile : {16, 37, 64, 100}) {
    for (int threads : {1, 2}) {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
      EXPECT_TRUE(same_bits(ref, terrain::generate_terrain(pipeline::terrain_params(s), tile)))
          << "tile " << tile << " threads " << threads;
    }
  }
  // Reverse tile order, one thread: order never matters.
  terrain::TerrainGenerator g(pipeline::terrain_params(s));
  terrain::Terrain t = g.allocate();
  auto tiles = mesh::tile_grid(s.width, s.height, 50);
  for (auto it = tiles.rbegin(); it != tiles.rend(); ++it) g.generate_tile(it->core, t);
  EXPECT_TRUE(same_bits(ref, t));
}

// What a tile job does: a window of the world in arrays of its own, made in
// pieces, has the whole world's bits there; at a spacing that is not a
// power of two too (positions come from the world's grid, not the window's).
TEST(Terrain, AWindowAloneHasTheWholeWorldsBits) {
  for (const char* spacing : {"1", "0.3"}) {
    nlohmann::json j = nlohmann::json::parse(kFourBiotopes);
    j["spacing"] = nlohmann::json::parse(spacing);
    const WorldSpec s = wstest::spec_from(j.dump());
    const terrain::Terrain ref = whole(s);
    terrain::TerrainGenerator g(pipeline::terrain_params(s));
    for (const mesh::Rect win :
         {mesh::Rect{37, 50, 140, 201}, mesh::Rect{0, 0, 253, 10}, mesh::Rect{200, 190, 253, 253}}) {
      terrain::Terrain t = g.allocate(win);
      ASSERT_EQ(t.heights.width(), win.width());
      const int mid = (win.x0 + win.x1) / 2;  // two pieces, the second first
      g.generate_tile({mid, win.y0, win.x1, win.y1}, t, {win.x0, win.y0});
      g.generate_tile({win.x0, win.y0, mid, win.y1}, t, {win.x0, win.y0});
      for (int y = win.y0; y < win.y1; ++y)
        for (int x = win.x0; x < win.x1; ++x) {
          const float got = t.heights.at(x - win.x0, y - win.y0), want = ref.heights.at(x, y);
          ASSERT_EQ(std::memcmp(&got, &want, sizeof(float)), 0)
              << "spacing " << spacing << ", sample " << x << ", " << y;
          for (std::size_t b = 0; b < ref.layers.size(); ++b)
            ASSERT_EQ(t.layers[b][std::size_t(y - win.y0) * std::size_t(win.width()) + std::size_t(x - win.x0)],
                      ref.layers[b][std::size_t(y) * std::size_t(s.width) + std::size_t(x)]);
        }
    }
  }
}

TEST(Terrain, LayersSumTo255AndEveryBiotopeAppears) {
  const terrain::Terrain t = whole(wstest::spec_from(kFourBiotopes));
  std::vector<int> full(t.layers.size(), 0);
  int mixed = 0;
  for (std::size_t k = 0; k < t.heights.size(); ++k) {
    int sum = 0;
    for (std::size_t b = 0; b < t.layers.size(); ++b) {
      sum += t.layers[b][k];
      full[b] += t.layers[b][k] == 255;
    }
    ASSERT_EQ(sum, 255) << "sample " << k;
    mixed += std::none_of(t.layers.begin(), t.layers.end(), [&](const auto& l) { return l[k] == 255; });
  }
  for (std::size_t b = 0; b < full.size(); ++b) EXPECT_GT(full[b], 100) << "biotope " << b;
  EXPECT_GT(mixed, 1000) << "blend bands should exist";
}

TEST(Terrain, SameSpecAtFinerSpacingGivesSameTerrain) {
  // Frequencies are per metre: sample (2i, 2j) at 0.5 m is sample (i, j) at 1 m.
  std::string coarse = kFourBiotopes, fine = kFourBiotopes;
  fine.replace(fine.find("\"size\": 253"), 11, "\"size\": 505, \"spacing\": 0.5");
  const terrain::Terrain a = whole(wstest::spec_from(coarse)), b = whole(wstest::spec_from(fine));
  double worst = 0.0;
  for (int j = 0; j < 253; ++j)
    for (int i = 0; i < 253; ++i)
      worst = std::max(worst, double(std::fabs(a.heights.at(i, j) - b.heights.at(2 * i, 2 * j))));
  EXPECT_LT(worst, 1e-3);
}

namespace {

struct SlopeStats {
  double p99_band = 0, p99_mountains = 0, max_step_band = 0, max_step_inside = 0;
};

double p99(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[std::size_t(0.99 * double(v.size() - 1))];
}

// band: samples whose weights are mixed (smooth) or that the Gaussian filter touched.
SlopeStats slope_stats(const Terrain& t, const std::vector<std::uint8_t>& band) {
  const auto& hf = t.heights;
  const int w = hf.width(), h = hf.height();
  const auto& mountains = t.layers[1];
  auto inside = [&](int i, int j) {
    const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i);
    return !band[k] && (mountains[k] == 255 || mountains[k] == 0);
  };
  SlopeStats s;
  std::vector<double> band_slopes, mountain_slopes;
  for (int j = 1; j + 1 < h; ++j)
    for (int i = 1; i + 1 < w; ++i) {
      const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i);
      const double gx = (hf.at(i + 1, j) - hf.at(i - 1, j)) / (2 * hf.spacing());
      const double gy = (hf.at(i, j + 1) - hf.at(i, j - 1)) / (2 * hf.spacing());
      const double slope = std::hypot(gx, gy);
      if (band[k])
        band_slopes.push_back(slope);
      else if (mountains[k] == 255 && inside(i - 1, j) && inside(i + 1, j) && inside(i, j - 1) && inside(i, j + 1))
        mountain_slopes.push_back(slope);
      for (auto [di, dj] : {std::pair{1, 0}, std::pair{0, 1}}) {
        const double step = std::fabs(hf.at(i + di, j + dj) - hf.at(i, j));
        const std::size_t k2 = std::size_t(j + dj) * std::size_t(w) + std::size_t(i + di);
        const bool same_side = mountains[k] == mountains[k2];
        if (band[k] || band[k2])
          s.max_step_band = std::max(s.max_step_band, step);
        else if (inside(i, j) && inside(i + di, j + dj) && same_side)
          s.max_step_inside = std::max(s.max_step_inside, step);
      }
    }
  s.p99_band = p99(band_slopes);
  s.p99_mountains = p99(mountain_slopes);
  return s;
}

}  // namespace

TEST(Terrain, SmoothBlendMeetsTheSlopeAndStepRequirement) {
  const WorldSpec s = wstest::spec_from(wstest::plains_beside_mountains(R"({"mode": "smooth", "width": 200})"));
  const terrain::Terrain t = whole(s);
  std::vector<std::uint8_t> band(t.heights.size());
  for (std::size_t k = 0; k < band.size(); ++k) band[k] = t.layers[1][k] != 0 && t.layers[1][k] != 255;
  ASSERT_GT(std::count(band.begin(), band.end(), 1), 505 * 60);
  const SlopeStats st = slope_stats(t, band);
  std::printf("smooth: p99 slope band %.3f mountains %.3f; max step band %.3f m inside %.3f m\n", st.p99_band,
              st.p99_mountains, st.max_step_band, st.max_step_inside);
  EXPECT_LE(st.p99_band, st.p99_mountains);
  EXPECT_LE(st.max_step_band, st.max_step_inside);
}

TEST(Terrain, ThesisGaussianBlendFailsTheSameRequirement) {
  // Table 4.1 (b): 3x3 kernel, sigma 1, range 30, 20 passes.
  const WorldSpec s = wstest::spec_from(
      wstest::plains_beside_mountains(R"({"mode": "gaussian", "kernel": 3, "sigma": 1.0, "range": 30, "passes": 20})"));
  const terrain::Terrain t = whole(s);
  // The band is what the filter touched: within 30 samples of the border.
  const int w = t.heights.width(), h = t.heights.height();
  std::vector<std::uint8_t> band(t.heights.size(), 0);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const auto m = t.layers[1][std::size_t(j) * std::size_t(w) + std::size_t(i)];
      for (int d = -30; d <= 30; ++d) {
        const int ii = std::clamp(i + d, 0, w - 1);
        if (t.layers[1][std::size_t(j) * std::size_t(w) + std::size_t(ii)] != m)
          band[std::size_t(j) * std::size_t(w) + std::size_t(i)] = 1;
      }
    }
  const SlopeStats st = slope_stats(t, band);
  std::printf("gaussian: p99 slope band %.3f mountains %.3f; max step band %.3f m inside %.3f m\n", st.p99_band,
              st.p99_mountains, st.max_step_band, st.max_step_inside);
  EXPECT_TRUE(st.p99_band > st.p99_mountains || st.max_step_band > st.max_step_inside);
}

TEST(Terrain, BiotopeHeightIsOnlyEvaluatedWhereItHasWeight) {
  // A biotope whose noise would be huge but which has no weight anywhere near
  // the sample does not change it: heights far from the border equal the
  // single-biotope world's.
  const WorldSpec two = wstest::spec_from(wstest::plains_beside_mountains(R"({"width": 60})"));
  const terrain::Terrain t = whole(two);
  std::string only = wstest::plains_beside_mountains(R"({"width": 60})");
  only.replace(only.find("\"x\": 404"), 8, "\"x\": 101");  // both sites plains-side: mountains never win
  only.replace(only.find("\"biotope\": \"mountains\""), 22, "\"biotope\": \"plains\"");
  const Terrain p = whole(wstest::spec_from(only));
  for (int j = 0; j < 505; j += 7)
    for (int i = 0; i < 150; ++i) EXPECT_EQ(t.heights.at(i, j), p.heights.at(i, j));
}

TEST(Terrain, TileGridLayoutPutsEachBiotopeInItsTile) {
  const WorldSpec s = wstest::spec_from(R"({"size": 253,
    "biotopes": [{"name": "low", "base_height": 0, "noise": {"amplitude": 1}}, {"name": "high", "base_height": 100, "noise": {"amplitude": 1}}],
    "layout": {"type": "tile_grid", "tiles": [["low", "high"], ["high", "low"]]}, "blend": {"width": 20}})");
  const terrain::Terrain t = whole(s);
  // North-west (image top-left) is "low": sample (10, 242). South-west is "high".
  EXPECT_LT(t.heights.at(10, 242), 5.0f);
  EXPECT_GT(t.heights.at(10, 10), 95.0f);
  EXPECT_GT(t.heights.at(242, 242), 95.0f);
  EXPECT_LT(t.heights.at(242, 10), 5.0f);
  EXPECT_NEAR(t.heights.at(126, 60), 50.0f, 2.0f);  // on the border: half and half
}

TEST(Terrain, ClimateLayoutFollowsTemperatureWithAltitude) {
  const WorldSpec s = wstest::spec_from(R"({"size": 253,
    "biotopes": [{"name": "warm", "noise": {"amplitude": 1}, "climate": {"temperature_c": 15, "moisture": 0.5}},
                 {"name": "cold", "noise": {"amplitude": 1}, "climate": {"temperature_c": -5, "moisture": 0.5}}],
    "layout": {"type": "climate", "latitude_gradient_c_per_km": 80,
               "altitude": {"amplitude": 0.001}, "moisture": {"amplitude": 0.001}}})");
  const terrain::Terrain t = whole(s);
  // 80 C per km northwards over 252 m: 15 C at the south edge, ~-5 C at the north edge.
  EXPECT_EQ(t.layers[0][std::size_t(5) * 253 + 100], 255);
  EXPECT_EQ(t.layers[1][std::size_t(250) * 253 + 100], 255);
}
