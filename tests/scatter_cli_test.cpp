// The scatter stage through `worldsmith build`, checked on the files it writes
// and independently of the code that placed the instances: bases on the
// shipped terrain and road meshes, the rules, no crossing meshes (CGAL), the
// glTF clients, determinism, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "exporters/gltf.h"
#include "exporters/png.h"
#include "qa/mesh_checks.h"
#include "test_util.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace worldsmith;
using V3 = std::array<double, 3>;

V3 apply(const std::array<double, 16>& m, const V3& p) {
  V3 r{};
  for (int k = 0; k < 3; ++k)
    r[std::size_t(k)] =
        m[std::size_t(k)] * p[0] + m[std::size_t(4 + k)] * p[1] + m[std::size_t(8 + k)] * p[2] + m[std::size_t(12 + k)];
  return r;
}
std::array<double, 16> multiply(const std::array<double, 16>& a, const std::array<double, 16>& b) {
  std::array<double, 16> c{};
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row)
      for (int k = 0; k < 4; ++k)
        c[std::size_t(col * 4 + row)] += a[std::size_t(k * 4 + row)] * b[std::size_t(col * 4 + k)];
  return c;
}

// A box of side `side` standing on the origin, glTF axes (Y up), named `name`.
exporters::Node box(const std::string& name, float side) {
  exporters::Node n;
  n.name = name;
  const float h = side / 2;
  const float v[8][3] = {{-h, 0, -h},    {h, 0, -h},    {h, 0, h},    {-h, 0, h},
                         {-h, side, -h}, {h, side, -h}, {h, side, h}, {-h, side, h}};
  for (const auto& p : v) n.mesh.positions.insert(n.mesh.positions.end(), p, p + 3);
  // Counter-clockwise from outside (glTF is right-handed, Y up).
  n.mesh.indices = {0, 1, 2, 0, 2, 3, 4, 6, 5, 4, 7, 6, 0, 4, 5, 0, 5, 1,
                    1, 5, 6, 1, 6, 2, 2, 6, 7, 2, 7, 3, 3, 7, 4, 3, 4, 0};
  return n;
}

// A 1 m crate, an asset file of our own; with a UE collision box (UCX_) of `collision` metres if > 0.
void write_cube(const fs::path& path, float collision = 0.0f) {
  std::vector<exporters::Node> nodes{box("crate", 1.0f)};
  if (collision > 0.0f) nodes.push_back(box("UCX_crate", collision));
  std::vector<exporters::EncodedPrimitive> enc;
  for (const auto& n : nodes) enc.push_back(exporters::encode_primitive(n.mesh, std::nullopt));
  wstest::write_file(path, exporters::assemble_glb(nodes, enc, "crate", "test"));
}

std::string world(const std::string& scatter) {
  return R"({"size": 253, "spacing": 1.0,
    "biotopes": [{"name": "downs", "noise": {"octaves": 4, "amplitude": 6, "frequency": 0.012}},
                 {"name": "rough", "base_height": 4, "noise": {"octaves": 5, "amplitude": 14, "frequency": 0.02, "seed": 4}}],
    "layout": {"type": "manual_voronoi", "sites": [{"x": 60, "y": 126, "biotope": "downs"}, {"x": 200, "y": 126, "biotope": "rough"}]},
    "blend": {"width": 60},
    "export": {"meshes": {"tile_quads": 63, "lods": [0.1, 0.8]}},
    "roads": [{"name": "lane", "points": [[10, 40], [120, 90], [240, 60]], "width": 5, "max_grade": 0.2}],
    "scatter": )" +
         scatter + "}";
}

const char* kSpecies = R"({"write_rejected": true, "species": [
    {"name": "rock", "asset": "builtin:rock", "biotopes": ["rough"], "density": 400, "spacing": 1.2, "slope": [3, 40],
     "road_distance": [1.5, null], "priority": 2, "priority_radius": 1.5, "scale": [0.5, 1.4], "align": 1, "seed": 1},
    {"name": "crate", "asset": "crate.glb", "biotopes": {"downs": 1.0, "rough": 0.5}, "density": 120, "spacing": 2,
     "altitude": [-100, 8], "yaw": [0, 90], "scale": [0.6, 1.2], "seed": 2},
    {"name": "bush", "asset": "builtin:bush", "biotopes": ["downs", "rough"], "density": 900, "spacing": 0.6,
     "slope": [0, 25], "road_distance": [-100, null], "priority": -1, "align": 0.5, "seed": 3,
     "density_noise": {"octaves": 2, "amplitude": 1.0, "frequency": 0.02, "seed": 9}}]})";

struct Row {
  std::string species;
  V3 p{};  // world metres
};

std::vector<Row> read_csv(const fs::path& path) {
  std::istringstream in(wstest::read_file(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "species,asset,x_cm,y_cm,z_cm,qx,qy,qz,qw,pitch,yaw,roll,scale_x,scale_y,scale_z");
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) f.push_back(c);
    EXPECT_EQ(f.size(), 15u) << line;
    if (f.size() != 15) continue;
    rows.push_back(
        {f[0], {std::stod(f[2]) / 100.0, -std::stod(f[3]) / 100.0, std::stod(f[4]) / 100.0}});  // UE cm -> world m
  }
  return rows;
}

// The triangles of a written GLB in world metres (node transforms applied).
struct Soup {
  std::vector<V3> p;
  std::vector<mesh::Triangle> t;
  std::vector<std::size_t> owner;  // instance (or primitive) per triangle
};
void add_file(const fs::path& file, Soup& s, bool instanced) {
  std::size_t owner = s.owner.empty() ? 0 : s.owner.back() + 1;
  for (const auto& prim : exporters::read_gltf_file(file.string())) {
    ASSERT_TRUE(prim.defects.empty()) << prim.defects.front();
    const std::size_t n = instanced && prim.instances ? prim.instances->count() : 1;
    for (std::size_t k = 0; k < n; ++k, ++owner) {
      const auto m = instanced && prim.instances
                         ? multiply(prim.to_world, exporters::instance_matrix(*prim.instances, k))
                         : prim.to_world;
      const auto base = std::uint32_t(s.p.size());
      for (std::size_t v = 0; v < prim.data.vertex_count(); ++v)
        s.p.push_back(exporters::from_gltf(
            apply(m, {prim.data.positions[3 * v], prim.data.positions[3 * v + 1], prim.data.positions[3 * v + 2]})));
      for (std::size_t i = 0; i + 2 < prim.data.indices.size(); i += 3) {
        s.t.push_back({base + prim.data.indices[i], base + prim.data.indices[i + 1], base + prim.data.indices[i + 2]});
        s.owner.push_back(owner);
      }
    }
  }
}

// Highest surface of a soup under (x, y), with the normal of that triangle.
struct Ground {
  Soup soup;
  std::map<std::pair<int, int>, std::vector<std::size_t>> cells;  // 4 m buckets
  void index() {
    for (std::size_t k = 0; k < soup.t.size(); ++k) {
      double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
      for (const auto v : soup.t[k])
        for (int a = 0; a < 2; ++a)
          lo[a] = std::min(lo[a], soup.p[v][std::size_t(a)]), hi[a] = std::max(hi[a], soup.p[v][std::size_t(a)]);
      for (int j = int(std::floor(lo[1] / 4)); j <= int(std::floor(hi[1] / 4)); ++j)
        for (int i = int(std::floor(lo[0] / 4)); i <= int(std::floor(hi[0] / 4)); ++i) cells[{i, j}].push_back(k);
    }
  }
  std::optional<std::pair<double, V3>> at(double x, double y) const {
    std::optional<std::pair<double, V3>> best;
    const auto it = cells.find({int(std::floor(x / 4)), int(std::floor(y / 4))});
    if (it == cells.end()) return best;
    for (const auto k : it->second) {
      const V3 &a = soup.p[soup.t[k][0]], &b = soup.p[soup.t[k][1]], &c = soup.p[soup.t[k][2]];
      const double d = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
      if (std::abs(d) < 1e-12) continue;
      const double u = ((x - a[0]) * (c[1] - a[1]) - (y - a[1]) * (c[0] - a[0])) / d;
      const double v = ((b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])) / d;
      if (u < -1e-9 || v < -1e-9 || u + v > 1 + 1e-9) continue;
      const double z = a[2] + u * (b[2] - a[2]) + v * (c[2] - a[2]);
      V3 n{(b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]),
           (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]), d};
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      for (auto& q : n) q /= (d < 0 ? -len : len);
      if (!best || z > best->first) best = {{z, n}};
    }
    return best;
  }
};

// Open edges of the road meshes: the deck outlines.
std::vector<std::array<double, 4>> open_edges(const Soup& s) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> count;
  for (const auto& t : s.t)
    for (int e = 0; e < 3; ++e) ++count[std::minmax(t[std::size_t(e)], t[std::size_t((e + 1) % 3)])];
  std::vector<std::array<double, 4>> out;
  for (const auto& [e, n] : count)
    if (n == 1) out.push_back({s.p[e.first][0], s.p[e.first][1], s.p[e.second][0], s.p[e.second][1]});
  return out;
}
double distance_to(const std::vector<std::array<double, 4>>& edges, double x, double y) {
  double best = 1e300;
  for (const auto& g : edges) {
    const double ux = g[2] - g[0], uy = g[3] - g[1], l2 = ux * ux + uy * uy;
    const double t = std::clamp(l2 > 0 ? ((x - g[0]) * ux + (y - g[1]) * uy) / l2 : 0.0, 0.0, 1.0);
    best = std::min(best, std::hypot(g[0] + t * ux - x, g[1] + t * uy - y));
  }
  return best;
}

// The Landscape as UE draws it, rebuilt from the pack alone: heightmap.png
// decoded with the manifest's import settings by UE's formula (location.z +
// (v - 32768) * scale.z / 128 cm), each quad cut into the two triangles of
// UE's landscape index buffers (LandscapeRender.cpp: 00-11-10 and 00-01-11,
// X = image column, Y = image row = UE +Y = south).
Ground unreal_landscape(const fs::path& pack, const json& manifest) {
  const auto image = exporters::read_png((pack / "landscape/heightmap.png").string());
  const auto& l = manifest["ue5"]["landscape"];
  const auto loc = l["location_cm"].get<std::array<double, 3>>();
  const auto scale = l["scale"].get<std::array<double, 3>>();
  Ground g;
  for (int Y = 0; Y < image.height; ++Y)
    for (int X = 0; X < image.width; ++X) {
      const double z_cm =
          loc[2] + (double(image.values[std::size_t(Y) * std::size_t(image.width) + std::size_t(X)]) - 32768.0) *
                       scale[2] / 128.0;
      g.soup.p.push_back(
          {(loc[0] + X * scale[0]) / 100.0, -(loc[1] + Y * scale[1]) / 100.0, z_cm / 100.0});  // UE cm -> world m
    }
  const auto at = [&](int X, int Y) { return std::uint32_t(Y * image.width + X); };
  for (int Y = 0; Y + 1 < image.height; ++Y)
    for (int X = 0; X + 1 < image.width; ++X) {
      g.soup.t.push_back({at(X, Y), at(X + 1, Y + 1), at(X + 1, Y)});
      g.soup.t.push_back({at(X, Y), at(X, Y + 1), at(X + 1, Y + 1)});
    }
  g.index();
  return g;
}

TEST(ScatterCli, InstancesSitOnTheShippedMeshesFollowTheRulesAndNeverIntersect) {
  const auto dir = wstest::scratch("scatter-cli");
  write_cube(dir / "crate.glb");
  wstest::write_file(dir / "w.json", world(kSpecies));
  const auto a = wstest::run("build " + (dir / "w.json").string() + " -q --threads 1 -o " + (dir / "a").string());
  ASSERT_EQ(a.status, 0) << a.output;
  const auto b =
      wstest::run("build " + (dir / "w.json").string() + " -q --threads 2 --tile-size 50 -o " + (dir / "b").string());
  ASSERT_EQ(b.status, 0) << b.output;
  for (const char* f : {"scatter/instances.csv", "scatter/instances_datatable.csv", "scatter/instances.json",
                        "scatter/instances.glb", "scatter/rejected.csv", "preview/preview.png", "preview/rejected.png"})
    EXPECT_EQ(wstest::read_file(dir / "a" / f), wstest::read_file(dir / "b" / f)) << f;
  // Draco is a container choice: the same world without it, the same tables, the same triangles.
  const auto c = wstest::run("build " + (dir / "w.json").string() + " -q --no-draco -o " + (dir / "c").string());
  ASSERT_EQ(c.status, 0) << c.output;
  for (const char* f :
       {"scatter/instances.csv", "scatter/instances_datatable.csv", "scatter/instances.json", "scatter/rejected.csv"})
    EXPECT_EQ(wstest::read_file(dir / "a" / f), wstest::read_file(dir / "c" / f)) << f;
  {
    const json ma = json::parse(wstest::read_file(dir / "a/manifest.json")),
               mc = json::parse(wstest::read_file(dir / "c/manifest.json"));
    ASSERT_EQ(ma["meshes"]["terrain"].size(), mc["meshes"]["terrain"].size());
    for (std::size_t k = 0; k < ma["meshes"]["terrain"].size(); ++k) {
      EXPECT_EQ(ma["meshes"]["terrain"][k]["triangles"], mc["meshes"]["terrain"][k]["triangles"]) << k;
      EXPECT_EQ(ma["meshes"]["terrain"][k]["max_error_m"], mc["meshes"]["terrain"][k]["max_error_m"]) << k;
    }
    for (const char* f : {"meshes/terrain_lod0.glb", "meshes/roads.glb", "scatter/instances.glb"}) {
      const auto pa = exporters::read_gltf_file((dir / "a" / f).string()),
                 pc = exporters::read_gltf_file((dir / "c" / f).string());
      ASSERT_EQ(pa.size(), pc.size()) << f;
      for (std::size_t k = 0; k < pa.size(); ++k) {
        EXPECT_EQ(pa[k].data.positions, pc[k].data.positions) << f;
        EXPECT_EQ(pa[k].data.indices, pc[k].data.indices) << f;
      }
    }
  }

  const json m = json::parse(wstest::read_file(dir / "a/manifest.json"));
  EXPECT_TRUE(m["qa"]["passed"].get<bool>());
  const auto rows = read_csv(dir / "a/scatter/instances.csv");
  std::map<std::string, std::size_t> per;
  for (const auto& r : rows) ++per[r.species];
  std::size_t rejected = 0;
  for (const auto& s : m["scatter"]["species"]) {
    EXPECT_EQ(per[s["name"].get<std::string>()], s["placed"].get<std::size_t>()) << s["name"];
    EXPECT_GT(s["placed"].get<std::size_t>(), 100u) << s["name"];
    for (const auto& [reason, n] : s["rejected"].items()) rejected += n.get<std::size_t>();
  }
  EXPECT_GT(m["scatter"]["species"][0]["rejected"]["priority"].get<int>() +
                m["scatter"]["species"][2]["rejected"]["priority"].get<int>(),
            0);
  const std::string rej = wstest::read_file(dir / "a/scatter/rejected.csv");
  EXPECT_EQ(std::size_t(std::count(rej.begin(), rej.end(), '\n')), rejected + 1);

  // instances.json: the CSV's rows (location_cm the same numbers) with each base's height on the meshes.
  const json ij = json::parse(wstest::read_file(dir / "a/scatter/instances.json"));
  std::map<std::string, std::vector<double>> mesh_z;  // per species, in file order
  for (const auto& s : ij["species"]) mesh_z[s["name"].get<std::string>()] = s["mesh_z_cm"].get<std::vector<double>>();
  std::map<std::string, std::size_t> seen;
  std::vector<double> row_mesh_z;
  for (const auto& r : rows) row_mesh_z.push_back(mesh_z[r.species].at(seen[r.species]++) / 100.0);

  // Bases on the meshes as shipped, within 1 cm, and the rules measured there.
  Ground g;
  add_file(dir / "a/meshes/terrain_lod0.glb", g.soup, false);
  Soup roads;
  add_file(dir / "a/meshes/roads.glb", roads, false);
  const auto outline = open_edges(roads);
  g.soup.t.reserve(g.soup.t.size() + roads.t.size());
  const auto base = std::uint32_t(g.soup.p.size());
  g.soup.p.insert(g.soup.p.end(), roads.p.begin(), roads.p.end());
  for (const auto& t : roads.t) g.soup.t.push_back({t[0] + base, t[1] + base, t[2] + base});
  g.index();
  Ground deck;
  deck.soup = roads;
  deck.index();
  const Ground ue = unreal_landscape(dir / "a", m);
  double worst_ue = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& r = rows[k];
    const auto h = g.at(r.p[0], r.p[1]);
    ASSERT_TRUE(h) << r.species << " at " << r.p[0] << ", " << r.p[1];
    ASSERT_NEAR(row_mesh_z[k], h->first, 0.01) << r.species << " at " << r.p[0] << ", " << r.p[1];
    // The CSV stands on the Landscape as UE draws it, or on a deck above it, to the file's 0.001 cm.
    const auto l = ue.at(r.p[0], r.p[1]);
    ASSERT_TRUE(l);
    const auto d = deck.at(r.p[0], r.p[1]);
    const double want = d && h->first == d->first ? std::max(l->first, d->first) : l->first;
    worst_ue = std::max(worst_ue, std::abs(r.p[2] - want));
    const double slope = std::acos(std::min(1.0, h->second[2])) * 180.0 / M_PI;
    if (r.species == "rock") {
      EXPECT_GE(slope, 3.0 - 0.01);
      EXPECT_LE(slope, 40.0 + 0.01);
      EXPECT_GE(distance_to(outline, r.p[0], r.p[1]), 1.5 - 1e-3);
    } else if (r.species == "bush") {
      EXPECT_LE(slope, 25.0 + 0.01);
    } else {
      EXPECT_LE(r.p[2], 8.0 + 1e-6);
    }
  }

  EXPECT_LT(worst_ue, 2e-5) << "metres off the UE Landscape";

  // No two instances' meshes cross, nor an instance and a road (CGAL on instances.glb as written).
  Soup all;
  add_file(dir / "a/scatter/instances.glb", all, true);
  const std::size_t instances = all.owner.back() + 1;
  EXPECT_EQ(instances, rows.size());
  const auto rb = std::uint32_t(all.p.size());
  all.p.insert(all.p.end(), roads.p.begin(), roads.p.end());
  for (const auto& t : roads.t) all.t.push_back({t[0] + rb, t[1] + rb, t[2] + rb}), all.owner.push_back(SIZE_MAX);
  std::size_t crossing = 0;
  for (const auto& [p, q] : qa::self_intersections(all.p, all.t))
    crossing += all.owner[p] != all.owner[q] && !(all.owner[p] == SIZE_MAX && all.owner[q] == SIZE_MAX);
  EXPECT_EQ(crossing, 0u);

  // What glTF clients say.
  const auto v = wstest::node_tool("validate.mjs", (dir / "a/scatter/instances.glb").string());
  EXPECT_EQ(v.status, 0) << v.output;
  const auto t = wstest::shell(WORLDSMITH_SOURCE_DIR "/tools/node_modules/.bin/gltf-transform validate " +
                               (dir / "a/scatter/instances.glb").string());
  EXPECT_EQ(t.status, 0) << t.output;
  fs::remove_all(dir);
}

// A UCX_ node in an asset file is its collision mesh: 3 m boxes around 1 m crates keep them 3 m apart (or stacked).
TEST(ScatterCli, AnAssetFilesUeCollisionNodeCollidesAndIsNotDrawn) {
  const auto dir = wstest::scratch("scatter-ucx");
  write_cube(dir / "crate.glb", 3.0f);
  wstest::write_file(dir / "w.json",
                     world(R"({"species": [{"name": "crate", "asset": "crate.glb", "biotopes": ["downs", "rough"],
      "density": 600, "spacing": 0.5, "yaw": [0, 0], "road_distance": [-1000, null], "seed": 5}]})"));
  const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rows = read_csv(dir / "out/scatter/instances.csv");
  ASSERT_GT(rows.size(), 500u);
  for (std::size_t a = 0; a < rows.size(); ++a)
    for (std::size_t b = a + 1; b < rows.size(); ++b)
      ASSERT_GE(std::max({std::abs(rows[a].p[0] - rows[b].p[0]), std::abs(rows[a].p[1] - rows[b].p[1]),
                          std::abs(rows[a].p[2] - rows[b].p[2])}),
                3.0 - 0.05);  // upright 3 m boxes do not overlap
  const auto prims = exporters::read_gltf_file((dir / "out/scatter/instances.glb").string());
  ASSERT_EQ(prims.size(), 1u);
  EXPECT_EQ(prims[0].data.vertex_count(), 8u);  // the crate, not its collision box
  fs::remove_all(dir);
}

TEST(ScatterCli, BadScatterInputIsRefusedByNameWithNoOutput) {
  const auto dir = wstest::scratch("scatter-bad");
  write_cube(dir / "crate.glb");
  wstest::write_file(dir / "junk.glb", std::string("glTF\x02\0\0\0garbage", 15));
  auto species = [](const std::string& fields) {
    return R"({"species": [{"name": "s", "biotopes": ["downs"], "density": 10, )" + fields + "}]}";
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {species(R"("asset": "missing.glb")"), "/scatter/species/0/asset"},
      {species(R"("asset": "junk.glb")"), "/scatter/species/0/asset"},
      {R"({"species": [{"name": "s", "asset": "builtin:rock", "biotopes": ["downs"], "density": -1}]})",
       "/scatter/species/0/density"},
      {species(R"("asset": "builtin:rock", "spacing": 0)"), "/scatter/species/0/spacing"},
      {R"({"species": [{"name": "s", "asset": "builtin:rock", "biotopes": ["dwons"], "density": 1}]})",
       "/scatter/species/0/biotopes"},
      {species(R"("asset": "builtin:rokc")"), "/scatter/species/0/asset"},
      {species(R"("asset": "crate.glb", "collision": "junk.glb")"), "/scatter/species/0/collision"},
      {species(R"("asset": "builtin:tree", "scale": [500, 1000])"), "each candidate would have about"},
  };
  for (const auto& [scatter, field] : cases) {
    wstest::write_file(dir / "w.json", world(scatter));
    fs::remove_all(dir / "out");
    const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
    EXPECT_EQ(r.status, 2) << scatter << "\n" << r.output;
    EXPECT_NE(r.output.find(field), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out")) << scatter;
  }
  fs::remove_all(dir);
}

}  // namespace
