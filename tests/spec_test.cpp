// Bad input: every malformed spec is refused with the field's JSON path, what
// was expected and what was found.
#include <gtest/gtest.h>

#include "exporters/files.h"
#include "exporters/png.h"
#include "mesh/error.h"
#include "test_util.h"

using namespace worldsmith;

namespace {

const std::string kGood = R"({"size": 127, "biotopes": [{"name": "a", "noise": {"octaves": 3}}, {"name": "b", "noise": {"amplitude": 5}}],
  "layout": {"type": "random_voronoi", "count": 4}})";

// Replaces the first occurrence of `from` in kGood by `to`.
std::string edit(const std::string& from, const std::string& to, std::string base = kGood) {
  const auto at = base.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return base.replace(at, from.size(), to);
}

std::string error_of(const std::string& json, const std::string& dir = ".") {
  try {
    wstest::spec_from(json, dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

struct BadCase {
  const char* name;
  std::string json;
  std::string expect;  // a substring of the message
};

}  // namespace

TEST(Spec, GoodSpecAndDefaultWorldParse) {
  EXPECT_EQ(error_of(kGood), "");
  const auto d = pipeline::default_world_spec();
  EXPECT_EQ(d.width, 2017);
  EXPECT_GE(d.biotopes.size(), 4u);
  EXPECT_EQ(d.layout.kind, pipeline::LayoutKind::random_voronoi);
}

TEST(Spec, BadInputNamesTheFieldWhatWasExpectedAndWhatWasFound) {
  const std::vector<BadCase> cases = {
      {"octaves too many", edit(R"("octaves": 3)", R"("octaves": 40)"),
       "test.json: /biotopes/0/noise/octaves: expected an integer in 1..24, got 40"},
      {"octaves not integer", edit(R"("octaves": 3)", R"("octaves": 2.5)"), "/biotopes/0/noise/octaves: expected an integer in 1..24, got 2.5"},
      {"octaves string", edit(R"("octaves": 3)", R"("octaves": "3")"), "/biotopes/0/noise/octaves: expected an integer in 1..24, got \"3\""},
      {"unknown key with hint", edit(R"("octaves": 3)", R"("octave": 3)"), "/biotopes/0/noise/octave: unknown key (did you mean \"octaves\"?)"},
      {"unknown top-level key", edit(R"("size": 127)", R"("size": 127, "sise": 3)"), "/sise: unknown key (did you mean \"size\"?)"},
      {"non-UE size", edit(R"("size": 127)", R"("size": 2000)"), "/size: expected a valid UE landscape size"},
      {"non-UE size lists nearest", edit(R"("size": 127)", R"("size": 2000)"), "nearest valid to 2000: 1996 or 2003"},
      {"sides with different layouts", edit(R"("size": 127)", R"("size": [8, 16])"), "each side is valid alone, but not with the same"},
      {"seed beyond 64 bits", edit(R"("octaves": 3)", R"("octaves": 3, "seed": 18446744073709551615)"), "/biotopes/0/noise/seed: expected an integer (64-bit), got 18446744073709551615"},
      {"size too small", edit(R"("size": 127)", R"("size": 1)"), "/size: expected an integer in 2..1048576, got 1"},
      {"size negative", edit(R"("size": 127)", R"("size": -5)"), "/size: expected an integer"},
      {"size too large for memory", edit(R"("size": 127)", R"("size": 1000001)"), "which need about"},
      {"spacing zero", edit(R"("size": 127)", R"("size": 127, "spacing": 0)"), "/spacing: expected a number in 0.01..1000, got 0"},
      {"no biotopes", edit(R"("biotopes": [{"name": "a", "noise": {"octaves": 3}}, {"name": "b", "noise": {"amplitude": 5}}])", R"("biotopes": [])"),
       "/biotopes: expected a non-empty array of biotopes, got an array of 0"},
      {"biotopes not array", edit(R"("biotopes": [{"name": "a", "noise": {"octaves": 3}}, {"name": "b", "noise": {"amplitude": 5}}])", R"("biotopes": {})"),
       "/biotopes: expected a non-empty array of biotopes, got an object"},
      {"missing name", edit(R"("name": "a", )", ""), "/biotopes/0/name: expected a string, got nothing (required)"},
      {"duplicate name", edit(R"("name": "b")", R"("name": "a")"), "/biotopes/1/name: expected a unique name"},
      {"name with slash", edit(R"("name": "a")", R"("name": "a/b")"), "/biotopes/0/name: expected a name of letters"},
      {"missing noise", edit(R"(, "noise": {"amplitude": 5})", ""), "/biotopes/1/noise: expected a noise object or an array of them, got nothing"},
      {"unknown noise type", edit(R"("octaves": 3)", R"("octaves": 3, "type": "perlinn")"),
       "/biotopes/0/noise/type: expected one of \"perlin\""},
      {"noise type hint", edit(R"("octaves": 3)", R"("octaves": 3, "type": "perlinn")"), "(did you mean \"perlin\"?)"},
      {"bad modifier", edit(R"("octaves": 3)", R"("octaves": 3, "modifier": "turbulent")"), "(did you mean \"turbulence\"?)"},
      {"negative frequency", edit(R"("octaves": 3)", R"("octaves": 3, "frequency": -1)"), "/biotopes/0/noise/frequency: expected a number in 1e-07..10, got -1"},
      {"persistence NaN-like", edit(R"("octaves": 3)", R"("octaves": 3, "persistence": null)"), "/biotopes/0/noise/persistence: expected a number in 0..4, got null"},
      {"offset wrong shape", edit(R"("octaves": 3)", R"("octaves": 3, "offset": [1])"), "/biotopes/0/noise/offset: expected an array of 2 numbers"},
      {"cutoff above inverted", edit(R"("octaves": 3)", R"("octaves": 3, "cutoff": 5, "inverted_cutoff": 1)"), "/biotopes/0/noise/inverted_cutoff: expected a number >= cutoff"},
      {"override octave out of range", edit(R"("octaves": 3)", R"("octaves": 3, "octave_overrides": [{"octave": 3, "amplitude": 1}])"),
       "/biotopes/0/noise/octave_overrides/0/octave: expected an integer in 0..2, got 3"},
      {"warp missing amplitude", edit(R"("octaves": 3)", R"("octaves": 3, "domain_warp": {"frequency": 0.1})"),
       "/biotopes/0/noise/domain_warp/amplitude: expected a number in 0..100000, got nothing (required)"},
      {"bad colour", edit(R"("name": "a")", R"("name": "a", "color": "green")"), "/biotopes/0/color: expected a colour \"#rrggbb\""},
      {"layout type unknown", edit(R"("type": "random_voronoi")", R"("type": "voronoi")"), "/layout/type: expected one of"},
      {"layout count zero", edit(R"("count": 4)", R"("count": 0)"), "/layout/count: expected an integer in 1..4096, got 0"},
      {"manual site unknown biotope", edit(R"("type": "random_voronoi", "count": 4)", R"("type": "manual_voronoi", "sites": [{"x": 1, "y": 2, "biotope": "aa"}])"),
       "/layout/sites/0/biotope: expected the name of a biotope, got \"aa\" (did you mean \"a\"?)"},
      {"manual site outside world", edit(R"("type": "random_voronoi", "count": 4)", R"("type": "manual_voronoi", "sites": [{"x": 500, "y": 2, "biotope": "a"}])"),
       "/layout/sites/0/x: expected a number in 0..126, got 500"},
      {"tile grid ragged", edit(R"("type": "random_voronoi", "count": 4)", R"("type": "tile_grid", "tiles": [["a", "b"], ["a"]])"),
       "/layout/tiles/1: expected a row of 2 biotope names"},
      {"mask missing file", edit(R"("type": "random_voronoi", "count": 4)", R"("type": "mask", "image": "nope.png", "values": {"0": "a"})"),
       "/layout/image: nope.png: cannot open for reading"},
      {"mask bad value key", edit(R"("type": "random_voronoi", "count": 4)", R"("type": "mask", "image": "nope.png", "values": {"300": "a"})"),
       "/layout/values/300: expected a pixel value key \"0\"..\"255\""},
      {"climate without climate points", edit(R"("type": "random_voronoi", "count": 4)", R"("type": "climate")"),
       "/biotopes/0/climate: expected {temperature_c, moisture} with a climate layout"},
      {"border warp on a climate layout", edit(R"("type": "random_voronoi", "count": 4)", R"("type": "climate", "border_warp": {"amplitude": 5})"),
       "/layout/border_warp: applies to random_voronoi, manual_voronoi and tile_grid layouts only"},
      {"blend width negative", edit(R"("layout")", R"("blend": {"width": -3}, "layout")"), "/blend/width: expected a number in 0..100000, got -3"},
      {"gaussian even kernel", edit(R"("layout")", R"("blend": {"mode": "gaussian", "kernel": 4}, "layout")"), "/blend/kernel: expected an odd kernel size, got 4"},
      {"blend mode unknown", edit(R"("layout")", R"("blend": {"mode": "smoothe"}, "layout")"), "(did you mean \"smooth\"?)"},
      {"base heightmap missing range", edit(R"("layout")", R"("base_heightmap": {"path": "x.png"}, "layout")"),
       "/base_heightmap/range_m: expected an array of 2 numbers, got nothing (required)"},
      {"base heightmap inverted range", edit(R"("layout")", R"("base_heightmap": {"path": "x.png", "range_m": [5, 1]}, "layout")"),
       "/base_heightmap/range_m: expected [min, max] with max > min"},
      {"tiles that do not fit", edit(R"("layout")", R"("export": {"landscape": {"tiles": [3, 3]}}, "layout")"),
       "/export/landscape/tiles: expected tile counts whose equal tiles cover a valid UE landscape size"},
      {"preview too big", edit(R"("layout")", R"("export": {"preview": {"max_size": 4096}}, "layout")"), "/export/preview/max_size: expected an integer in 16..2048, got 4096"},
      {"mesh lods not an array", edit(R"("layout")", R"("export": {"meshes": {"lods": 1}}, "layout")"), "/export/meshes/lods: expected an array of 1 to 8 LODs"},
      {"mesh lod error zero", edit(R"("layout")", R"("export": {"meshes": {"lods": [0.5, 0]}}, "layout")"), "/export/meshes/lods/1: expected a maximum error in metres"},
      {"mesh lod both", edit(R"("layout")", R"("export": {"meshes": {"lods": [{"max_error": 1, "max_triangles": 9}]}}, "layout")"), "/export/meshes/lods/0: expected exactly one of"},
      {"mesh lod typo", edit(R"("layout")", R"("export": {"meshes": {"lods": [{"max_eror": 1}]}}, "layout")"), "/export/meshes/lods/0/max_eror: unknown key (did you mean \"max_error\"?)"},
      {"mesh budget too small", edit(R"("layout")", R"("export": {"meshes": {"tile_quads": 16, "lods": [{"max_triangles": 10}]}}, "layout")"), "/export/meshes/lods/0/max_triangles: expected at least 128 (2 per tile, 64 tiles), got 10"},
      {"mesh tile quads", edit(R"("layout")", R"("export": {"meshes": {"tile_quads": 0}}, "layout")"), "/export/meshes/tile_quads: expected an integer in 1..8192, got 0"},
      {"mesh skirt", edit(R"("layout")", R"("export": {"meshes": {"skirt_depth": -1}}, "layout")"), "/export/meshes/skirt_depth: expected a number in 0..10000, got -1"},
      {"mesh draco", edit(R"("layout")", R"("export": {"meshes": {"draco": "yes"}}, "layout")"), "/export/meshes/draco: expected true or false, got \"yes\""},
      {"root not object", "[1, 2]", "test.json: /: expected an object, got an array of 2"},
      {"invalid JSON", "{\"size\": 127,\n  \"biotopes\": [}", "test.json:2:16: invalid JSON"},
      {"trailing garbage", kGood + " x", "invalid JSON"},
  };
  EXPECT_GE(cases.size(), 25u);
  for (const auto& c : cases) {
    const std::string msg = error_of(c.json);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << "\n  wanted: " << c.expect << "\n  got:    " << msg;
  }
}

TEST(Spec, EveryProblemIsReportedAtOnce) {
  const std::string msg = error_of(edit(R"("octaves": 3)", R"("octaves": 99, "frequency": -2, "colour": 1)"));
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
    return edit(R"("type": "random_voronoi", "count": 4)", R"("type": "mask", "image": ")" + file + R"(", "values": )" + values);
  };
  EXPECT_NE(error_of(base("grey8.png"), dir.string()).find("/base_heightmap/path: " + (dir / "grey8.png").string() +
                                                           ": expected a 16-bit grayscale PNG, got 8-bit"), std::string::npos);
  EXPECT_NE(error_of(base("corrupt.png"), dir.string()).find("corrupt PNG"), std::string::npos);
  EXPECT_NE(error_of(base("text.png"), dir.string()).find("expected a PNG file"), std::string::npos);
  EXPECT_NE(error_of(base("odd.r16"), dir.string()).find("expected a square 16-bit little-endian .r16 heightmap, got 7 bytes"), std::string::npos);
  EXPECT_NE(error_of(mask("rgb.png"), dir.string()).find("expected an 8-bit grayscale or indexed PNG, got 8-bit with 3 channel(s)"), std::string::npos);
  EXPECT_NE(error_of(mask("grey8.png", R"({"8": "a"})"), dir.string()).find("the mask uses pixel value 7 that is not mapped"), std::string::npos);
  EXPECT_EQ(error_of(mask("grey8.png"), dir.string()), "");
  std::filesystem::remove_all(dir);
}
