// Bad input: every malformed spec is refused with the field's JSON path, what
// was expected and what was found.
#include <gtest/gtest.h>

#include "exporters/files.h"
#include "exporters/png.h"
#include "mesh/error.h"
#include "test_util.h"

using namespace worldsmith;

namespace {

const std::string kGood =
    R"({"size": 127, "biotopes": [{"name": "a", "noise": {"octaves": 3}}, {"name": "b", "noise": {"amplitude": 5}}],
  "layout": {"type": "random_voronoi", "count": 4}})";

// Replaces the first occurrence of `from` in kGood by `to`.
std::string edit(const std::string& from, const std::string& to, std::string base = kGood) {
  const auto at = base.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return base.replace(at, from.size(), to);
}

struct BadCase {
  const char* name;
  std::string json;
  std::string expect;  // a substring of the message
};

}  // namespace

TEST(Spec, GoodSpecAndDefaultWorldParse) {
  EXPECT_EQ(wstest::spec_error(kGood), "");
  const auto d = pipeline::default_world_spec();
  EXPECT_EQ(d.width, 2017);
  EXPECT_GE(d.biotopes.size(), 4u);
  EXPECT_EQ(d.layout.kind, terrain::LayoutKind::random_voronoi);
}

TEST(Spec, BadInputNamesTheFieldWhatWasExpectedAndWhatWasFound) {
  const std::vector<BadCase> cases = {
      {"octaves too many", edit(R"("octaves": 3)", R"("octaves": 40)"),
       "test.json: /biotopes/0/noise/octaves: expected an integer in 1..24, got 40"},
      {"octaves not integer", edit(R"("octaves": 3)", R"("octaves": 2.5)"),
       "/biotopes/0/noise/octaves: expected an integer in 1..24, got 2.5"},
      {"octaves string", edit(R"("octaves": 3)", R"("octaves": "3")"),
       "/biotopes/0/noise/octaves: expected an integer in 1..24, got \"3\""},
      {"unknown key with hint", edit(R"("octaves": 3)", R"("octave": 3)"),
       "/biotopes/0/noise/octave: unknown key (did you mean \"octaves\"?)"},
      {"unknown top-level key", edit(R"("size": 127)", R"("size": 127, "sise": 3)"),
       "/sise: unknown key (did you mean \"size\"?)"},
      {"non-UE size", edit(R"("size": 127)", R"("size": 2000)"), "/size: expected a valid UE landscape size"},
      {"non-UE size lists nearest", edit(R"("size": 127)", R"("size": 2000)"), "nearest valid to 2000: 1996 or 2003"},
      {"sides with different layouts", edit(R"("size": 127)", R"("size": [8, 16])"),
       "each side is valid alone, but not with the same"},
      {"seed beyond 64 bits", edit(R"("octaves": 3)", R"("octaves": 3, "seed": 18446744073709551615)"),
       "/biotopes/0/noise/seed: expected an integer (64-bit), got 18446744073709551615"},
      {"size too small", edit(R"("size": 127)", R"("size": 1)"), "/size: expected an integer in 2..1048576, got 1"},
      {"size negative", edit(R"("size": 127)", R"("size": -5)"), "/size: expected an integer"},
      {"size too large for memory", edit(R"("size": 127)", R"("size": 1000001)"), "which need about"},
      {"spacing zero", edit(R"("size": 127)", R"("size": 127, "spacing": 0)"),
       "/spacing: expected a number in 0.01..1000, got 0"},
      {"no biotopes",
       edit(R"("biotopes": [{"name": "a", "noise": {"octaves": 3}}, {"name": "b", "noise": {"amplitude": 5}}])",
            R"("biotopes": [])"),
       "/biotopes: expected a non-empty array of biotopes, got an array of 0"},
      {"biotopes not array",
       edit(R"("biotopes": [{"name": "a", "noise": {"octaves": 3}}, {"name": "b", "noise": {"amplitude": 5}}])",
            R"("biotopes": {})"),
       "/biotopes: expected a non-empty array of biotopes, got an object"},
      {"missing name", edit(R"("name": "a", )", ""), "/biotopes/0/name: expected a string, got nothing (required)"},
      {"duplicate name", edit(R"("name": "b")", R"("name": "a")"), "/biotopes/1/name: expected a unique name"},
      {"name with slash", edit(R"("name": "a")", R"("name": "a/b")"), "/biotopes/0/name: expected a name of letters"},
      {"missing noise", edit(R"(, "noise": {"amplitude": 5})", ""),
       "/biotopes/1/noise: expected a noise object or an array of them, got nothing"},
      {"unknown noise type", edit(R"("octaves": 3)", R"("octaves": 3, "type": "perlinn")"),
       "/biotopes/0/noise/type: expected one of \"perlin\""},
      {"noise type hint", edit(R"("octaves": 3)", R"("octaves": 3, "type": "perlinn")"), "(did you mean \"perlin\"?)"},
      {"bad modifier", edit(R"("octaves": 3)", R"("octaves": 3, "modifier": "turbulent")"),
       "(did you mean \"turbulence\"?)"},
      {"negative frequency", edit(R"("octaves": 3)", R"("octaves": 3, "frequency": -1)"),
       "/biotopes/0/noise/frequency: expected a number in 1e-07..10, got -1"},
      {"persistence NaN-like", edit(R"("octaves": 3)", R"("octaves": 3, "persistence": null)"),
       "/biotopes/0/noise/persistence: expected a number in 0..4, got null"},
      {"offset wrong shape", edit(R"("octaves": 3)", R"("octaves": 3, "offset": [1])"),
       "/biotopes/0/noise/offset: expected an array of 2 numbers"},
      {"cutoff above inverted", edit(R"("octaves": 3)", R"("octaves": 3, "cutoff": 5, "inverted_cutoff": 1)"),
       "/biotopes/0/noise/inverted_cutoff: expected a number >= cutoff"},
      {"override octave out of range",
       edit(R"("octaves": 3)", R"("octaves": 3, "octave_overrides": [{"octave": 3, "amplitude": 1}])"),
       "/biotopes/0/noise/octave_overrides/0/octave: expected an integer in 0..2, got 3"},
      {"warp missing amplitude", edit(R"("octaves": 3)", R"("octaves": 3, "domain_warp": {"frequency": 0.1})"),
       "/biotopes/0/noise/domain_warp/amplitude: expected a number in 0..100000, got nothing (required)"},
      {"bad colour", edit(R"("name": "a")", R"("name": "a", "color": "green")"),
       "/biotopes/0/color: expected a colour \"#rrggbb\""},
      {"layout type unknown", edit(R"("type": "random_voronoi")", R"("type": "voronoi")"),
       "/layout/type: expected one of"},
      {"layout count zero", edit(R"("count": 4)", R"("count": 0)"),
       "/layout/count: expected an integer in 1..4096, got 0"},
      {"manual site unknown biotope",
       edit(R"("type": "random_voronoi", "count": 4)",
            R"("type": "manual_voronoi", "sites": [{"x": 1, "y": 2, "biotope": "aa"}])"),
       "/layout/sites/0/biotope: expected the name of a biotope, got \"aa\" (did you mean \"a\"?)"},
      {"manual site outside world",
       edit(R"("type": "random_voronoi", "count": 4)",
            R"("type": "manual_voronoi", "sites": [{"x": 500, "y": 2, "biotope": "a"}])"),
       "/layout/sites/0/x: expected a number in 0..126, got 500"},
      {"tile grid ragged",
       edit(R"("type": "random_voronoi", "count": 4)", R"("type": "tile_grid", "tiles": [["a", "b"], ["a"]])"),
       "/layout/tiles/1: expected a row of 2 biotope names"},
      {"mask missing file",
       edit(R"("type": "random_voronoi", "count": 4)", R"("type": "mask", "image": "nope.png", "values": {"0": "a"})"),
       "/layout/image: nope.png: cannot open for reading"},
      {"mask bad value key",
       edit(R"("type": "random_voronoi", "count": 4)",
            R"("type": "mask", "image": "nope.png", "values": {"300": "a"})"),
       "/layout/values/300: expected a pixel value key \"0\"..\"255\""},
      {"climate without climate points", edit(R"("type": "random_voronoi", "count": 4)", R"("type": "climate")"),
       "/biotopes/0/climate: expected {temperature_c, moisture} with a climate layout"},
      {"border warp on a climate layout",
       edit(R"("type": "random_voronoi", "count": 4)", R"("type": "climate", "border_warp": {"amplitude": 5})"),
       "/layout/border_warp: applies to random_voronoi, manual_voronoi and tile_grid layouts only"},
      {"count on a tile grid",
       edit(R"("type": "random_voronoi", "count": 4)", R"("type": "tile_grid", "tiles": [["a", "b"]], "count": 4)"),
       "/layout/count: applies to random_voronoi layouts only"},
      {"layout key of no kind", edit(R"("count": 4)", R"("count": 4, "sead": 1)"),
       "/layout/sead: unknown key (did you mean \"seed\"?)"},
      {"layout without type", edit(R"("type": "random_voronoi", "count": 4)", R"("count": 4)"),
       "/layout/type: expected a layout type, got nothing (required)"},
      {"blend width negative", edit(R"("layout")", R"("blend": {"width": -3}, "layout")"),
       "/blend/width: expected a number in 0..100000, got -3"},
      {"gaussian even kernel", edit(R"("layout")", R"("blend": {"mode": "gaussian", "kernel": 4}, "layout")"),
       "/blend/kernel: expected an odd kernel size, got 4"},
      {"blend mode unknown", edit(R"("layout")", R"("blend": {"mode": "smoothe"}, "layout")"),
       "(did you mean \"smooth\"?)"},
      {"base heightmap missing range", edit(R"("layout")", R"("base_heightmap": {"path": "x.png"}, "layout")"),
       "/base_heightmap/range_m: expected an array of 2 numbers, got nothing (required)"},
      {"base heightmap inverted range",
       edit(R"("layout")", R"("base_heightmap": {"path": "x.png", "range_m": [5, 1]}, "layout")"),
       "/base_heightmap/range_m: expected [min, max] with max > min"},
      {"tiles that do not fit", edit(R"("layout")", R"("export": {"landscape": {"tiles": [3, 3]}}, "layout")"),
       "/export/landscape/tiles: expected tile counts whose equal tiles cover a valid UE landscape size"},
      {"preview too big", edit(R"("layout")", R"("export": {"preview": {"max_size": 4096}}, "layout")"),
       "/export/preview/max_size: expected an integer in 16..2048, got 4096"},
      {"mesh lods not an array", edit(R"("layout")", R"("export": {"meshes": {"lods": 1}}, "layout")"),
       "/export/meshes/lods: expected an array of 1 to 8 LODs"},
      {"mesh lod error zero", edit(R"("layout")", R"("export": {"meshes": {"lods": [0.5, 0]}}, "layout")"),
       "/export/meshes/lods/1: expected a maximum error in metres"},
      {"mesh lod both",
       edit(R"("layout")", R"("export": {"meshes": {"lods": [{"max_error": 1, "max_triangles": 9}]}}, "layout")"),
       "/export/meshes/lods/0: expected exactly one of"},
      {"mesh lod typo", edit(R"("layout")", R"("export": {"meshes": {"lods": [{"max_eror": 1}]}}, "layout")"),
       "/export/meshes/lods/0/max_eror: unknown key (did you mean \"max_error\"?)"},
      {"mesh budget too small",
       edit(R"("layout")", R"("export": {"meshes": {"tile_quads": 16, "lods": [{"max_triangles": 10}]}}, "layout")"),
       "/export/meshes/lods/0/max_triangles: expected at least 128 (2 per tile, 64 tiles), got 10"},
      {"mesh tile quads", edit(R"("layout")", R"("export": {"meshes": {"tile_quads": 0}}, "layout")"),
       "/export/meshes/tile_quads: expected an integer in 1..8192, got 0"},
      {"mesh skirt", edit(R"("layout")", R"("export": {"meshes": {"skirt_depth": -1}}, "layout")"),
       "/export/meshes/skirt_depth: expected a number in 0..10000, got -1"},
      {"mesh draco", edit(R"("layout")", R"("export": {"meshes": {"draco": "yes"}}, "layout")"),
       "/export/meshes/draco: expected true or false, got \"yes\""},
      {"root not object", "[1, 2]", "test.json: /: expected an object, got an array of 2"},
      {"invalid JSON", "{\"size\": 127,\n  \"biotopes\": [}", "test.json:2:16: invalid JSON"},
      {"trailing garbage", kGood + " x", "invalid JSON"},
  };
  EXPECT_GE(cases.size(), 25u);
  for (const auto& c : cases) {
    const std::string msg = wstest::spec_error(c.json);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << "\n  wanted: " << c.expect << "\n  got:    " << msg;
  }
}

TEST(Spec, EveryProblemIsReportedAtOnce) {
  const std::string msg = wstest::spec_error(edit(R"("octaves": 3)", R"("octaves": 99, "frequency": -2, "colour": 1)"));
  EXPECT_NE(msg.find("/biotopes/0/noise/octaves"), std::string::npos);
  EXPECT_NE(msg.find("/biotopes/0/noise/frequency"), std::string::npos);
  EXPECT_NE(msg.find("/biotopes/0/noise/colour: unknown key"), std::string::npos);
}

TEST(Spec, ImagesAreCheckedAtValidation) {
  const auto dir = wstest::scratch("images");
  wstest::write_file(dir / "corrupt.png", "\x89PNG\r\n\x1a\nthis is not a png at all");
  wstest::write_file(dir / "text.png", "hello");
  std::vector<std::uint8_t> grey8(127 * 127, 7);
  exporters::write_file_atomic((dir / "grey8.png").string(), exporters::encode_png_gray8(127, 127, grey8));
  std::vector<std::uint8_t> rgb(16 * 16 * 3, 7);
  exporters::write_file_atomic((dir / "rgb.png").string(), exporters::encode_png_rgb8(16, 16, rgb));
  wstest::write_file(dir / "odd.r16", std::string(7, 'x'));
  auto base = [&](const std::string& file) {
    return edit(R"("layout")", R"("base_heightmap": {"path": ")" + file + R"(", "range_m": [0, 100]}, "layout")");
  };
  auto mask = [&](const std::string& file, const std::string& values = R"({"7": "a"})") {
    return edit(R"("type": "random_voronoi", "count": 4)",
                R"("type": "mask", "image": ")" + file + R"(", "values": )" + values);
  };
  EXPECT_NE(wstest::spec_error(base("grey8.png"), dir.string())
                .find("/base_heightmap/path: " + (dir / "grey8.png").string() +
                      ": expected a 16-bit grayscale PNG, got 8-bit"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(base("corrupt.png"), dir.string()).find("corrupt PNG"), std::string::npos);
  EXPECT_NE(wstest::spec_error(base("text.png"), dir.string()).find("expected a PNG file"), std::string::npos);
  EXPECT_NE(wstest::spec_error(base("odd.r16"), dir.string())
                .find("expected a square 16-bit little-endian .r16 heightmap, got 7 bytes"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(mask("rgb.png"), dir.string())
                .find("expected an 8-bit grayscale or indexed PNG, got 8-bit with 3 channel(s)"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(mask("grey8.png", R"({"8": "a"})"), dir.string())
                .find("the mask uses pixel value 7 that is not mapped"),
            std::string::npos);
  EXPECT_EQ(wstest::spec_error(mask("grey8.png"), dir.string()), "");
  std::filesystem::remove_all(dir);
}

// ---- scatter ----

namespace {

const std::string kWorld =
    R"({"size": 127, "biotopes": [{"name": "hills", "noise": {"octaves": 3}}, {"name": "mountains", "noise": {"amplitude": 5}}])";

// kWorld with a scatter section: `species` is the inside of the species array, `extra` more keys of the section.
std::string with_species(const std::string& species, const std::string& extra = "") {
  return kWorld + R"(, "scatter": {)" + extra + R"("species": [)" + species + "]}}";
}

const std::string kPine = R"({"name": "pine", "asset": "builtin:tree", "biotopes": ["hills"], "density": 40})";

// One species: kPine with `from` replaced by `to`.
std::string pine(const std::string& from, const std::string& to) { return with_species(edit(from, to, kPine)); }

}  // namespace

TEST(SpecScatter, AbsentOrEmptySectionMeansNoSpecies) {
  const auto w = wstest::spec_from(kWorld + "}");
  EXPECT_TRUE(w.scatter.species.empty());
  EXPECT_FALSE(w.scatter.write_rejected);
  EXPECT_EQ(wstest::spec_error(kWorld + R"(, "scatter": {}})"), "");
  EXPECT_EQ(wstest::spec_error(with_species("")), "");
}

TEST(SpecScatter, DefaultsOfAMinimalSpecies) {
  const auto w = wstest::spec_from(with_species(kPine));
  ASSERT_EQ(w.scatter.species.size(), 1u);
  const pipeline::SpeciesSpec& s = w.scatter.species[0];
  EXPECT_EQ(s.name, "pine");
  EXPECT_EQ(s.asset, "builtin:tree");
  EXPECT_EQ(s.asset_path, "");
  EXPECT_EQ(s.collision, "");
  EXPECT_EQ(s.collision_path, "");
  ASSERT_EQ(s.biotopes.size(), 1u);
  EXPECT_EQ(s.biotopes[0], (std::pair<int, double>{0, 1.0}));
  EXPECT_EQ(s.density, 40.0);
  EXPECT_FALSE(s.count);
  EXPECT_FALSE(s.density_noise);
  EXPECT_EQ(s.density_mask, "");
  EXPECT_EQ(s.density_mask_raster.width, 0);
  EXPECT_EQ(s.rules.spacing, 1.0);
  EXPECT_EQ(s.rules.spacing_others, 0.0);
  EXPECT_EQ(s.rules.slope_deg.min, 0.0);
  EXPECT_EQ(s.rules.slope_deg.max, 90.0);
  EXPECT_EQ(s.rules.altitude.min, -1e300);
  EXPECT_EQ(s.rules.altitude.max, 1e300);
  EXPECT_EQ(s.rules.relative_height.min, -1e300);
  EXPECT_EQ(s.rules.relative_height.max, 1e300);
  EXPECT_EQ(s.rules.relative_radius, 50.0);
  EXPECT_EQ(s.rules.road_distance.min, 0.0);
  EXPECT_EQ(s.rules.road_distance.max, 1e300);
  EXPECT_EQ(s.rules.priority, 0);
  EXPECT_EQ(s.rules.priority_radius, 0.0);
  EXPECT_EQ(s.rules.yaw_deg.min, 0.0);
  EXPECT_EQ(s.rules.yaw_deg.max, 360.0);
  EXPECT_EQ(s.rules.align, 0.0);
  EXPECT_EQ(s.rules.scale.min, 1.0);
  EXPECT_EQ(s.rules.scale.max, 1.0);
  EXPECT_EQ(s.seed, 0);
  EXPECT_TRUE(s.rules.collide);
  EXPECT_TRUE(w.inputs.empty());  // built-ins are not files
}

TEST(SpecScatter, FullSpeciesParsesEveryField) {
  const auto dir = wstest::scratch("scatter-full");
  wstest::write_file(dir / "pine.glb", "glTF: not checked here, only read and hashed");
  wstest::write_file(dir / "assets" / "pine_collision.GLTF", "{}");
  const std::vector<std::uint8_t> mask8{0, 255, 128, 1, 2, 3};  // 3 x 2, north row first
  exporters::write_file_atomic((dir / "forest.png").string(), exporters::encode_png_gray8(3, 2, mask8));
  const std::string full = R"({"name": "pine", "asset": "pine.glb", "collision": "assets/pine_collision.GLTF",
      "biotopes": {"mountains": 0.5, "hills": 1.0}, "density": 12.5,
      "density_noise": {"type": "simplex", "octaves": 2, "amplitude": 0.3, "frequency": 0.02, "seed": 3},
      "density_mask": "forest.png", "spacing": 4, "spacing_others": 1.5, "slope": [0, 30], "altitude": [10, 400],
      "relative_height": [-5, null], "relative_radius": 60, "road_distance": [2, null], "priority": 3,
      "priority_radius": 2.5, "yaw": [-90, 90], "align": 0.25, "scale": [0.8, 1.2], "seed": -7, "collide": false})";
  const std::string rock = R"({"name": "rock-1_b", "asset": "builtin:rock", "collision": "pine.glb",
      "biotopes": ["mountains", "hills"], "count": 500, "altitude": [null, 20], "road_distance": [-3, 8]})";
  const auto w = wstest::spec_from(with_species(full + ", " + rock, R"("write_rejected": true, )"), dir.string());
  EXPECT_TRUE(w.scatter.write_rejected);
  ASSERT_EQ(w.scatter.species.size(), 2u);

  const pipeline::SpeciesSpec& s = w.scatter.species[0];
  EXPECT_EQ(s.name, "pine");
  EXPECT_EQ(s.asset, "pine.glb");
  EXPECT_EQ(s.asset_path, (dir / "pine.glb").string());
  EXPECT_EQ(s.collision, "assets/pine_collision.GLTF");
  EXPECT_EQ(s.collision_path, (dir / "assets/pine_collision.GLTF").string());
  // In the order of /biotopes, whatever order the object lists them in.
  EXPECT_EQ(s.biotopes, (std::vector<std::pair<int, double>>{{0, 1.0}, {1, 0.5}}));
  EXPECT_EQ(s.density, 12.5);
  EXPECT_FALSE(s.count);
  ASSERT_TRUE(s.density_noise);
  EXPECT_EQ(s.density_noise->basis, terrain::NoiseBasis::simplex);
  EXPECT_EQ(s.density_noise->octaves, 2);
  EXPECT_EQ(s.density_noise->amplitude, 0.3);
  EXPECT_EQ(s.density_noise->frequency, 0.02);
  EXPECT_EQ(s.density_noise->seed, 3);
  EXPECT_EQ(s.density_mask, "forest.png");
  EXPECT_EQ(s.density_mask_path, (dir / "forest.png").string());
  ASSERT_EQ(s.density_mask_raster.width, 3);
  ASSERT_EQ(s.density_mask_raster.height, 2);
  EXPECT_EQ(s.density_mask_raster.at(0, 0), 0);
  EXPECT_EQ(s.density_mask_raster.at(1, 0), 65535);  // 8-bit values are scaled to 0..65535
  EXPECT_EQ(s.density_mask_raster.at(2, 0), 128 * 257);
  EXPECT_EQ(s.density_mask_raster.at(0, 1), 257);
  EXPECT_EQ(s.rules.spacing, 4.0);
  EXPECT_EQ(s.rules.spacing_others, 1.5);
  EXPECT_EQ(s.rules.slope_deg.min, 0.0);
  EXPECT_EQ(s.rules.slope_deg.max, 30.0);
  EXPECT_EQ(s.rules.altitude.min, 10.0);
  EXPECT_EQ(s.rules.altitude.max, 400.0);
  EXPECT_EQ(s.rules.relative_height.min, -5.0);
  EXPECT_EQ(s.rules.relative_height.max, 1e300);
  EXPECT_EQ(s.rules.relative_radius, 60.0);
  EXPECT_EQ(s.rules.road_distance.min, 2.0);
  EXPECT_EQ(s.rules.road_distance.max, 1e300);
  EXPECT_EQ(s.rules.priority, 3);
  EXPECT_EQ(s.rules.priority_radius, 2.5);
  EXPECT_EQ(s.rules.yaw_deg.min, -90.0);
  EXPECT_EQ(s.rules.yaw_deg.max, 90.0);
  EXPECT_EQ(s.rules.align, 0.25);
  EXPECT_EQ(s.rules.scale.min, 0.8);
  EXPECT_EQ(s.rules.scale.max, 1.2);
  EXPECT_EQ(s.seed, -7);
  EXPECT_FALSE(s.rules.collide);

  const pipeline::SpeciesSpec& r = w.scatter.species[1];
  EXPECT_EQ(r.name, "rock-1_b");
  EXPECT_EQ(r.asset, "builtin:rock");
  EXPECT_EQ(r.asset_path, "");
  EXPECT_EQ(r.collision_path, (dir / "pine.glb").string());
  EXPECT_EQ(r.biotopes, (std::vector<std::pair<int, double>>{{0, 1.0}, {1, 1.0}}));
  ASSERT_TRUE(r.count);
  EXPECT_EQ(*r.count, 500);
  EXPECT_EQ(r.density, 0.0);
  EXPECT_EQ(r.rules.altitude.min, -1e300);
  EXPECT_EQ(r.rules.altitude.max, 20.0);
  EXPECT_EQ(r.rules.road_distance.min, -3.0);
  EXPECT_EQ(r.rules.road_distance.max, 8.0);

  // Every referenced file once (pine.glb is named twice), as written, with its sha256.
  ASSERT_EQ(w.inputs.size(), 3u);
  EXPECT_EQ(w.inputs[0].path, "pine.glb");
  EXPECT_EQ(w.inputs[0].sha256, exporters::file_sha256_hex((dir / "pine.glb").string()));
  EXPECT_EQ(w.inputs[1].path, "assets/pine_collision.GLTF");
  EXPECT_EQ(w.inputs[1].sha256, exporters::file_sha256_hex((dir / "assets/pine_collision.GLTF").string()));
  EXPECT_EQ(w.inputs[2].path, "forest.png");
  EXPECT_EQ(w.inputs[2].sha256, exporters::file_sha256_hex((dir / "forest.png").string()));
  std::filesystem::remove_all(dir);
}

TEST(SpecScatter, DensityMasksAre8Or16BitGrayscale) {
  const auto dir = wstest::scratch("scatter-masks");
  const std::vector<std::uint16_t> v16{0, 1, 40000, 65535};
  exporters::write_file_atomic((dir / "m16.png").string(), exporters::encode_png_gray16(2, 2, v16));
  const std::vector<std::uint8_t> rgb(2 * 2 * 3, 9);
  exporters::write_file_atomic((dir / "rgb.png").string(), exporters::encode_png_rgb8(2, 2, rgb));
  const auto w =
      wstest::spec_from(pine(R"("density": 40)", R"("density": 40, "density_mask": "m16.png")"), dir.string());
  const auto& m = w.scatter.species.at(0).density_mask_raster;
  ASSERT_EQ(m.width, 2);
  ASSERT_EQ(m.height, 2);
  EXPECT_EQ(m.at(0, 0), 0);
  EXPECT_EQ(m.at(1, 0), 1);  // 16-bit values as they are
  EXPECT_EQ(m.at(0, 1), 40000);
  EXPECT_EQ(m.at(1, 1), 65535);
  ASSERT_EQ(w.inputs.size(), 1u);
  EXPECT_EQ(w.inputs[0].path, "m16.png");
  const std::string msg =
      wstest::spec_error(pine(R"("density": 40)", R"("density": 40, "density_mask": "rgb.png")"), dir.string());
  EXPECT_NE(msg.find("/scatter/species/0/density_mask: " + (dir / "rgb.png").string() +
                     ": expected an 8- or 16-bit grayscale PNG, got 8-bit with 3 channel(s)"),
            std::string::npos)
      << msg;
  std::filesystem::remove_all(dir);
}

TEST(SpecScatter, TheSpecHashCoversScatter) {
  const auto a = wstest::spec_from(with_species(kPine));
  const auto b = wstest::spec_from(pine(R"("density": 40)", R"("density": 40, "seed": 1)"));
  const auto c = wstest::spec_from(kWorld + "}");
  EXPECT_NE(a.normalised_json.find(R"("scatter":{"species":[{"asset":"builtin:tree")"), std::string::npos)
      << a.normalised_json;
  EXPECT_NE(a.normalised_json, b.normalised_json);
  EXPECT_NE(a.normalised_json, c.normalised_json);
}

TEST(SpecScatter, BadSpeciesAreRefusedNamingTheField) {
  const auto dir = wstest::scratch("scatter-bad");
  wstest::write_file(dir / "pine.glb", "x");
  std::filesystem::create_directories(dir / "folder.glb");
  const std::string d = dir.string();
  const std::string p = "test.json: /scatter/species/0/";
  const std::vector<BadCase> cases = {
      {"unknown biotope", pine(R"(["hills"])", R"(["hils"])"),
       p + "biotopes/0: expected the name of a biotope, got \"hils\" (did you mean \"hills\"?)"},
      {"unknown biotope in an object", pine(R"(["hills"])", R"({"mountain": 0.5})"),
       p + "biotopes/mountain: expected the name of a biotope, got \"mountain\" (did you mean \"mountains\"?)"},
      {"factor above 1", pine(R"(["hills"])", R"({"hills": 1.5})"),
       p + "biotopes/hills: expected a density factor in 0..1, got 1.5"},
      {"factor not a number", pine(R"(["hills"])", R"({"hills": "all"})"),
       p + "biotopes/hills: expected a density factor in 0..1, got \"all\""},
      {"biotope twice", pine(R"(["hills"])", R"(["hills", "hills"])"),
       p + "biotopes/1: expected each biotope once, got \"hills\" twice"},
      {"no biotopes", pine(R"(["hills"])", "[]"),
       p + "biotopes: expected a non-empty array of biotope names or an object"},
      {"biotopes missing", pine(R"("biotopes": ["hills"], )", ""),
       p + "biotopes: expected a non-empty array of biotope names or an object {biotope: factor in 0..1}, got nothing "
           "(required)"},
      {"density negative", pine(R"("density": 40)", R"("density": -1)"),
       p + "density: expected a number in 0..1000000, got -1"},
      {"density beyond double range", pine(R"("density": 40)", R"("density": 1e999)"),
       "test.json:1:227: invalid JSON at /scatter/species/0/density: number overflow parsing '1e999'"},
      {"density and count", pine(R"("density": 40)", R"("density": 40, "count": 10)"),
       "test.json: /scatter/species/0: expected \"density\" (instances per hectare) or \"count\" (instances in the "
       "world), not both"},
      {"neither density nor count", pine(R"(, "density": 40)", ""),
       "test.json: /scatter/species/0: expected \"density\" (instances per hectare) or \"count\" (instances in the "
       "world), got neither"},
      {"count negative", pine(R"("density": 40)", R"("count": -5)"),
       p + "count: expected an integer in 0..1000000000, got -5"},
      {"count fractional", pine(R"("density": 40)", R"("count": 2.5)"),
       p + "count: expected an integer in 0..1000000000, got 2.5"},
      {"spacing zero", pine(R"("density": 40)", R"("density": 40, "spacing": 0)"),
       p + "spacing: expected a number > 0 and <= 10000, got 0"},
      {"spacing negative", pine(R"("density": 40)", R"("density": 40, "spacing": -1)"),
       p + "spacing: expected a number > 0 and <= 10000, got -1"},
      {"spacing_others negative", pine(R"("density": 40)", R"("density": 40, "spacing_others": -1)"),
       p + "spacing_others: expected a number in 0..10000, got -1"},
      {"unknown builtin", pine("builtin:tree", "builtin:tre"),
       p + "asset: expected one of the built-in assets \"builtin:tree\", \"builtin:rock\", \"builtin:bush\", "
           "\"builtin:grass\", got \"builtin:tre\" (did you mean \"builtin:tree\"?)"},
      {"misspelt builtin prefix", pine("builtin:tree", "bultin:tree"),
       p + "asset: expected \"builtin:<name>\" (tree, rock, bush, grass) or a .glb/.gltf file, got \"bultin:tree\" "
           "(did you mean \"builtin:tree\"?)"},
      {"asset of another format", pine("builtin:tree", "pine.obj"),
       p + "asset: expected \"builtin:<name>\" (tree, rock, bush, grass) or a .glb/.gltf file, got \"pine.obj\""},
      {"asset missing", pine(R"("asset": "builtin:tree", )", ""),
       p + "asset: expected \"builtin:<name>\" (tree, rock, bush, grass) or a .glb/.gltf file, got nothing (required)"},
      {"asset empty", pine("builtin:tree", ""),
       p + "asset: expected \"builtin:<name>\" (tree, rock, bush, grass) or a .glb/.gltf file, got \"\""},
      {"asset file missing", pine("builtin:tree", "nope.glb"),
       p + "asset: " + (dir / "nope.glb").string() + ": cannot open for reading (no such file)"},
      {"asset is a folder", pine("builtin:tree", "folder.glb"),
       p + "asset: " + (dir / "folder.glb").string() + ": expected a regular file, got a directory"},
      {"collision file missing", pine(R"("density": 40)", R"("density": 40, "collision": "gone.gltf")"),
       p + "collision: " + (dir / "gone.gltf").string() + ": cannot open for reading (no such file)"},
      {"collision unknown builtin", pine(R"("density": 40)", R"("density": 40, "collision": "builtin:rok")"),
       p + "collision: expected one of the built-in assets"},
      {"collision not a string", pine(R"("density": 40)", R"("density": 40, "collision": 3)"),
       p + "collision: expected \"builtin:<name>\""},
      {"interval min above max", pine(R"("density": 40)", R"("density": 40, "altitude": [400, 10])"),
       p + "altitude: expected [min, max] with min <= max, got [400,10]"},
      {"interval of one", pine(R"("density": 40)", R"("density": 40, "slope": [10])"),
       p + "slope: expected [min, max] of numbers in 0..90, got [10]"},
      {"interval of three", pine(R"("density": 40)", R"("density": 40, "relative_height": [1, 2, 3])"),
       p + "relative_height: expected [min, max] of numbers in -1000000..1000000 or null (unbounded), got [1,2,3]"},
      {"interval not an array", pine(R"("density": 40)", R"("density": 40, "road_distance": 5)"),
       p + "road_distance: expected [min, max] of numbers in -1000000..1000000 or null (unbounded), got 5"},
      {"interval of a string", pine(R"("density": 40)", R"("density": 40, "yaw": ["a", 90])"),
       p + "yaw: expected [min, max] of numbers in -720..720, got [\"a\",90]"},
      {"null end where not allowed", pine(R"("density": 40)", R"("density": 40, "slope": [null, 30])"),
       p + "slope: expected [min, max] of numbers in 0..90, got [null,30]"},
      {"road distance inverted", pine(R"("density": 40)", R"("density": 40, "road_distance": [5, 2])"),
       p + "road_distance: expected [min, max] with min <= max, got [5,2]"},
      {"slope above 90", pine(R"("density": 40)", R"("density": 40, "slope": [0, 100])"),
       p + "slope: expected [min, max] of numbers in 0..90, got [0,100]"},
      {"slope negative", pine(R"("density": 40)", R"("density": 40, "slope": [-5, 30])"),
       p + "slope: expected [min, max] of numbers in 0..90, got [-5,30]"},
      {"align above 1", pine(R"("density": 40)", R"("density": 40, "align": 1.5)"),
       p + "align: expected a number in 0..1, got 1.5"},
      {"align negative", pine(R"("density": 40)", R"("density": 40, "align": -0.1)"),
       p + "align: expected a number in 0..1, got -0.1"},
      {"scale zero", pine(R"("density": 40)", R"("density": 40, "scale": [0, 1])"),
       p + "scale: expected [min, max] of numbers > 0 and <= 1000, got [0,1]"},
      {"scale negative", pine(R"("density": 40)", R"("density": 40, "scale": [-1, -0.5])"),
       p + "scale: expected [min, max] of numbers > 0 and <= 1000, got [-1,-0.5]"},
      {"scale inverted", pine(R"("density": 40)", R"("density": 40, "scale": [1.2, 0.8])"),
       p + "scale: expected [min, max] with min <= max, got [1.2,0.8]"},
      {"relative radius zero", pine(R"("density": 40)", R"("density": 40, "relative_radius": 0)"),
       p + "relative_radius: expected a number > 0 and <= 10000, got 0"},
      {"priority fractional", pine(R"("density": 40)", R"("density": 40, "priority": 1.5)"),
       p + "priority: expected an integer in -1000000..1000000, got 1.5"},
      {"priority radius negative", pine(R"("density": 40)", R"("density": 40, "priority_radius": -2)"),
       p + "priority_radius: expected a number in 0..10000, got -2"},
      {"seed beyond 64 bits", pine(R"("density": 40)", R"("density": 40, "seed": 18446744073709551615)"),
       p + "seed: expected an integer (64-bit), got 18446744073709551615"},
      {"collide not a bool", pine(R"("density": 40)", R"("density": 40, "collide": "no")"),
       p + "collide: expected true or false, got \"no\""},
      {"density noise checked like biotope noise",
       pine(R"("density": 40)", R"("density": 40, "density_noise": {"octaves": 40})"),
       p + "density_noise/octaves: expected an integer in 1..24, got 40"},
      {"density noise typo", pine(R"("density": 40)", R"("density": 40, "density_noise": {"frequncy": 0.1})"),
       p + "density_noise/frequncy: unknown key (did you mean \"frequency\"?)"},
      {"density mask missing", pine(R"("density": 40)", R"("density": 40, "density_mask": "nope.png")"),
       p + "density_mask: " + (dir / "nope.png").string() + ": cannot open for reading"},
      {"density mask empty", pine(R"("density": 40)", R"("density": 40, "density_mask": "")"),
       p + "density_mask: expected a non-empty string, got \"\""},
      {"duplicate species names", with_species(kPine + ", " + kPine),
       "test.json: /scatter/species/1/name: expected a unique name, got \"pine\" twice"},
      {"name with a space", pine(R"("name": "pine")", R"("name": "pine tree")"),
       p + "name: expected a name of letters, digits, '_' and '-' (it names a glTF node and a CSV value), got \"pine "
           "tree\""},
      {"name with a comma", pine(R"("name": "pine")", R"("name": "a,b")"),
       p + "name: expected a name of letters, digits, '_' and '-'"},
      {"name empty", pine(R"("name": "pine")", R"("name": "")"), p + "name: expected a non-empty string, got \"\""},
      {"name missing", pine(R"("name": "pine", )", ""), p + "name: expected a string, got nothing (required)"},
      {"unknown species key", pine(R"("density": 40)", R"("density": 40, "spacng": 3)"),
       p + "spacng: unknown key (did you mean \"spacing\"?)"},
      {"unknown scatter key", with_species(kPine, R"("write_rejcted": true, )"),
       "test.json: /scatter/write_rejcted: unknown key (did you mean \"write_rejected\"?)"},
      {"write_rejected not a bool", with_species(kPine, R"("write_rejected": 1, )"),
       "test.json: /scatter/write_rejected: expected true or false, got 1"},
      {"species not an array", kWorld + R"(, "scatter": {"species": {}}})",
       "test.json: /scatter/species: expected an array of species, got an object"},
      {"species not an object", with_species("3"), "test.json: /scatter/species/0: expected an object, got 3"},
      {"scatter not an object", kWorld + R"(, "scatter": []})",
       "test.json: /scatter: expected an object, got an array of 0"},
  };
  for (const auto& c : cases) {
    const std::string msg = wstest::spec_error(c.json, d);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << "\n  wanted: " << c.expect << "\n  got:    " << msg;
  }
  // The good species itself, with a file asset, is valid: the cases fail for their one edit.
  EXPECT_EQ(wstest::spec_error(pine("builtin:tree", "pine.glb"), d), "");
  EXPECT_EQ(wstest::spec_error(with_species(kPine), d), "");
  std::filesystem::remove_all(dir);
}

TEST(SpecScatter, EveryScatterProblemIsReportedAtOnce) {
  const std::string msg =
      wstest::spec_error(pine(R"("density": 40)", R"("density": -1, "spacing": 0, "slope": [40, 10], "colide": true)"));
  EXPECT_NE(msg.find("/scatter/species/0/density: "), std::string::npos) << msg;
  EXPECT_NE(msg.find("/scatter/species/0/spacing: "), std::string::npos) << msg;
  EXPECT_NE(msg.find("/scatter/species/0/slope: "), std::string::npos) << msg;
  EXPECT_NE(msg.find("/scatter/species/0/colide: unknown key (did you mean \"collide\"?)"), std::string::npos) << msg;
}

TEST(Spec, ErosionPresetsGiveTheirValuesAndYieldToKeysBesideThem) {
  const std::string world = R"({"size": 127, "biotopes": [{"name": "a", "noise": {}}], "erosion": )";
  const auto carved = wstest::spec_from(world + R"({"preset": "carved_valleys"}})");
  ASSERT_TRUE(carved.erosion);
  EXPECT_EQ(carved.erosion->steps, 60);
  EXPECT_EQ(carved.erosion->stream_power, 0.02);
  const auto mine = wstest::spec_from(world + R"({"preset": "carved_valleys", "steps": 5}})");
  EXPECT_EQ(mine.erosion->steps, 5);
  EXPECT_EQ(mine.erosion->stream_power, 0.02);
  const auto graded = wstest::spec_from(world + R"({"preset": "graded_ranges"}})");
  EXPECT_EQ(graded.erosion->uplift, 2.0);
  EXPECT_EQ(graded.erosion->base_uplift, 0.3);
  EXPECT_EQ(graded.erosion->stream_power, 1.0);
  const auto plain = wstest::spec_from(world + "{}}");
  EXPECT_EQ(plain.erosion->steps, 40);
  EXPECT_EQ(plain.erosion->stream_power, 0.01);
  EXPECT_NE(wstest::spec_error(world + R"({"preset": "carved"}})").find("/erosion/preset: expected one of"),
            std::string::npos);
}
