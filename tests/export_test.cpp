// UE5 export: the size rule, the height encoding round trip through the real
// PNG and .r16 files, the import settings, layers, tiles; PNG-fed layouts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <nlohmann/json.hpp>
#include <zlib.h>

#include "exporters/landscape.h"
#include "exporters/png.h"
#include "exporters/preview.h"
#include "mesh/error.h"
#include "terrain/terrain.h"
#include "test_util.h"

using namespace worldsmith;
using namespace worldsmith::exporters;

TEST(Landscape, EpicsRecommendedSizesGetEpicsLayout) {
  struct Row {
    int size, quads, sections, components;
  };
  for (Row r : {Row{8129, 127, 2, 32}, Row{4033, 63, 2, 32}, Row{2017, 63, 2, 16}, Row{1009, 63, 2, 8},
                Row{505, 63, 2, 4}, Row{253, 63, 2, 2}, Row{127, 63, 2, 1}}) {
    auto l = landscape_layout(r.size, r.size);
    ASSERT_TRUE(l) << r.size;
    EXPECT_EQ(l->quads_per_section, r.quads) << r.size;
    EXPECT_EQ(l->sections_per_component, r.sections) << r.size;
    EXPECT_EQ(l->components_x, r.components) << r.size;
  }
  EXPECT_FALSE(landscape_layout(2000, 2000));
  EXPECT_FALSE(landscape_layout(1000, 1000));
  EXPECT_TRUE(landscape_layout(1024, 1024));  // 1023 = 33 x 31: valid, 33 x 33 components of 31 quads
  EXPECT_EQ(nearest_landscape_sizes(2000), (std::vector<int>{1996, 2003}));  // 1995 = 7*285, 2002 = 7*286
}

TEST(Landscape, HeightmapPngAndR16ReproduceEverySample) {
  const auto spec = wstest::spec_from(wstest::plains_beside_mountains(R"({"width": 80})", 253));
  const auto t = terrain::generate_terrain(pipeline::terrain_params(spec), 64);
  const auto dir = wstest::scratch("roundtrip");
  OutputDir out(dir.string());
  const HeightEncoding enc = height_encoding_for(t.heights);
  write_landscape(out, t.heights, enc, {"plains", "mountains"}, t.layers, std::nullopt);
  const Image png = read_png((dir / "landscape/heightmap.png").string());
  ASSERT_EQ(png.bit_depth, 16);
  ASSERT_EQ(png.channels, 1);
  ASSERT_EQ(png.width, 253);
  const std::string r16 = wstest::read_file(dir / "landscape/heightmap.r16");
  ASSERT_EQ(r16.size(), 253u * 253u * 2u);
  const LandscapeImport imp = landscape_import(t.heights, *landscape_layout(253, 253), enc);
  double worst = 0.0, worst_ue = 0.0;
  for (int row = 0; row < 253; ++row)
    for (int col = 0; col < 253; ++col) {
      const std::size_t k = std::size_t(row) * 253 + std::size_t(col);
      const std::uint16_t v = png.values[k];
      ASSERT_EQ(v, std::uint16_t(std::uint8_t(r16[2 * k]) | (std::uint8_t(r16[2 * k + 1]) << 8)));
      const float h = t.heights.at(col, 252 - row);  // image row 0 is north
      worst = std::max(worst, std::fabs(enc.decode(v) - h));
      // What UE computes from the manifest's settings, in metres.
      const double ue_z_m = (imp.location_cm[2] + (double(v) - 32768.0) * imp.scale[2] / 128.0) / 100.0;
      worst_ue = std::max(worst_ue, std::fabs(ue_z_m - h));
      // And where UE puts the sample, back in our axes (UE Y = -world Y).
      ASSERT_NEAR((imp.location_cm[0] + col * imp.scale[0]) / 100.0, t.heights.x_of(col), 1e-9);
      ASSERT_NEAR(-(imp.location_cm[1] + row * imp.scale[1]) / 100.0, t.heights.y_of(252 - row), 1e-9);
    }
  EXPECT_LE(worst, 0.5 * enc.step_m() + 1e-6);
  EXPECT_LE(worst_ue, enc.step_m());
  // The full 16-bit range is used.
  EXPECT_EQ(*std::min_element(png.values.begin(), png.values.end()), 0);
  EXPECT_EQ(*std::max_element(png.values.begin(), png.values.end()), 65535);

  // Layers decode to 8-bit grey at the heightmap's size and sum to 255.
  const Image a = read_png((dir / "landscape/layers/plains.png").string());
  const Image b = read_png((dir / "landscape/layers/mountains.png").string());
  ASSERT_EQ(a.bit_depth, 8);
  ASSERT_EQ(a.width, 253);
  for (std::size_t k = 0; k < a.values.size(); ++k) ASSERT_EQ(a.values[k] + b.values[k], 255);
  std::filesystem::remove_all(dir);
}

TEST(Landscape, WorldPartitionTilesAreTheHeightmapCut) {
  EXPECT_THROW(landscape_tiling(253, 253, {3, 3}, "/export/landscape/tiles"), InputError);
  const LandscapeTiling tl = landscape_tiling(2017, 2017, {2, 2}, "x");  // 2 x 1008 = 2016: valid (2015 = 65 x 31)
  EXPECT_EQ(tl.tile_width, 1008);
  const auto spec =
      wstest::spec_from(R"({"size": 2017, "biotopes": [{"name": "a", "noise": {"amplitude": 50, "frequency": 0.01}}],
                                          "export": {"landscape": {"tiles": [2, 2]}}})");
  const auto t = terrain::generate_terrain(pipeline::terrain_params(spec), 256);
  const auto dir = wstest::scratch("tiles");
  OutputDir out(dir.string());
  const HeightEncoding enc = height_encoding_for(t.heights);
  write_landscape(out, t.heights, enc, {"a"}, t.layers, tl);
  const Image whole = read_png((dir / "landscape/heightmap.png").string());
  for (int ty = 0; ty < 2; ++ty)
    for (int tx = 0; tx < 2; ++tx) {
      const Image tile = read_png(
          (dir / ("landscape/tiles/heightmap_x" + std::to_string(tx) + "_y" + std::to_string(ty) + ".png")).string());
      ASSERT_EQ(tile.width, 1008);
      for (int r = 0; r < 1008; r += 13)
        for (int c = 0; c < 1008; c += 11)
          ASSERT_EQ(tile.values[std::size_t(r) * 1008 + std::size_t(c)],
                    whole.values[std::size_t(ty * 1008 + r) * 2017 + std::size_t(tx * 1008 + c)]);
      EXPECT_TRUE(std::filesystem::exists(
          dir / ("landscape/tiles/a_x" + std::to_string(tx) + "_y" + std::to_string(ty) + ".png")));
    }
  std::filesystem::remove_all(dir);
}

TEST(Preview, DownsamplesToAtMostMaxSizeNorthUp) {
  // 253 samples at max 50 px: blocks of 6, 43 px, the last block partial.
  const auto spec = wstest::spec_from(R"({"size": 253, "biotopes": [
    {"name": "south", "color": "#ff0000", "noise": {"amplitude": 1}}, {"name": "north", "color": "#0000ff", "noise": {"amplitude": 1}}],
    "layout": {"type": "manual_voronoi", "sites": [{"x": 126, "y": 20, "biotope": "south"}, {"x": 126, "y": 230, "biotope": "north"}]},
    "blend": {"width": 10}})");
  const auto t = terrain::generate_terrain(pipeline::terrain_params(spec), 64);
  const auto dir = wstest::scratch("preview");
  OutputDir out(dir.string());
  write_previews(out, preview_maps(t.heights, {{255, 0, 0}, {0, 0, 255}}, t.layers, 50));
  for (const char* f : {"preview/preview.png", "preview/biotopes.png"}) {
    const Image img = read_png((dir / f).string());
    ASSERT_EQ(img.width, 43) << f;
    ASSERT_EQ(img.height, 43) << f;
  }
  const Image map = read_png((dir / "preview/biotopes.png").string());
  EXPECT_EQ(map.values[2], 255);                         // top-left pixel: north, blue
  EXPECT_EQ(map.values[std::size_t(42 * 43) * 3], 255);  // bottom-left pixel: south, red
  std::filesystem::remove_all(dir);
}

TEST(Layouts, MaskImageAssignsBiotopesAndBlendsBorders) {
  const auto dir = wstest::scratch("mask");
  // 64 x 64 mask: left half value 10 (flat), right half value 200 (high).
  std::vector<std::uint8_t> px(64 * 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) px[std::size_t(y * 64 + x)] = x < 32 ? 10 : 200;
  auto bytes = encode_png_gray8(64, 64, px);
  write_file_atomic((dir / "mask.png").string(), bytes);
  const auto spec = wstest::spec_from(R"({"size": 253,
    "biotopes": [{"name": "flat", "noise": {"amplitude": 0.5}}, {"name": "high", "base_height": 80, "noise": {"amplitude": 0.5}}],
    "layout": {"type": "mask", "image": "mask.png", "values": {"10": "flat", "200": "high"}}, "blend": {"width": 40}})",
                                      dir.string());
  const auto t = terrain::generate_terrain(pipeline::terrain_params(spec), 64);
  EXPECT_LT(t.heights.at(20, 100), 2.0f);
  EXPECT_GT(t.heights.at(230, 100), 78.0f);
  EXPECT_NEAR(t.heights.at(126, 100), 40.0f, 10.0f);
  // Smooth: no step between neighbours above 80 m / 40 m * 2 (smoothstep's peak slope 1.5).
  for (int i = 1; i < 253; ++i) EXPECT_LT(std::fabs(t.heights.at(i, 100) - t.heights.at(i - 1, 100)), 4.0f);
  std::filesystem::remove_all(dir);
}

TEST(Layouts, BaseHeightmapIsAddedToOrReplaced) {
  const auto dir = wstest::scratch("base");
  std::vector<std::uint16_t> px(127 * 127);
  for (int y = 0; y < 127; ++y)
    for (int x = 0; x < 127; ++x) px[std::size_t(y * 127 + x)] = std::uint16_t(x * 500);  // ramp west -> east
  write_file_atomic((dir / "base.png").string(), encode_png_gray16(127, 127, px));
  auto spec_json = [](const std::string& mode) {
    return R"({"size": 127, "base_heightmap": {"path": "base.png", "range_m": [0, 65535]},
      "biotopes": [{"name": "a", "base": ")" +
           mode + R"(", "base_height": 3, "noise": {"amplitude": 0}}]})";
  };
  const auto added =
      terrain::generate_terrain(pipeline::terrain_params(wstest::spec_from(spec_json("add"), dir.string())), 64);
  const auto replaced =
      terrain::generate_terrain(pipeline::terrain_params(wstest::spec_from(spec_json("replace"), dir.string())), 64);
  for (int i = 0; i < 127; i += 9) {
    EXPECT_FLOAT_EQ(added.heights.at(i, 40), float(i * 500 + 3));
    EXPECT_FLOAT_EQ(replaced.heights.at(i, 40), 3.0f);
  }
  std::filesystem::remove_all(dir);
}

TEST(Png, GridOrderArraysAreWrittenNorthRowFirstWithTheImageOrderBytes) {
  const int w = 37, h = 23;  // odd sizes: a row's bytes are not a multiple of 4
  std::vector<std::uint16_t> grid16(std::size_t(w) * h);
  std::vector<std::uint8_t> grid8(grid16.size()), rgb(grid16.size() * 3);
  for (std::size_t k = 0; k < grid16.size(); ++k) grid16[k] = std::uint16_t(k * 977), grid8[k] = std::uint8_t(k * 7);
  std::vector<std::uint16_t> image16(grid16.size());
  std::vector<std::uint8_t> image8(grid8.size());
  for (int r = 0; r < h; ++r)
    for (int x = 0; x < w; ++x) {
      const std::size_t from = std::size_t(h - 1 - r) * w + std::size_t(x), to = std::size_t(r) * w + std::size_t(x);
      image16[to] = grid16[from], image8[to] = grid8[from];
    }
  EXPECT_EQ(encode_png_gray16_grid(w, h, grid16), encode_png_gray16(w, h, image16));
  EXPECT_EQ(encode_png_gray8_grid(w, h, grid8), encode_png_gray8(w, h, image8));
  for (std::size_t k = 0; k < rgb.size(); ++k) rgb[k] = std::uint8_t(k * 13);
  EXPECT_EQ(encode_png_rgb8_rows(w, h, [&](int y) { return rgb.data() + std::size_t(y) * w * 3; }),
            encode_png_rgb8(w, h, rgb));
  // Decoded, the image's first row is the grid's north row.
  const auto dir = wstest::scratch("png_grid");
  write_file_atomic((dir / "g.png").string(), encode_png_gray16_grid(w, h, grid16));
  const Image img = read_png((dir / "g.png").string());
  ASSERT_EQ(img.width, w);
  ASSERT_EQ(img.height, h);
  for (int x = 0; x < w; ++x) {
    EXPECT_EQ(img.values[std::size_t(x)], grid16[std::size_t(h - 1) * w + std::size_t(x)]);
    EXPECT_EQ(img.values[std::size_t(h - 1) * w + std::size_t(x)], grid16[std::size_t(x)]);
  }
  std::filesystem::remove_all(dir);
}

// Each row's filter type (0 None, 1 Sub, 2 Up, 3 Average, 4 Paeth), read
// back from the file's inflated image data.
std::vector<int> row_filters(const std::vector<std::uint8_t>& png, std::size_t row_bytes, int height) {
  std::vector<std::uint8_t> idat;
  for (std::size_t at = 8; at + 12 <= png.size();) {
    const std::size_t n =
        std::size_t(png[at]) << 24 | std::size_t(png[at + 1]) << 16 | std::size_t(png[at + 2]) << 8 | png[at + 3];
    if (std::equal(png.begin() + std::ptrdiff_t(at + 4), png.begin() + std::ptrdiff_t(at + 8), "IDAT"))
      idat.insert(idat.end(), png.begin() + std::ptrdiff_t(at + 8), png.begin() + std::ptrdiff_t(at + 8 + n));
    at += n + 12;
  }
  std::vector<std::uint8_t> raw((row_bytes + 1) * std::size_t(height));
  uLongf size = uLongf(raw.size());
  EXPECT_EQ(uncompress(raw.data(), &size, idat.data(), uLong(idat.size())), Z_OK);
  EXPECT_EQ(size, raw.size());
  std::vector<int> out;
  for (int y = 0; y < height; ++y) out.push_back(raw[std::size_t(y) * (row_bytes + 1)]);
  return out;
}

TEST(Png, EachContentFiltersEveryRowItsOwnWay) {
  const auto dem = read_png(WORLDSMITH_SOURCE_DIR "/tests/data/dem/jacksboro_fault_dem.png");  // 30 m samples
  std::vector<std::uint16_t> coarse(dem.values.begin(), dem.values.end());
  const int w = dem.width, h = dem.height;
  std::vector<std::uint16_t> dense(coarse.size());  // a gentle ramp of 0.1 m samples
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      dense[std::size_t(y) * w + std::size_t(x)] =
          std::uint16_t(20000 + 9000 * std::sin(x / 97.0) * std::cos(y / 61.0) + 3 * x + 2 * y);
  std::vector<std::uint8_t> eight(coarse.size());
  for (std::size_t k = 0; k < coarse.size(); ++k) eight[k] = std::uint8_t(coarse[k] >> 8);
  auto all = [&](const std::vector<std::uint8_t>& png, std::size_t bytes_per_sample, int filter) {
    const auto f = row_filters(png, std::size_t(w) * bytes_per_sample, h);
    return std::count(f.begin(), f.end(), filter) == h;
  };
  // Smooth: Paeth for the coarse DEM, whose rows differ a lot, Up for the dense ramp.
  EXPECT_TRUE(all(encode_png_gray16(w, h, coarse, PngContent::smooth), 2, 4));
  EXPECT_TRUE(all(encode_png_gray16(w, h, dense, PngContent::smooth), 2, 2));
  // Ramps: Sub for ramps along the rows (each row its own offset), Up for ramps down the columns.
  std::vector<std::uint8_t> along(coarse.size()), down(coarse.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t k = std::size_t(y) * w + std::size_t(x);
      along[k] = std::uint8_t(3 * x + (y * 7919) % 251), down[k] = std::uint8_t(3 * y + (x * 7919) % 251);
    }
  EXPECT_TRUE(all(encode_png_gray8(w, h, along, PngContent::ramps), 1, 1));
  EXPECT_TRUE(all(encode_png_gray8(w, h, down, PngContent::ramps), 1, 2));
  EXPECT_TRUE(all(encode_png_gray8(w, h, eight, PngContent::levels), 1, 0));
  EXPECT_TRUE(all(encode_png_gray8(w, h, eight, PngContent::binary), 1, 0));
  EXPECT_TRUE(all(encode_png_gray16(w, h, coarse, PngContent::noisy), 2, 4));
  const auto adaptive = row_filters(encode_png_gray16(w, h, coarse, PngContent::picture), std::size_t(w) * 2, h);
  EXPECT_GT(std::set<int>(adaptive.begin(), adaptive.end()).size(), 1u);  // libpng's choice per row
}

TEST(Png, EveryContentsFilterAndDeflateDecodeToTheSameSamples) {
  // A smooth ramp, runs of equal values and noise: every filter has rows to
  // work on and the run-length-only deflate has runs and non-runs.
  const int w = 53, h = 41;
  std::vector<std::uint16_t> v16(std::size_t(w) * h);
  std::vector<std::uint8_t> v8(v16.size()), rgb(v16.size() * 3);
  std::uint32_t noise = 12345;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t k = std::size_t(y) * w + std::size_t(x);
      noise = noise * 1664525u + 1013904223u;
      v16[k] = y < 14   ? std::uint16_t(x * 1000 + y * 37)
               : y < 28 ? std::uint16_t(x < 20 ? 0 : 65535)
                        : std::uint16_t(noise >> 16);
      v8[k] = std::uint8_t(v16[k] >> 8);
    }
  for (std::size_t k = 0; k < rgb.size(); ++k) rgb[k] = std::uint8_t(v16[k / 3] >> (k % 3 * 4));
  const auto dir = wstest::scratch("png_contents");
  std::set<std::vector<std::uint8_t>> distinct;
  for (PngContent c : {PngContent::picture, PngContent::smooth, PngContent::ramps, PngContent::levels,
                       PngContent::binary, PngContent::noisy}) {
    const auto e16 = encode_png_gray16(w, h, v16, c), e8 = encode_png_gray8(w, h, v8, c),
               e3 = encode_png_rgb8(w, h, rgb, c);
    distinct.insert(e16);
    write_file_atomic((dir / "16.png").string(), e16);
    write_file_atomic((dir / "8.png").string(), e8);
    write_file_atomic((dir / "3.png").string(), e3);
    const Image i16 = read_png((dir / "16.png").string()), i8 = read_png((dir / "8.png").string()),
                i3 = read_png((dir / "3.png").string());
    ASSERT_EQ(i16.values.size(), v16.size());
    EXPECT_TRUE(std::equal(v16.begin(), v16.end(), i16.values.begin())) << int(c);
    ASSERT_EQ(i8.values.size(), v8.size());
    EXPECT_TRUE(std::equal(v8.begin(), v8.end(), i8.values.begin())) << int(c);
    ASSERT_EQ(i3.values.size(), rgb.size());
    EXPECT_TRUE(std::equal(rgb.begin(), rgb.end(), i3.values.begin())) << int(c);
  }
  EXPECT_EQ(distinct.size(), 6u);  // each content is encoded its own way
  std::filesystem::remove_all(dir);
}
