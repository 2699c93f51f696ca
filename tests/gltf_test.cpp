// Terrain GLBs as consumers see them: axes, what decodes, the Khronos validator,
// and an independent Draco decoder (glTF-Transform + draco3dgltf).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "exporters/gltf.h"
#include "exporters/landscape.h"
#include "exporters/png.h"
#include "exporters/terrain_gltf.h"
#include "mesh/error.h"
#include "mesh_check.h"
#include "test_util.h"

using namespace worldsmith;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A LOD meshed to the bound a file of max_error needs (exporters::mesher_bound).
mesh::LodMesh lod_for_file(const mesh::Heightfield& f, const mesh::MeshTiling& tiling, double max_error, float skirt) {
  const auto b = exporters::mesher_bound(max_error, f.spacing(), false);
  return mesh::mesh_lod(f, tiling, b.max_error, skirt, {}, {}, nullptr, b.grid);
}

// glTF -> UE as UE's Interchange importer converts it: (x, y, z) m -> (x, z, y) * 100 cm.
std::array<double, 3> gltf_to_ue_cm(const std::array<double, 3>& g) { return {100 * g[0], 100 * g[2], 100 * g[1]}; }

std::vector<std::array<double, 3>> world_positions(const exporters::Node& n) {
  std::vector<std::array<double, 3>> w;
  for (std::size_t v = 0; v < n.mesh.vertex_count(); ++v)
    w.push_back(exporters::from_gltf({n.mesh.positions[3 * v] + n.translation[0],
                                      n.mesh.positions[3 * v + 1] + n.translation[1],
                                      n.mesh.positions[3 * v + 2] + n.translation[2]}));
  return w;
}

std::vector<mesh::Triangle> triangles_of(const std::vector<std::uint32_t>& idx) {
  std::vector<mesh::Triangle> t;
  for (std::size_t k = 0; k + 2 < idx.size(); k += 3) t.push_back({idx[k], idx[k + 1], idx[k + 2]});
  return t;
}

}  // namespace

TEST(Gltf, AxesRoundTripAndMeetUnrealsLandscape) {
  EXPECT_EQ(exporters::to_gltf({1, 2, 3}), (std::array<double, 3>{1, 3, -2}));  // east, up, south
  for (const std::array<double, 3> w : {std::array<double, 3>{0.5, -7.25, 1e3}, {-4096, 4096, -12.5}})
    EXPECT_EQ(exporters::from_gltf(exporters::to_gltf(w)), w);
  // A mesh vertex on sample (i, j) lands where UE puts that Landscape sample.
  mesh::Heightfield f(127, 127, 1.0, 300.0, -200.0);
  for (int j = 0; j < 127; ++j)
    for (int i = 0; i < 127; ++i) f.at(i, j) = float(10.0 * std::sin(i * 0.1) + 0.5 * j);
  const auto enc = exporters::height_encoding_for(f);
  const auto land = exporters::landscape_import(f, *exporters::landscape_layout(127, 127), enc);
  const auto values = exporters::encode_heightmap(f, enc);  // image rows north first
  for (const auto& [i, j] : {std::pair{0, 0}, {126, 0}, {0, 126}, {50, 77}}) {
    const auto ue = gltf_to_ue_cm(exporters::to_gltf({f.x_of(i), f.y_of(j), f.at(i, j)}));
    const int row = 126 - j;
    const double v = values[std::size_t(row) * 127 + std::size_t(i)];
    EXPECT_NEAR(ue[0], land.location_cm[0] + i * land.scale[0], 1e-9);
    EXPECT_NEAR(ue[1], land.location_cm[1] + row * land.scale[1], 1e-9);
    EXPECT_NEAR(ue[2], land.location_cm[2] + (v - 32768.0) * land.scale[2] / 128.0, 100 * enc.step_m());
  }
}

// Draco is a container: without it the file holds the decoded mesh, bit for bit and in the same order.
TEST(Gltf, WithoutDracoATileFileHoldsWhatDracoDecodes) {
  const mesh::Heightfield f = wstest::fbm_field(129, 70.0, 4);
  const auto lod = lod_for_file(f, mesh::mesh_tiling(129, 129, 48), 0.3, 1.0f);
  const auto a = exporters::read_glb(exporters::terrain_lod_glb(f, lod, 0, 0.3, true, "test").bytes, "draco.glb");
  const auto b = exporters::read_glb(exporters::terrain_lod_glb(f, lod, 0, 0.3, false, "test").bytes, "plain.glb");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_TRUE(a[k].draco && !b[k].draco);
    EXPECT_EQ(a[k].name, b[k].name);
    EXPECT_EQ(a[k].translation, b[k].translation);
    EXPECT_EQ(a[k].mesh.positions, b[k].mesh.positions) << a[k].name;
    EXPECT_EQ(a[k].mesh.normals, b[k].mesh.normals) << a[k].name;
    EXPECT_EQ(a[k].mesh.texcoords, b[k].mesh.texcoords) << a[k].name;
    EXPECT_EQ(a[k].mesh.indices, b[k].mesh.indices) << a[k].name;
  }
}

TEST(Gltf, DecodedTilesMeetTheBoundOnTheSampleGrid) {
  const mesh::Heightfield f = wstest::fbm_field(129, 70.0, 4);
  for (bool draco : {true, false}) {
    const double bound = 0.5;
    const auto lod = lod_for_file(f, mesh::mesh_tiling(129, 129, 48), bound, 2.0f);
    const auto glb = exporters::terrain_lod_glb(f, lod, 2, bound, draco, "test");
    EXPECT_LE(glb.max_error, bound);
    const auto nodes = exporters::read_glb(glb.bytes, "lod2.glb");
    ASSERT_EQ(nodes.size(), 9u);
    std::vector<std::array<double, 3>> all;
    std::vector<mesh::Triangle> tris;
    std::size_t surface = 0;
    for (const auto& n : nodes) {
      EXPECT_TRUE(std::regex_match(n.name, std::regex("Tile_x[0-2]_y[0-2]_LOD2"))) << n.name;
      EXPECT_EQ(n.extras["lod"], 2);
      EXPECT_LE(n.extras["max_error_m"].get<double>(), bound);
      EXPECT_EQ(n.draco.has_value(), draco);
      surface += n.extras["triangles"].get<std::size_t>();
      const auto w = world_positions(n);
      const double step = glb.position_step;
      for (const auto& p : w) {
        const int i = int(std::lround((p[0] - f.origin_x()) / f.spacing())),
                  j = int(std::lround((p[1] - f.origin_y()) / f.spacing()));
        const double below = double(f.at(i, j)) - p[2];  // 0 on the surface, 2 m on the skirt
        EXPECT_TRUE(std::fabs(below) <= step / 2 + 1e-4 || std::fabs(below - 2.0) <= step / 2 + 1e-4) << below;
      }
      for (std::size_t v = 0; v < n.mesh.vertex_count(); ++v) {
        const double len = std::hypot(n.mesh.normals[3 * v], n.mesh.normals[3 * v + 1], n.mesh.normals[3 * v + 2]);
        EXPECT_NEAR(len, 1.0, 2e-3);
        const int i = int(std::lround((w[v][0] - f.origin_x()) / f.spacing())),
                  j = int(std::lround((w[v][1] - f.origin_y()) / f.spacing()));
        if (std::fabs(double(f.at(i, j)) - w[v][2]) < 1.0) {
          EXPECT_GT(n.mesh.normals[3 * v + 1], 0.0f);  // surface: glTF +Y is up
        }
        EXPECT_GE(n.mesh.texcoords[2 * v], 0.0f);
        EXPECT_LE(n.mesh.texcoords[2 * v], 1.0f);
      }
      const auto base = std::uint32_t(all.size());
      all.insert(all.end(), w.begin(), w.end());
      for (auto t : triangles_of(n.mesh.indices)) tris.push_back({base + t[0], base + t[1], base + t[2]});
    }
    EXPECT_EQ(surface, glb.triangles);
    EXPECT_LE(wstest::brute_force_error_world(f, all, tris), bound);
  }
}

TEST(Gltf, NonDyadicSpacingStillMeetsTheBound) {
  const mesh::Heightfield f = wstest::fbm_field(97, 200.0, 8, 0.7);
  const auto lod = lod_for_file(f, mesh::mesh_tiling(97, 97, 32), 0.3, 0.0f);
  const auto glb = exporters::terrain_lod_glb(f, lod, 0, 0.3, true, "test");
  std::vector<std::array<double, 3>> all;
  std::vector<mesh::Triangle> tris;
  for (const auto& n : exporters::read_glb(glb.bytes, "x.glb")) {
    const auto w = world_positions(n);
    const auto base = std::uint32_t(all.size());
    all.insert(all.end(), w.begin(), w.end());
    for (auto t : triangles_of(n.mesh.indices)) tris.push_back({base + t[0], base + t[1], base + t[2]});
  }
  // Positions are no longer exactly on the grid; measure with the pipeline's own rasteriser.
  EXPECT_LE(mesh::max_vertical_error(f, all, tris), 0.3);
  EXPECT_LE(glb.max_error, 0.3);
}

TEST(Gltf, ReaderRefusesWhatIsNotAGlb) {
  EXPECT_THROW(exporters::read_glb("not a glb at all", "x.glb"), InputError);
  EXPECT_THROW(exporters::read_glb(std::string("glTF\x02\0\0\0", 8), "x.glb"), InputError);
}

// The `mesh` command's files, checked by the Khronos validator and decoded by
// glTF-Transform with Google's draco3dgltf: every vertex on its sample within
// half the quantisation step, POSITION min/max as decoded, the bound met.
TEST(Gltf, MeshCommandOutputPassesTheValidatorAndDecodesElsewhere) {
  const auto dir = wstest::scratch("gltf-clients");
  const int n = 161;
  std::vector<std::uint16_t> v(std::size_t(n) * n);
  for (int row = 0; row < n; ++row)
    for (int i = 0; i < n; ++i)
      v[std::size_t(row) * n + std::size_t(i)] =
          std::uint16_t(32768 + 20000 * std::sin(i * 0.05) * std::cos(row * 0.07) + 37 * ((i * 7 + row * 13) % 11));
  const auto png = exporters::encode_png_gray16(n, n, v);
  wstest::write_file(dir / "dem.png", std::string(png.begin(), png.end()));
  // The heightfield `mesh` reads: value 0 -> -50 m, 65535 -> 450 m, north row first.
  mesh::Heightfield f(n, n, 2.0, 0.0, 0.0);
  for (int row = 0; row < n; ++row)
    for (int i = 0; i < n; ++i)
      f.at(i, n - 1 - row) = float(-50.0 + 500.0 / 65535.0 * v[std::size_t(row) * n + std::size_t(i)]);

  const std::string base = "mesh " + (dir / "dem.png").string() + " --z-range -50 450 --spacing 2 ";
  ASSERT_EQ(wstest::run(base + "--max-error 0.5 --lods 2,8 --tile 64 -q -o " + (dir / "d.glb").string()).status, 0);
  ASSERT_EQ(wstest::run(base + "--max-error 0.5 --no-draco --skirt 3 -q -o " + (dir / "p.glb").string()).status, 0);
  const auto budget = wstest::run(base + "--max-triangles 3000 -o " + (dir / "b.glb").string());
  ASSERT_EQ(budget.status, 0) << budget.output;
  // Thread count and tile order never change the bytes.
  ASSERT_EQ(
      wstest::run(base + "--max-error 0.5 --lods 2,8 --tile 64 -q --threads 1 -o " + (dir / "t1.glb").string()).status,
      0);
  for (const char* f : {"", "_lod1", "_lod2"})
    EXPECT_EQ(wstest::read_file(dir / ("d" + std::string(f) + ".glb")),
              wstest::read_file(dir / ("t1" + std::string(f) + ".glb")))
        << f;

  std::string files;
  for (const char* f : {"d.glb", "d_lod1.glb", "d_lod2.glb", "p.glb", "b.glb"}) files += " " + (dir / f).string();
  const auto validation = wstest::node_tool("validate.mjs", files);
  EXPECT_EQ(validation.status, 0) << validation.output;
  std::size_t reports = 0;
  for (std::size_t at = 0; (at = validation.output.find("\"errors\":0,\"warnings\":0", at)) != std::string::npos; ++at)
    ++reports;
  EXPECT_EQ(reports, 5u) << validation.output;

  const std::vector<std::pair<std::string, double>> checks{
      {"d.glb", 0.5}, {"d_lod1.glb", 2.0}, {"d_lod2.glb", 8.0}, {"p.glb", 0.5}};
  for (const auto& [file, bound] : checks) {
    const auto decoded = wstest::node_tool("decode.mjs", (dir / file).string());
    ASSERT_EQ(decoded.status, 0) << decoded.output;
    const json d = json::parse(decoded.output);
    const bool draco = file[0] == 'd';
    EXPECT_EQ(d["extensionsRequired"].size(), draco ? 1u : 0u) << file;
    const double step = exporters::draco_position_step(bound);  // the grid of both files
    std::vector<std::array<double, 3>> all;
    std::vector<mesh::Triangle> tris;
    for (const auto& node : d["nodes"]) {
      const auto pos = node["positions"].get<std::vector<double>>();
      const auto t = node["translation"].get<std::vector<double>>();
      std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
      const auto base_index = std::uint32_t(all.size());
      for (std::size_t k = 0; k < pos.size() / 3; ++k) {
        for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], pos[3 * k + c]), hi[c] = std::max(hi[c], pos[3 * k + c]);
        const auto w = exporters::from_gltf({pos[3 * k] + t[0], pos[3 * k + 1] + t[1], pos[3 * k + 2] + t[2]});
        const int i = int(std::lround(w[0] / 2.0)), j = int(std::lround(w[1] / 2.0));
        const double below = double(f.at(i, j)) - w[2];
        EXPECT_TRUE(std::fabs(below) <= step / 2 + 1e-4 || std::fabs(below - 3.0) <= step / 2 + 1e-4)
            << file << " " << node["name"] << " " << below;
        all.push_back(w);
      }
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(node["stored_min"][c].get<double>(), lo[c]) << file << " POSITION min";
        EXPECT_EQ(node["stored_max"][c].get<double>(), hi[c]) << file << " POSITION max";
      }
      const auto idx = node["indices"].get<std::vector<std::uint32_t>>();
      for (auto tri : triangles_of(idx))
        tris.push_back({base_index + tri[0], base_index + tri[1], base_index + tri[2]});
    }
    EXPECT_LE(wstest::brute_force_error_world(f, all, tris), bound) << file;
  }
  // The budget was met and the summary says so.
  const auto nodes = exporters::read_glb(wstest::read_file(dir / "b.glb"), "b.glb");
  std::size_t surface = 0;
  for (const auto& n : nodes) surface += n.extras["triangles"].get<std::size_t>();
  EXPECT_LE(surface, 3000u);
  EXPECT_GT(surface, 2500u);
  fs::remove_all(dir);
}

TEST(Gltf, WorldBuildMeshesPassTheValidator) {
  const auto dir = wstest::scratch("gltf-world");
  std::string spec = wstest::plains_beside_mountains(R"({"width": 100})", 253);
  spec.insert(
      spec.rfind('}'),
      R"(, "export": {"meshes": {"lods": [0.5, {"max_triangles": 4000}, 8], "skirt_depth": 4, "tile_quads": 63}})");
  wstest::write_file(dir / "w.json", spec);
  std::string files;
  for (const std::string variant : {"draco", "plain"}) {
    const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / variant).string() +
                               (variant == "plain" ? " --no-draco" : ""));
    ASSERT_EQ(r.status, 0) << r.output;
    const json m = json::parse(wstest::read_file(dir / variant / "manifest.json"));
    ASSERT_EQ(m["meshes"]["terrain"].size(), 3u);
    EXPECT_LE(m["meshes"]["terrain"][1]["triangles"].get<std::size_t>(), 4000u);
    EXPECT_EQ(m["meshes"]["terrain"][1]["max_triangles"], 4000);
    for (int k = 0; k < 3; ++k)
      files += " " + (dir / variant / ("meshes/terrain_lod" + std::to_string(k) + ".glb")).string();
  }
  const auto v = wstest::node_tool("validate.mjs", files);
  EXPECT_EQ(v.status, 0) << v.output;
  const auto t = wstest::shell(WORLDSMITH_SOURCE_DIR "/tools/node_modules/.bin/gltf-transform validate " +
                               (dir / "draco/meshes/terrain_lod0.glb").string());
  EXPECT_EQ(t.status, 0) << t.output;
  fs::remove_all(dir);
}

// The terrain carries the biotope colours as a base colour texture and the roads
// an asphalt material, so that glTF clients show the world, not a white sheet.
TEST(Gltf, TerrainShowsItsBiotopeColoursAndRoadsAreAsphalt) {
  const auto dir = wstest::scratch("gltf-colours");
  json spec = json::parse(wstest::plains_beside_mountains(R"({"width": 60})", 253));
  spec["biotopes"][0]["color"] = "#c83214";
  spec["biotopes"][1]["color"] = {20, 60, 200};
  spec["layout"]["sites"][0]["y"] = 40;  // south-west and north-east: a flipped u or v shows
  spec["layout"]["sites"][1]["y"] = 210;
  spec["export"] = {{"meshes", {{"tile_quads", 63}, {"lods", {0.2, 2}}}}};
  spec["roads"] = json::parse(R"([{"name": "lane", "points": [[20, 30], [120, 120], [230, 200]], "width": 5}])");
  wstest::write_file(dir / "w.json", spec.dump());
  const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;

  // The weights as the Landscape gets them (north row first), blended independently here.
  const auto plains = exporters::read_png((dir / "out/landscape/layers/plains.png").string());
  const auto mountains = exporters::read_png((dir / "out/landscape/layers/mountains.png").string());
  auto expected = [&](double fx, double fy, int c) {  // samples, fy from the north
    const int i = std::min(int(fx), 251), j = std::min(int(fy), 251);
    const double u = fx - i, v = fy - j;
    auto at = [&](int x, int y) {
      const std::size_t k = std::size_t(y) * 253 + std::size_t(x);
      return (plains.values[k] * std::array<double, 3>{200, 50, 20}[std::size_t(c)] +
              mountains.values[k] * std::array<double, 3>{20, 60, 200}[std::size_t(c)]) /
             255.0;
    };
    return (at(i, j) * (1 - u) + at(i + 1, j) * u) * (1 - v) + (at(i, j + 1) * (1 - u) + at(i + 1, j + 1) * u) * v;
  };
  for (const char* lod : {"meshes/terrain_lod0.glb", "meshes/terrain_lod1.glb"}) {
    const auto [j, bin] = wstest::glb_chunks(wstest::read_file(dir / "out" / lod));
    ASSERT_EQ(j["materials"].size(), 1u) << lod;
    const auto& pbr = j["materials"][0]["pbrMetallicRoughness"];
    EXPECT_EQ(pbr["metallicFactor"], 0.0);
    ASSERT_EQ(pbr["baseColorTexture"]["index"], 0);
    EXPECT_EQ(j["textures"][0]["source"], 0);
    EXPECT_EQ(j["samplers"][0]["wrapS"], 33071);  // clamp: one image over the whole world
    const auto& view = j["bufferViews"][j["images"][0]["bufferView"].get<std::size_t>()];
    EXPECT_EQ(j["images"][0]["mimeType"], "image/png");
    wstest::write_file(dir / "texture.png",
                       bin.substr(view.value("byteOffset", 0), view["byteLength"].get<std::size_t>()));
    const auto tex = exporters::read_png((dir / "texture.png").string());
    ASSERT_EQ(tex.width, tex.height);
    EXPECT_EQ(tex.width & (tex.width - 1), 0) << "a power of two";
    EXPECT_GE(tex.width, 256);
    ASSERT_EQ(tex.channels, 3);
    double worst = 0;
    for (int ty = 0; ty < tex.height; ty += 7)
      for (int tx = 0; tx < tex.width; tx += 5)
        for (int c = 0; c < 3; ++c) {
          const double want = expected((tx + 0.5) / tex.width * 252, (ty + 0.5) / tex.height * 252, c);
          worst = std::max(
              worst,
              std::abs(tex.values[(std::size_t(ty) * std::size_t(tex.width) + std::size_t(tx)) * 3 + std::size_t(c)] -
                       want));
        }
    EXPECT_LE(worst, 0.51 + 1e-9) << lod;  // rounding only
  }
  const auto [roads, roads_bin] = wstest::glb_chunks(wstest::read_file(dir / "out/meshes/roads.glb"));
  ASSERT_EQ(roads["materials"].size(), 1u);
  EXPECT_EQ(roads["materials"][0]["name"], "Asphalt");
  for (int c = 0; c < 3; ++c)
    EXPECT_LT(roads["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"][c].get<double>(), 0.1);
  EXPECT_TRUE(roads["meshes"][0]["primitives"][0]["attributes"].contains("TEXCOORD_0"));
  const auto v = wstest::node_tool(
      "validate.mjs", (dir / "out/meshes/terrain_lod0.glb").string() + " " + (dir / "out/meshes/roads.glb").string());
  EXPECT_EQ(v.status, 0) << v.output;
  fs::remove_all(dir);
}

// A real DEM (integer metres, 840 m of relief; tests/data/dem), at bounds hit
// exactly by integer heights (1, 10 m) and not (4.2 m), against hmm's triangle
// counts on the same DEM (docs/PERFORMANCE.md). Errors are true maxima of
// the decoded file. Before cocircular samples kept their diagonal the 4.2 m
// mesh had 1.052x hmm's triangles.
TEST(Gltf, RealDemMeshesToItsBoundWithinTwoPercentOfHmm) {
  const auto dir = wstest::scratch("gltf-dem");
  const std::string dem = WORLDSMITH_SOURCE_DIR "/tests/data/dem/jacksboro_fault_dem.png";
  const auto image = exporters::read_png(dem);
  mesh::Heightfield f(image.width, image.height, 1.0, 0.0, 0.0);
  for (int row = 0; row < image.height; ++row)  // row 0 is the north edge
    for (int i = 0; i < image.width; ++i)
      f.at(i, image.height - 1 - row) =
          float(236 + image.values[std::size_t(row) * std::size_t(image.width) + std::size_t(i)]);
  for (const auto& [bound, hmm] : {std::pair{1.0, 231890}, std::pair{4.2, 132672}, std::pair{10.0, 56817}}) {
    const auto r = wstest::run("mesh " + dem + " --z-range 236 65771 --max-error " + std::to_string(bound) + " -q -o " +
                               (dir / "d.glb").string());
    ASSERT_EQ(r.status, 0) << r.output;
    std::vector<std::array<double, 3>> all;
    std::vector<mesh::Triangle> tris;
    for (const auto& n : exporters::read_glb(wstest::read_file(dir / "d.glb"), "d.glb")) {
      const auto w = world_positions(n);
      const auto base = std::uint32_t(all.size());
      all.insert(all.end(), w.begin(), w.end());
      for (auto t : triangles_of(n.mesh.indices)) tris.push_back({base + t[0], base + t[1], base + t[2]});
    }
    EXPECT_LE(wstest::brute_force_error_world(f, all, tris), bound * (1.0 + 1e-9)) << bound << " m";
    EXPECT_LE(double(tris.size()), 1.02 * hmm) << tris.size() << " triangles at " << bound << " m";
  }
  fs::remove_all(dir);
}
