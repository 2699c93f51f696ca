// The CLI as a user runs it: the default world end to end, determinism across
// threads and tile sizes, exit codes, and no output on bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "exporters/files.h"
#include "exporters/png.h"
#include "test_util.h"

namespace fs = std::filesystem;
using nlohmann::json;

TEST(Cli, DefaultWorldBuildsEveryPromisedFile) {
  const auto dir = wstest::scratch("default");
  const auto r = wstest::run("build -o " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path out = dir / "out";
  const json m = json::parse(wstest::read_file(out / "manifest.json"));
  for (const char* f : {"landscape/heightmap.png", "landscape/heightmap.r16", "landscape/layers/plains.png",
                        "landscape/layers/hills.png", "landscape/layers/mountains.png", "landscape/layers/lake.png",
                        "preview/preview.png", "preview/biotopes.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  // Every listed file exists with the listed size and hash; nothing is left half-written.
  ASSERT_GE(m["files"].size(), 8u);
  for (const auto& f : m["files"]) {
    const fs::path p = out / f["path"].get<std::string>();
    ASSERT_TRUE(fs::exists(p)) << p;
    EXPECT_EQ(fs::file_size(p), f["bytes"].get<std::uint64_t>());
    EXPECT_EQ(worldsmith::exporters::file_sha256_hex(p.string()), f["sha256"].get<std::string>());
  }
  for (const auto& e : fs::recursive_directory_iterator(out))
    EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos);
  EXPECT_EQ(m["spec_sha256"].get<std::string>().size(), 64u);
  EXPECT_LT(m["height_range_m"][0].get<double>(), m["height_range_m"][1].get<double>());
  const json& l = m["ue5"]["landscape"];
  EXPECT_EQ(l["size"], json({2017, 2017}));
  EXPECT_EQ(l["quads_per_section"], 63);
  EXPECT_EQ(l["components"], json({16, 16}));
  EXPECT_EQ(l["scale"][0], 100.0);
  int erosion_stages = 0;
  for (const auto& s : m["stages"]) erosion_stages += s["name"].get<std::string>().find("erosion") != std::string::npos;
  EXPECT_EQ(erosion_stages, 2);
  bool terrain_stage = false;
  for (const auto& s : m["stages"]) terrain_stage |= s["name"].get<std::string>().find("terrain") != std::string::npos;
  EXPECT_TRUE(terrain_stage);
  // Four terrain LODs, each listed with its bound, measured error and triangles.
  ASSERT_EQ(m["meshes"]["terrain"].size(), 4u);
  std::size_t previous = SIZE_MAX;
  for (int k = 0; k < 4; ++k) {
    const json& e = m["meshes"]["terrain"][k];
    EXPECT_EQ(e["path"], "meshes/terrain_lod" + std::to_string(k) + ".glb");
    EXPECT_TRUE(fs::exists(out / e["path"].get<std::string>()));
    EXPECT_LE(e["max_error_m"].get<double>(), e["error_bound_m"].get<double>());
    EXPECT_LT(e["triangles"].get<std::size_t>(), previous);
    previous = e["triangles"].get<std::size_t>();
    EXPECT_EQ(e["tiles"], 16);  // 2017 samples: 4 x 4 tiles of 504 quads (4 UE components)
  }
  EXPECT_EQ(m["meshes"]["tile_quads"], 504);
  // Eroded: no walls of rock towers (19 % of the area was steeper than 60 degrees, 14 % in closed pits,
  // before the world eroded), and the texturing masks at the heightmap's resolution.
  const json& f = m["landform"];
  EXPECT_LT(f["steeper_than_60_deg"].get<double>(), 0.02) << f;
  EXPECT_LT(f["pit_area_outside_lakes"].get<double>(), 0.03) << f;  // the issue's bound
  // Rivers graded to a slope-area law, S = k A^-theta, from 1e3 and from 1e4 m² to 5 % of the world.
  for (const char* k : {"concavity", "concavity_from_1e3_m2"}) {
    EXPECT_GE(f[k].get<double>(), 0.2) << k << f;
    EXPECT_LE(f[k].get<double>(), 0.8) << k << f;
  }
  EXPECT_GE(f["concavity_r2"].get<double>(), 0.8) << f;
  EXPECT_GE(f["concavity_r2_from_1e3_m2"].get<double>(), 0.8) << f;
  // The blend test: no border steeper than the steepest biotope's inside, no larger step.
  EXPECT_LE(f["border_slope_p99"].get<double>(), f["inside_slope_p99"].get<double>()) << f;
  EXPECT_LE(f["border_max_step_m"].get<double>(), f["inside_max_step_m"].get<double>()) << f;
  // The parameters that ran, materials by biotope, the coarse grid as made.
  EXPECT_EQ(m["erosion"]["steps"], 40);
  EXPECT_EQ(m["erosion"]["coarse_grid"], json({505, 505}));
  EXPECT_EQ(m["erosion"]["materials"]["mountains"]["talus_angle_deg"], 55.0);
  ASSERT_EQ(m["masks"].size(), 7u);  // flow, erosion, deposition, slope, curvature; water and its flow
  for (const auto& mask : m["masks"]) {
    const std::string path = mask["path"].get<std::string>();
    const auto png = worldsmith::exporters::read_png((out / path).string());
    EXPECT_EQ(png.width, 2017);
    EXPECT_EQ(png.height, 2017);
    EXPECT_EQ(png.bit_depth, path.find("water") != std::string::npos ? 8 : 16) << path;
    EXPECT_FALSE(mask["encoding"].get<std::string>().empty());
  }
  // Water: lakes in the depressions, rivers that never rise and end in a lake, a river or at the edge,
  // no closed depression deeper than 0.5 m left outside water, UE splines in centimetres.
  const json& wm = m["water"];
  // One lake: the uplifted ground fills the noise's small pits; the lake biotope's basin does not rise.
  EXPECT_GE(wm["lakes"].size(), 1u) << wm;
  EXPECT_GT(wm["lake_area_m2"].get<double>(), 1e5) << wm;
  EXPECT_GE(wm["rivers"].get<int>(), 5) << wm;
  EXPECT_EQ(wm["pit_area_outside_water"].get<double>(), 0.0) << wm;
  const json ws = json::parse(wstest::read_file(out / "water/water.json"));
  ASSERT_EQ(ws["rivers"].size(), wm["rivers"].get<std::size_t>());
  for (const auto& r : ws["rivers"]) {
    const std::string end = r["end"];
    EXPECT_TRUE(end == "lake" || end == "river" || end == "edge" || end == "sea") << end;
    ASSERT_GE(r["points"].size(), 2u);
    for (std::size_t k = 1; k < r["points"].size(); ++k)
      EXPECT_LE(r["points"][k]["location"][2].get<double>(), r["points"][k - 1]["location"][2].get<double>());
    const auto& last = r["points"].back()["location"];
    if (end == "edge")  // UE: X east, Y south, in cm
      EXPECT_TRUE(last[0].get<double>() < 300 || last[0].get<double>() > 201300 || last[1].get<double>() > -300 ||
                  last[1].get<double>() < -201300)
          << last;
  }
  for (const auto& l : ws["lakes"]) {
    ASSERT_GE(l["outline"].size(), 3u);
    for (const auto& q : l["outline"]) EXPECT_EQ(q[2], l["level_cm"]);  // flat
  }
  // No instance stands in water or on a sample beside it; the reeds keep within 5 m of it (a sample more for
  // the bilinear density).
  {
    const auto water = worldsmith::exporters::read_png((out / "landscape/masks/water.png").string());
    auto wet = [&](int i, int j) {  // sample (i, j), row 0 south; the PNG's rows run north first
      return i >= 0 && j >= 0 && i < 2017 && j < 2017 &&
             water.values[std::size_t(2016 - j) * 2017 + std::size_t(i)] > 0;
    };
    std::istringstream csv(wstest::read_file(out / "scatter/instances.csv"));
    std::string line;
    std::getline(csv, line);
    std::size_t reeds = 0;
    while (std::getline(csv, line)) {
      std::vector<std::string> c;
      std::stringstream cells(line);
      for (std::string cell; std::getline(cells, cell, ',');) c.push_back(cell);
      ASSERT_GE(c.size(), 5u) << line;
      const double x = std::stod(c[2]) / 100, y = -std::stod(c[3]) / 100;  // UE cm, Y south
      const int i = int(std::lround(x)), j = int(std::lround(y));
      ASSERT_FALSE(wet(i, j)) << line;
      if (c[0] != "reed") continue;
      ++reeds;
      bool near = false;
      for (int dj = -7; dj <= 7 && !near; ++dj)
        for (int di = -7; di <= 7 && !near; ++di)
          near = wet(i + di, j + dj) && std::hypot(i + di - x, j + dj - y) <= 6.5;
      EXPECT_TRUE(near) << line;
    }
    EXPECT_GT(reeds, 100u);
  }
  // The offline viewer: its page, three.js as wrappers, every mesh it reads, and pack.js with the manifest.
  for (const char* f : {"viewer/index.html", "viewer/viewer.js", "viewer/data/lib/three.module.js.js",
                        "viewer/data/meshes/terrain_lod3.glb.js", "viewer/data/landscape/masks/water.png.js"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const std::string pack_js = wstest::read_file(out / "viewer/pack.js");
  EXPECT_EQ(pack_js.rfind("worldsmith_pack(" + wstest::read_file(out / "manifest.json") + ",\n", 0), 0u);
  for (const auto& f : m["files"]) EXPECT_NE(f["path"], "viewer/pack.js");
  // The hill road crosses a river on a bridge: closed, over the water by the clearance, no deck on the ground over
  // water.
  ASSERT_FALSE(m["bridges"].empty());
  EXPECT_EQ(m["meshes"]["bridges"], "meshes/bridges.glb");
  EXPECT_EQ(m["water"]["road_deck_samples_over_water"], 0);
  const json roads_json = json::parse(wstest::read_file(out / "roads/roads.json"));
  ASSERT_EQ(roads_json["bridges"].size(), m["bridges"].size());
  for (const auto& b : roads_json["bridges"]) {
    EXPECT_GE(b["clearance_m"].get<double>(), 2.0 - 1e-3) << b.dump();
    EXPECT_GT(b["start"][2].get<double>(), b["water_level_m"].get<double>() + 3.2 - 1e-3) << b.dump();
  }
  std::string glbs = " " + (out / "meshes/water.glb").string() + " " + (out / "meshes/bridges.glb").string();
  for (int k = 0; k < 4; ++k) glbs += " " + (out / ("meshes/terrain_lod" + std::to_string(k) + ".glb")).string();
  const auto v = wstest::node_tool("validate.mjs", glbs);
  EXPECT_EQ(v.status, 0) << v.output;
  const auto preview = worldsmith::exporters::read_png((out / "preview/preview.png").string());
  EXPECT_LE(std::max(preview.width, preview.height), 2048);
  EXPECT_EQ(preview.channels, 3);
  fs::remove_all(dir);
}

TEST(Cli, SameSpecGivesSameBytesAtAnyThreadCountAndTileSize) {
  const auto dir = wstest::scratch("determinism");
  json spec = json::parse(wstest::plains_beside_mountains(R"({"width": 100})", 253));
  spec["erosion"] = {{"steps", 8}};  // the coarse grid and every pass over it too
  spec["water"] = {{"river_min_area", 2000}, {"lake_min_area", 100}};
  wstest::write_file(dir / "w.json", spec.dump());
  const auto a = wstest::run("build " + (dir / "w.json").string() + " -o " + (dir / "a").string() +
                             " --threads 1 --tile-size 64 -q");
  const auto b = wstest::run("build " + (dir / "w.json").string() + " -o " + (dir / "b").string() +
                             " --threads 2 --tile-size 100 -q");
  ASSERT_EQ(a.status, 0) << a.output;
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_EQ(a.output, "");  // --quiet
  json ma = json::parse(wstest::read_file(dir / "a/manifest.json")),
       mb = json::parse(wstest::read_file(dir / "b/manifest.json"));
  for (const auto& f : ma["files"])
    EXPECT_EQ(wstest::read_file(dir / "a" / f["path"].get<std::string>()),
              wstest::read_file(dir / "b" / f["path"].get<std::string>()))
        << f["path"];
  // The manifest differs only in its timings.
  ma.erase("stages"), mb.erase("stages");
  EXPECT_EQ(ma, mb);
  fs::remove_all(dir);
}

TEST(Cli, BadInputExitsTwoAndWritesNothing) {
  const auto dir = wstest::scratch("bad");
  wstest::write_file(dir / "bad.json", R"({"size": 2017, "biotopes": [{"name": "a", "noise": {"octaves": 40}}]})");
  auto r = wstest::run("build " + (dir / "bad.json").string() + " -o " + (dir / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("bad.json: /biotopes/0/noise/octaves: expected an integer in 1..24, got 40"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "out"));

  r = wstest::run("build " + (dir / "missing.json").string() + " -o " + (dir / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("missing.json: cannot open the spec for reading"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out"));

  r = wstest::run("build -o " + (dir / "out").string() + " --threads -3");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
  r = wstest::run("build -o " + (dir / "out").string() + " --log-format xml");
  EXPECT_EQ(r.status, 2);
  r = wstest::run("build");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
  r = wstest::run("frobnicate");
  EXPECT_EQ(r.status, 2);
  wstest::write_file(dir / "file", "x");
  r = wstest::run("build -o " + (dir / "file").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("not a directory"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(Cli, MeshCommandRefusesBadInputWithExitTwoAndNoFile) {
  const auto dir = wstest::scratch("mesh-bad");
  std::vector<std::uint16_t> v(65 * 65, 1000);
  const auto png16 = worldsmith::exporters::encode_png_gray16(65, 65, v);
  wstest::write_file(dir / "ok.png", std::string(png16.begin(), png16.end()));
  const auto png8 = worldsmith::exporters::encode_png_gray8(65, 65, std::vector<std::uint8_t>(65 * 65, 7));
  wstest::write_file(dir / "eight.png", std::string(png8.begin(), png8.end()));
  wstest::write_file(dir / "corrupt.png", std::string(png16.begin(), png16.begin() + 100));
  wstest::write_file(dir / "odd.r16", std::string(2 * 65 * 64, '\0'));
  const std::string out = " -o " + (dir / "out.glb").string();
  const std::string ok = (dir / "ok.png").string();
  const std::vector<std::pair<std::string, std::string>> cases{
      {(dir / "eight.png").string() + " --z-range 0 10 --max-error 1", "expected a 16-bit grayscale PNG, got 8-bit"},
      {(dir / "corrupt.png").string() + " --z-range 0 10 --max-error 1", "corrupt.png"},
      {(dir / "missing.png").string() + " --z-range 0 10 --max-error 1", "missing.png"},
      {(dir / "odd.r16").string() + " --z-range 0 10 --max-error 1", "expected a square 16-bit little-endian .r16"},
      {ok + " --max-error 1", "--z-range"},
      {ok + " --z-range 10 0 --max-error 1", "--z-range: expected MIN MAX with MIN < MAX"},
      {ok + " --z-range 0 10", "--max-error M or --max-triangles N"},
      {ok + " --z-range 0 10 --max-error 0", "--max-error: expected a positive number"},
      {ok + " --z-range 0 10 --max-error -1", "--max-error"},
      {ok + " --z-range 0 10 --max-error 1 --max-triangles 10", "excludes"},
      {ok + " --z-range 0 10 --max-triangles 1", "--max-triangles 1 is impossible"},
      {ok + " --z-range 0 10 --max-error 1 --lods 2,0", "--lods: expected positive errors"},
      {ok + " --z-range 0 10 --max-error 1 --spacing 0", "--spacing"},
      {ok + " --z-range 0 10 --max-error 1 --tile 0", "--tile"},
  };
  for (const auto& [args, message] : cases) {
    const auto r = wstest::run("mesh " + args + out);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir / "out.glb")) << args;
  }
  auto r = wstest::run("mesh " + ok + " --z-range 0 10 --max-error 1 -o " + (dir / "out.png").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("expected a .glb file name"), std::string::npos) << r.output;
  r = wstest::run("mesh " + ok + " --z-range 0 10 --max-error 1 -o " + (dir / "no/such/dir/x.glb").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("does not exist"), std::string::npos) << r.output;
  r = wstest::run("mesh " + ok + " --z-range 0 10 --max-error 1" + out);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("LOD0, 2 triangles"), std::string::npos) << r.output;  // flat ground, one tile
  fs::remove_all(dir);
}

TEST(Cli, ValidateVersionHelpAndJsonLog) {
  const auto dir = wstest::scratch("validate");
  wstest::write_file(dir / "w.json", wstest::plains_beside_mountains(R"({"width": 100})", 127));
  auto r = wstest::run("validate " + (dir / "w.json").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("valid"), std::string::npos);
  r = wstest::run("--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("worldsmith 0."), std::string::npos);
  r = wstest::run("build --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("--threads"), std::string::npos);
  r = wstest::run("build " + (dir / "w.json").string() + " -o " + (dir / "out").string() + " --log-format json");
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream lines(r.output);
  std::string line;
  int events = 0, ends = 0;
  while (std::getline(lines, line)) {
    const json e = json::parse(line);  // every line is JSON
    EXPECT_TRUE(e.contains("event"));
    ++events;
    if (e["event"] == "stage_end") {  // each stage's own peak memory, from the system (Linux)
      ++ends;
      EXPECT_GT(e.value("peak_memory_mib", 0.0), 1.0) << line;
      EXPECT_LT(e.value("peak_memory_mib", 0.0), 4096.0) << line;
    }
  }
  EXPECT_GE(events, 6);
  EXPECT_GE(ends, 5);
  for (const auto& ex : fs::recursive_directory_iterator(fs::path(WORLDSMITH_SOURCE_DIR) / "examples"))
    if (ex.path().extension() == ".json" &&
        ex.path().parent_path().filename() != "qa") {  // examples/qa/ holds QA rules, not worlds
      EXPECT_EQ(wstest::run("validate " + ex.path().string()).status, 0) << ex.path();
    }
  fs::remove_all(dir);
}

// A real DEM as the base heightmap, eroded: the world builds, the rivers cut and fill it,
// and it stays free of cliffs (the DEM has none; erosion must not make them).
// The USGS DEM of tests/data/dem as a base heightmap, eroded; `extra` adds top-level keys.
std::string dem_world(const std::string& extra = "") {
  const std::string dem = WORLDSMITH_SOURCE_DIR "/tests/data/dem/jacksboro_fault_dem.png";
  return R"({"size": 253, "spacing": 10,
    "base_heightmap": {"path": ")" +
         dem + R"(", "range_m": [236, 65771]},
    "biotopes": [{"name": "ground", "noise": {"octaves": 3, "amplitude": 2, "frequency": 0.01}}],
    "erosion": {"steps": 20})" +
         extra + "}";
}

TEST(Cli, ARealDemAsBaseHeightmapErodes) {
  const auto dir = wstest::scratch("dem-erosion");
  wstest::write_file(dir / "w.json", dem_world());
  const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const json m = json::parse(wstest::read_file(dir / "out/manifest.json"));
  const json& f = m["landform"];
  EXPECT_EQ(f["steeper_than_60_deg"].get<double>(), 0.0) << f;
  EXPECT_LT(f["pit_area_outside_lakes"].get<double>(), 0.03) << f;
  for (const char* name : {"erosion", "deposition"}) {
    const auto png =
        worldsmith::exporters::read_png((dir / "out/landscape/masks" / (std::string(name) + ".png")).string());
    EXPECT_GT(*std::max_element(png.values.begin(), png.values.end()), 10) << name << ": less than 0.1 m anywhere";
  }
  fs::remove_all(dir);
}

// A road point in a lake is refused with its path and the lake's level, and nothing is written.
TEST(Cli, ARoadPointInALakeIsRefused) {
  const auto dir = wstest::scratch("road-in-lake");
  json spec = json::parse(wstest::pond_world());
  spec["water"] = json::object();
  spec["roads"] = json::parse(R"([{"name": "jetty", "planner": "manual", "points": [[10, 126], [126, 126]]}])");
  wstest::write_file(dir / "w.json", spec.dump());
  const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("/roads/0/points/1: (126, 126) lies in Lake_0 (water level "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("move it to dry ground"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out/manifest.json"));
  fs::remove_all(dir);
}

// A road across a lake crosses on a bridge; one whose bridge would be longer
// than it allows is refused by name, leaving no output at all.
TEST(Cli, ARoadAcrossALakeIsBridgedOrRefusedWhenTheBridgeIsTooLong) {
  const auto dir = wstest::scratch("road-over-lake");
  json world = json::parse(wstest::pond_world());
  world["water"] = json::object();
  world["roads"] = json::parse(
      R"([{"name": "causeway", "planner": "manual", "points": [[30, 33], [222, 37]], "bridge_pier_spacing": 25}])");
  auto spec = [&](const json& w) {
    wstest::write_file(dir / "w.json", w.dump());
    return (dir / "w.json").string();
  };
  json limited = world;
  limited["roads"][0]["bridge_max_length"] = 40;
  const auto refused = wstest::run("build " + spec(limited) + " -q -o " + (dir / "no").string());
  EXPECT_EQ(refused.status, 2) << refused.output;
  EXPECT_NE(refused.output.find("/roads/0: road \"causeway\": crosses water near ("), std::string::npos)
      << refused.output;
  EXPECT_NE(refused.output.find("longer than its bridge_max_length of 40.0 m"), std::string::npos) << refused.output;
  EXPECT_FALSE(fs::exists(dir / "no")) << "a refused build left output";

  const auto r = wstest::run("build " + spec(world) + " -q -o " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;  // the build's QA of bridges.glb (closed solids) is part of it
  const json m = json::parse(wstest::read_file(dir / "out/manifest.json"));
  ASSERT_EQ(m["bridges"].size(), 1u);
  const auto& b = m["bridges"][0];
  EXPECT_GT(b["length_m"].get<double>(), 60.0);
  EXPECT_GE(b["piers"].get<int>(), 2);
  EXPECT_GE(b["clearance_m"].get<double>(), 2.0 - 1e-9);
  EXPECT_TRUE(b["skew_deg"].is_null());  // over a lake
  EXPECT_EQ(m["water"]["road_deck_samples_over_water"], 0);
  EXPECT_EQ(m["roads"].size(), 2u);  // the stretches either side
  const auto v = wstest::node_tool("validate.mjs", (dir / "out/meshes/bridges.glb").string());
  EXPECT_EQ(v.status, 0) << v.output;
  // A second road whose bridge would cross this one is refused, naming both.
  json crossing = world;
  crossing["roads"].push_back({{"name", "jetty"}, {"planner", "manual"}, {"points", {{90, 10}, {205, 60}}}});
  wstest::write_file(dir / "x.json", crossing.dump());
  const auto x = wstest::run("build " + (dir / "x.json").string() + " -q -o " + (dir / "x").string());
  EXPECT_EQ(x.status, 2) << x.output;
  EXPECT_NE(x.output.find("/roads/1 (\"jetty\"): Bridge_causeway_1 and Bridge_jetty_1 cross near ("), std::string::npos)
      << x.output;
  EXPECT_FALSE(fs::exists(dir / "x"));
  // The same bytes on one thread and other tiles.
  const auto one = wstest::run("build " + spec(world) + " -q --threads 1 --tile-size 64 -o " + (dir / "one").string());
  ASSERT_EQ(one.status, 0) << one.output;
  for (const auto& f : m["files"])
    EXPECT_EQ(wstest::read_file(dir / "out" / f["path"].get<std::string>()),
              wstest::read_file(dir / "one" / f["path"].get<std::string>()))
        << f["path"];
  fs::remove_all(dir);
}

// A biotope's water_level holds a lake at that level; without the water section it is refused.
TEST(Cli, ABiotopeWaterLevelHoldsALakeAtItOrIsRefusedWithoutWater) {
  const auto dir = wstest::scratch("biotope-water-level");
  json spec = json::parse(wstest::pond_world());
  spec["biotopes"][1]["water_level"] = 5;
  wstest::write_file(dir / "w.json", spec.dump());
  const auto refused = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "no").string());
  EXPECT_EQ(refused.status, 2) << refused.output;
  EXPECT_NE(refused.output.find("/biotopes/1/water_level: a water level needs the world's water section"),
            std::string::npos)
      << refused.output;
  spec["water"] = json::object();
  wstest::write_file(dir / "w.json", spec.dump());
  const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const json m = json::parse(wstest::read_file(dir / "out/manifest.json"));
  ASSERT_EQ(m["water"]["lakes"].size(), 1u);
  EXPECT_EQ(m["water"]["lakes"][0]["level_m"], 5.0);
  EXPECT_GT(m["water"]["lakes"][0]["area_m2"].get<double>(), 1000.0);
  fs::remove_all(dir);
}

// export.viewer: without the masks' copies the viewer still opens; with none there is no viewer/.
TEST(Cli, TheViewerCanLeaveOutItsMaskCopiesOrBeLeftOut) {
  const auto dir = wstest::scratch("viewer-export");
  for (const char* kind : {"without_masks", "none"}) {
    json spec = json::parse(wstest::plains_beside_mountains(R"({"width": 100})", 253));
    spec["erosion"] = {{"steps", 2}};
    spec["export"] = {{"viewer", kind}};
    wstest::write_file(dir / "w.json", spec.dump());
    const fs::path out = dir / kind;
    const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + out.string());
    ASSERT_EQ(r.status, 0) << r.output;
    ASSERT_TRUE(fs::exists(out / "landscape/masks/flow.png"));
    if (std::string(kind) == "none") {
      EXPECT_FALSE(fs::exists(out / "viewer"));
      continue;
    }
    EXPECT_TRUE(fs::exists(out / "viewer/pack.js"));
    EXPECT_TRUE(fs::exists(out / "viewer/data/meshes/terrain_lod0.glb.js"));
    EXPECT_FALSE(fs::exists(out / "viewer/data/landscape/masks"));
  }
  fs::remove_all(dir);
}

// Water on the real DEM: lakes and rivers whose meshes pass the build's QA and the Khronos validator,
// no closed depression left outside water.
TEST(Cli, ARealDemHoldsLakesAndRiversThatPassQa) {
  const auto dir = wstest::scratch("dem-water");
  wstest::write_file(dir / "w.json", dem_world(R"(, "water": {})"));
  const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;  // the build's QA of water.glb is part of it
  const json w = json::parse(wstest::read_file(dir / "out/manifest.json"))["water"];
  EXPECT_GE(w["lakes"].size(), 1u) << w;
  EXPECT_GE(w["rivers"].get<int>(), 10) << w;
  EXPECT_EQ(w["pit_area_outside_water"].get<double>(), 0.0) << w;
  const auto v = wstest::node_tool("validate.mjs", (dir / "out/meshes/water.glb").string());
  EXPECT_EQ(v.status, 0) << v.output;
  fs::remove_all(dir);
}
