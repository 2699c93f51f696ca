// Scattered instances' files: UE transforms (against UE's own rotator and
// quaternion formulas), the CSVs and JSON, and instances.glb with
// EXT_mesh_gpu_instancing read back by our reader, the Khronos validator and glTF-Transform.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <set>

#include "exporters/gltf.h"
#include "exporters/instance_files.h"
#include "mesh/error.h"
#include "scatter/asset.h"
#include "test_util.h"

using namespace worldsmith;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Mat3 = std::array<std::array<double, 3>, 3>;  // [row][col]
constexpr double kRad = std::numbers::pi / 180.0;

// A rotation (column vectors) of a unit quaternion (x, y, z, w).
Mat3 matrix_of(const std::array<double, 4>& q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  return {{{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
           {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
           {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}}};
}

// Instance::rotation is column-major.
std::array<double, 9> column_major(const Mat3& m) {
  std::array<double, 9> r;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 3; ++k) r[std::size_t(3 * c + k)] = m[std::size_t(k)][std::size_t(c)];
  return r;
}

Mat3 rotation_of(const scatter::Instance& in) {
  Mat3 m;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) m[std::size_t(r)][std::size_t(c)] = in.rotation[std::size_t(3 * c + r)];
  return m;
}

// UE's FRotationMatrix(Pitch, Yaw, Roll), rows (UE multiplies row vectors: row k is the image of axis k).
Mat3 f_rotation_matrix(double pitch_deg, double yaw_deg, double roll_deg) {
  const double SP = std::sin(pitch_deg * kRad), CP = std::cos(pitch_deg * kRad), SY = std::sin(yaw_deg * kRad),
               CY = std::cos(yaw_deg * kRad), SR = std::sin(roll_deg * kRad), CR = std::cos(roll_deg * kRad);
  return {{{CP * CY, CP * SY, SP},
           {SR * SP * CY - CR * SY, SR * SP * SY + CR * CY, -SR * CP},
           {-(CR * SP * CY + SR * SY), CY * SR - CR * SP * SY, CR * CP}}};
}

// UE's FQuat -> matrix (FQuatRotationTranslationMatrix), rows as above.
Mat3 f_quat_matrix(const std::array<double, 4>& q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  return {{{1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)},
           {2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)},
           {2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)}}};
}

// F * R * F as UE's rows: row k = column k of F R F.
Mat3 ue_rows(const Mat3& r) {
  const double f[3] = {1, -1, 1};
  Mat3 rows;
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 3; ++c) rows[std::size_t(k)][std::size_t(c)] = f[c] * r[std::size_t(c)][std::size_t(k)] * f[k];
  return rows;
}

double max_diff(const Mat3& a, const Mat3& b) {
  double d = 0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      d = std::max(d, std::fabs(a[std::size_t(r)][std::size_t(c)] - b[std::size_t(r)][std::size_t(c)]));
  return d;
}

std::array<double, 4> random_quaternion(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::array<double, 4> q{n(rng), n(rng), n(rng), n(rng)};
  const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& c : q) c /= len;
  return q;
}

// Upright with a yaw, tilted by up to `tilt` degrees about a random horizontal axis, as scatter aligns them.
Mat3 tilted(std::mt19937_64& rng, double tilt_deg) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double yaw = 2 * std::numbers::pi * u(rng), axis = 2 * std::numbers::pi * u(rng),
               tilt = tilt_deg * kRad * u(rng);
  const Mat3 z = matrix_of({0, 0, std::sin(yaw / 2), std::cos(yaw / 2)});
  const Mat3 t =
      matrix_of({std::cos(axis) * std::sin(tilt / 2), std::sin(axis) * std::sin(tilt / 2), 0, std::cos(tilt / 2)});
  Mat3 m{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k)
        m[std::size_t(r)][std::size_t(c)] += t[std::size_t(r)][std::size_t(k)] * z[std::size_t(k)][std::size_t(c)];
  return m;
}

scatter::Instance instance(int species, std::array<double, 3> p, const Mat3& r, double s) {
  scatter::Instance in;
  in.species = species;
  in.position = p;
  in.rotation = column_major(r);
  in.scale = s;
  return in;
}

const Mat3 kIdentity{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};

// A forest of three species (bush gets none): random places over 2 km, yaws, tilts up to 30 degrees, scales.
std::vector<scatter::Instance> forest(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<scatter::Instance> out;
  const int species[3] = {0, 1, 3};
  for (int s : species)
    for (std::size_t k = 0; k < n; ++k)
      out.push_back(instance(s, {-1000 + 2000 * u(rng), -1000 + 2000 * u(rng), 50 + 300 * u(rng)}, tilted(rng, 30),
                             0.5 + u(rng)));
  return out;
}

const std::vector<std::string> kNames{"oak", "boulder", "shrub", "meadow"};
std::vector<scatter::Asset> assets() {
  std::vector<scatter::Asset> a;
  for (const char* n : {"tree", "rock", "bush", "grass"}) a.push_back(*scatter::builtin_asset(n));
  return a;
}
std::vector<std::string> asset_names() {
  std::vector<std::string> n;
  for (const auto& a : assets()) n.push_back(a.name);
  return n;
}

json glb_json(const std::string& bytes) { return wstest::glb_chunks(bytes).first; }

// The GLB with its JSON chunk replaced (BIN chunk kept, chunks re-padded).
std::string with_json(const std::string& bytes, const json& j) {
  std::uint32_t length;
  std::memcpy(&length, bytes.data() + 12, 4);
  std::string text = j.dump();
  while (text.size() % 4) text += ' ';
  const std::string bin = bytes.substr(20 + length);
  std::string out(20, '\0');
  auto put = [&](std::size_t at, std::uint32_t v) { std::memcpy(out.data() + at, &v, 4); };
  out.replace(0, 4, "glTF");
  put(4, 2);
  put(8, std::uint32_t(20 + text.size() + bin.size()));
  put(12, std::uint32_t(text.size()));
  put(16, 0x4E4F534Au);
  return out + text + bin;
}

}  // namespace

TEST(InstanceUe, RotatorAndQuaternionReproduceTheRotationInUeAxes) {
  std::mt19937_64 rng(7);
  for (int k = 0; k < 2000; ++k) {
    // Half arbitrary rotations (upside down included), half as scatter makes them (upright, tilted).
    const Mat3 r = k % 2 ? matrix_of(random_quaternion(rng)) : tilted(rng, 45);
    const auto t = exporters::ue_transform(instance(0, {0, 0, 0}, r, 1));
    const Mat3 want = ue_rows(r);
    EXPECT_LT(max_diff(f_rotation_matrix(t.pitch, t.yaw, t.roll), want), 1e-9) << k;
    EXPECT_LT(max_diff(f_quat_matrix(t.quat), want), 1e-9) << k;
    EXPECT_NEAR(std::hypot(std::hypot(t.quat[0], t.quat[1]), std::hypot(t.quat[2], t.quat[3])), 1.0, 1e-12);
    EXPECT_LE(std::fabs(t.pitch), 90.0);
    EXPECT_LE(std::fabs(t.yaw), 180.0);
    EXPECT_LE(std::fabs(t.roll), 180.0);
  }
}

TEST(InstanceUe, KnownRotationsBecomeUeRotators) {
  for (double theta : {0.0, 30.0, 90.0, 135.0, -60.0}) {
    // +theta about world Z, counter-clockwise seen from above (east turns to north): UE yaw -theta (UE Y is south).
    const auto t = exporters::ue_transform(
        instance(0, {0, 0, 0}, matrix_of({0, 0, std::sin(theta * kRad / 2), std::cos(theta * kRad / 2)}), 1));
    EXPECT_NEAR(t.yaw, -theta, 1e-9) << theta;
    EXPECT_NEAR(t.pitch, 0.0, 1e-9);
    EXPECT_NEAR(t.roll, 0.0, 1e-9);
  }
  // +20 degrees about world X (east; north tips up): UE roll +20. About world Y (north; east tips down): UE pitch -20.
  const double h = 10 * kRad;
  const auto rx = exporters::ue_transform(instance(0, {0, 0, 0}, matrix_of({std::sin(h), 0, 0, std::cos(h)}), 1));
  EXPECT_NEAR(rx.roll, 20.0, 1e-9);
  EXPECT_NEAR(rx.pitch, 0.0, 1e-9);
  EXPECT_NEAR(rx.yaw, 0.0, 1e-9);
  const auto ry = exporters::ue_transform(instance(0, {0, 0, 0}, matrix_of({0, std::sin(h), 0, std::cos(h)}), 1));
  EXPECT_NEAR(ry.pitch, -20.0, 1e-9);
  EXPECT_NEAR(ry.roll, 0.0, 1e-9);
  EXPECT_NEAR(ry.yaw, 0.0, 1e-9);
  const auto place = exporters::ue_transform(instance(0, {12.5, 40.25, -3}, kIdentity, 2));
  EXPECT_EQ(place.location_cm, (std::array<double, 3>{1250, -4025, -300}));
  EXPECT_EQ(place.scale, (std::array<double, 3>{2, 2, 2}));
  EXPECT_EQ(place.quat, (std::array<double, 4>{0, 0, 0, 1}));
}

// UE's glTF importer turns glTF (x, y, z) m into UE (x, z, y) * 100 cm, so a
// mesh from instances.glb has UE vertices 100 * (x, -y, z) of the asset's
// own. Placed with the UE transform (FRotationMatrix or the quaternion), every
// vertex must land where the instance puts it in the world, converted to UE.
TEST(InstanceUe, TransformPlacesTheImportedMeshWhereTheWorldHasIt) {
  std::mt19937_64 rng(11);
  const auto tree = *scatter::builtin_asset("tree");
  for (int k = 0; k < 200; ++k) {
    const Mat3 r = k % 2 ? matrix_of(random_quaternion(rng)) : tilted(rng, 30);
    const auto in = instance(0, {-300.0 + k, 250.0 - 2 * k, 80.0 + 0.5 * k}, r, 0.5 + 0.01 * k);
    const auto t = exporters::ue_transform(in);
    const Mat3 m = f_rotation_matrix(t.pitch, t.yaw, t.roll), q = f_quat_matrix(t.quat);
    for (std::size_t v = 0; v < tree.render.positions.size(); v += 7) {
      const auto& p = tree.render.positions[v];
      const auto g = exporters::to_gltf({p[0], p[1], p[2]});
      const std::array<double, 3> mesh_ue{100 * g[0], 100 * g[2],
                                          100 * g[1]};  // what UE's importer makes of the vertex
      std::array<double, 3> world{};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          world[std::size_t(a)] += r[std::size_t(a)][std::size_t(b)] * in.scale * p[std::size_t(b)];
      const std::array<double, 3> want{100 * (in.position[0] + world[0]), -100 * (in.position[1] + world[1]),
                                       100 * (in.position[2] + world[2])};
      for (const Mat3* rows : {&m, &q})
        for (int c = 0; c < 3; ++c) {
          double got = t.location_cm[std::size_t(c)];
          for (int a = 0; a < 3; ++a)
            got += mesh_ue[std::size_t(a)] * t.scale[std::size_t(a)] * (*rows)[std::size_t(a)][std::size_t(c)];
          EXPECT_NEAR(got, want[std::size_t(c)], 1e-6) << k << " " << v << " " << c;
        }
    }
  }
}

TEST(InstanceFiles, CsvHasTheExactColumnsAndRows) {
  // East turned to north (+90 degrees about Z): UE yaw -90.
  const Mat3 quarter{{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}};
  const std::vector<scatter::Instance> in{instance(0, {1.5, -2.25, 10}, quarter, 1.25),
                                          instance(1, {-0.001, 0.0000001, 0}, kIdentity, 1)};
  const std::vector<std::string> names{"tree", "odd, \"one\""}, files{"builtin:tree", "assets/rock.glb"};
  const std::string rows =
      "tree,builtin:tree,150.000,225.000,1000.000,0.000000000,0.000000000,-0.707106781,0.707106781,0.000000,-90.000000,"
      "0.000000,1.250000,1.250000,1.250000\n"
      "\"odd, "
      "\"\"one\"\"\",assets/"
      "rock.glb,-0.100,0.000,0.000,0.000000000,0.000000000,0.000000000,1.000000000,0.000000,0.000000,0.000000,1.000000,"
      "1.000000,1.000000\n";
  const std::string header = "species,asset,x_cm,y_cm,z_cm,qx,qy,qz,qw,pitch,yaw,roll,scale_x,scale_y,scale_z\n";
  EXPECT_EQ(exporters::instances_csv(in, names, files), header + rows);
  // The DataTable file: a unique row name first (UE takes the first column as the row name).
  const std::string table = exporters::instances_datatable_csv(in, names, files);
  EXPECT_EQ(table, "Name," + header + "tree_0," + rows.substr(0, rows.find('\n') + 1) + "odd___one__1," +
                       rows.substr(rows.find('\n') + 1));
  EXPECT_EQ(exporters::instances_csv({}, names, files), header);
  const std::vector<scatter::Instance> bad{instance(2, {0, 0, 0}, kIdentity, 1)};
  EXPECT_THROW(exporters::instances_csv(bad, names, files), std::invalid_argument);
}

TEST(InstanceFiles, DataTableRowNamesAreUniqueAcrossSpecies) {
  const auto in = forest(50, 3);
  const std::string table = exporters::instances_datatable_csv(in, kNames, asset_names());
  std::set<std::string> seen;
  std::size_t rows = 0;
  for (std::size_t at = table.find('\n') + 1; at < table.size(); at = table.find('\n', at) + 1, ++rows)
    EXPECT_TRUE(seen.insert(table.substr(at, table.find(',', at) - at)).second);
  EXPECT_EQ(rows, in.size());
}

TEST(InstanceFiles, RejectedCsvNamesSpeciesAndReason) {
  std::vector<scatter::Rejected> r(2);
  r[0].species = 1, r[0].position = {2, 3, 4}, r[0].reason = scatter::Reason::collision;
  r[1].species = 0, r[1].position = {-0.5, -0.25, 100.125}, r[1].reason = scatter::Reason::relative_height;
  EXPECT_EQ(exporters::rejected_csv(r, {"fern", "pine"}),
            "species,reason,x_cm,y_cm,z_cm\npine,collision,200.000,-300.000,400.000\nfern,relative_height,-50.000,25."
            "000,10012.500\n");
}

TEST(InstanceFiles, JsonParsesBackToTheSameTransforms) {
  auto in = forest(40, 5);
  std::swap(in[3], in[70]);  // species interleaved: the file still groups them, in order within each
  const json j = json::parse(exporters::instances_json(in, kNames, asset_names()));
  EXPECT_EQ(j["units"], "cm");
  EXPECT_EQ(j["axes"], "UE (X east, Y south, Z up, left-handed)");
  ASSERT_EQ(j["species"].size(), 4u);
  const auto names = asset_names();
  for (int s = 0; s < 4; ++s) {
    const auto& sp = j["species"][std::size_t(s)];
    EXPECT_EQ(sp["name"], kNames[std::size_t(s)]);
    EXPECT_EQ(sp["asset"], names[std::size_t(s)]);
    std::vector<const scatter::Instance*> mine;
    for (const auto& i : in)
      if (i.species == s) mine.push_back(&i);
    ASSERT_EQ(sp["count"].get<std::size_t>(), mine.size());
    ASSERT_EQ(sp["location_cm"].size(), 3 * mine.size());
    ASSERT_EQ(sp["quat_xyzw"].size(), 4 * mine.size());
    ASSERT_EQ(sp["rotator_pyr_deg"].size(), 3 * mine.size());
    ASSERT_EQ(sp["scale"].size(), 3 * mine.size());
    for (std::size_t k = 0; k < mine.size(); ++k) {
      const auto t = exporters::ue_transform(*mine[k]);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(sp["location_cm"][3 * k + std::size_t(c)].get<double>(), t.location_cm[std::size_t(c)], 5e-4);
        EXPECT_NEAR(sp["scale"][3 * k + std::size_t(c)].get<double>(), t.scale[std::size_t(c)], 5e-7);
      }
      for (int c = 0; c < 4; ++c)
        EXPECT_NEAR(sp["quat_xyzw"][4 * k + std::size_t(c)].get<double>(), t.quat[std::size_t(c)], 5e-10);
      EXPECT_NEAR(sp["rotator_pyr_deg"][3 * k].get<double>(), t.pitch, 5e-7);
      EXPECT_NEAR(sp["rotator_pyr_deg"][3 * k + 1].get<double>(), t.yaw, 5e-7);
      EXPECT_NEAR(sp["rotator_pyr_deg"][3 * k + 2].get<double>(), t.roll, 5e-7);
    }
  }
  EXPECT_EQ(j["species"][2]["count"], 0);
}

TEST(InstanceGlb, ReadsBackWithEveryInstance) {
  const auto in = forest(300, 9);
  const auto all = assets();
  for (bool draco : {true, false}) {
    const auto glb = exporters::instances_glb(in, kNames, all, draco, "test");
    EXPECT_EQ(glb.instances, in.size());
    const json j = glb_json(glb.bytes);
    EXPECT_NE(std::find(j["extensionsUsed"].begin(), j["extensionsUsed"].end(), "EXT_mesh_gpu_instancing"),
              j["extensionsUsed"].end());
    const json required = j.value("extensionsRequired", json::array());
    EXPECT_EQ(std::find(required.begin(), required.end(), "EXT_mesh_gpu_instancing"), required.end());
    EXPECT_EQ(required.size(), draco ? 1u : 0u);
    // One material per species, named after it, in its asset's colour; grass seen from both sides.
    ASSERT_EQ(j["materials"].size(), 3u);
    ASSERT_EQ(j["nodes"].size(), 3u);
    const auto prims = exporters::read_gltf(glb.bytes, "instances.glb", ".");
    ASSERT_EQ(prims.size(), 3u);
    const int species[3] = {0, 1, 3};
    for (int k = 0; k < 3; ++k) {
      const int s = species[k];
      const auto& r = prims[std::size_t(k)];
      const auto& asset = all[std::size_t(s)];
      EXPECT_TRUE(r.defects.empty()) << r.defects.front();
      EXPECT_EQ(r.name, kNames[std::size_t(s)]);
      EXPECT_EQ(r.draco, draco);
      EXPECT_FALSE(j["nodes"][std::size_t(k)].contains("translation"));
      const auto& material =
          j["materials"][j["meshes"][std::size_t(k)]["primitives"][0]["material"].get<std::size_t>()];
      EXPECT_EQ(material["name"], kNames[std::size_t(s)]);
      const auto& color = material["pbrMetallicRoughness"]["baseColorFactor"];
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(color[std::size_t(c)].get<double>(), asset.color[std::size_t(c)], 1e-6);
      EXPECT_EQ(material.value("doubleSided", false), s == 3);
      EXPECT_EQ(r.extras["species"], kNames[std::size_t(s)]);
      EXPECT_EQ(r.extras["asset"], asset.name);
      // The mesh: the asset's, in glTF axes, within Draco's half step (with or without it), with unit normals.
      ASSERT_EQ(r.data.vertex_count(), asset.render.positions.size());
      EXPECT_EQ(r.data.indices.size(), 3 * asset.render.triangles.size());
      const auto b = asset.render.bounds();
      const auto lo = exporters::to_gltf({b[0][0], b[1][1], b[0][2]}),
                 hi = exporters::to_gltf({b[1][0], b[0][1], b[1][2]});
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR((*r.declared_min)[std::size_t(c)], lo[std::size_t(c)], 1.0 / 8192 + 1e-6);
        EXPECT_NEAR((*r.declared_max)[std::size_t(c)], hi[std::size_t(c)], 1.0 / 8192 + 1e-6);
      }
      for (std::size_t v = 0; v < r.data.vertex_count(); ++v)
        EXPECT_NEAR(std::hypot(r.data.normals[3 * v], r.data.normals[3 * v + 1], r.data.normals[3 * v + 2]), 1.0, 2e-3);
      // The instances, in order.
      ASSERT_TRUE(r.instances.has_value());
      std::vector<const scatter::Instance*> mine;
      for (const auto& i : in)
        if (i.species == s) mine.push_back(&i);
      ASSERT_EQ(r.instances->count(), mine.size());
      EXPECT_EQ(r.extras["instances"], mine.size());
      for (std::size_t i = 0; i < mine.size(); ++i) {
        const auto t = exporters::to_gltf(mine[i]->position);
        for (int c = 0; c < 3; ++c) {
          EXPECT_EQ(r.instances->translations[3 * i + std::size_t(c)], float(t[std::size_t(c)]));
          EXPECT_EQ(r.instances->scales[3 * i + std::size_t(c)], float(mine[i]->scale));
        }
        // The instance matrix carries the asset's vertices where the world has them (in glTF axes).
        const auto m = exporters::instance_matrix(*r.instances, i);
        const Mat3 rot = rotation_of(*mine[i]);
        for (std::size_t v = 0; v < asset.render.positions.size(); v += 5) {
          const auto& p = asset.render.positions[v];
          std::array<double, 3> w = mine[i]->position;
          for (int a = 0; a < 3; ++a)
            for (int c = 0; c < 3; ++c)
              w[std::size_t(a)] += rot[std::size_t(a)][std::size_t(c)] * mine[i]->scale * p[std::size_t(c)];
          const auto want = exporters::to_gltf(w);
          const auto g = exporters::to_gltf({p[0], p[1], p[2]});
          for (int c = 0; c < 3; ++c) {
            const double got = m[std::size_t(12 + c)] + m[std::size_t(c)] * g[0] + m[std::size_t(4 + c)] * g[1] +
                               m[std::size_t(8 + c)] * g[2];
            EXPECT_NEAR(got, want[std::size_t(c)], 2e-4) << i << " " << v;  // float translations of up to 1 km
          }
        }
        const float* q = r.instances->rotations.data() + 4 * i;
        EXPECT_NEAR(std::hypot(std::hypot(q[0], q[1]), std::hypot(q[2], q[3])), 1.0, 1e-6);
        EXPECT_GE(q[3], 0.0f);
      }
    }
    // And our reader's Node view keeps the instances.
    const auto nodes = exporters::read_glb(glb.bytes, "instances.glb");
    ASSERT_EQ(nodes.size(), 3u);
    EXPECT_EQ(nodes[2].instances->count(), 300u);
  }
}

TEST(InstanceGlb, SameInputSameBytes) {
  const auto in = forest(500, 13);
  const auto all = assets();
  for (bool draco : {true, false})
    EXPECT_EQ(exporters::instances_glb(in, kNames, all, draco, "test").bytes,
              exporters::instances_glb(in, kNames, all, draco, "test").bytes);
  EXPECT_EQ(exporters::instances_csv(in, kNames, asset_names()), exporters::instances_csv(in, kNames, asset_names()));
  EXPECT_EQ(exporters::instances_json(in, kNames, asset_names()), exporters::instances_json(in, kNames, asset_names()));
  // A different forest is a different file.
  EXPECT_NE(exporters::instances_glb(forest(500, 14), kNames, all, true, "test").bytes,
            exporters::instances_glb(in, kNames, all, true, "test").bytes);
}

// The Khronos validator (0 errors, 0 warnings: Draco and EXT_mesh_gpu_instancing
// are unknown to it, which it reports as infos), glTF-Transform's validate, and
// glTF-Transform reading the instancing extension itself.
TEST(InstanceGlb, PassesTheValidatorsAndGltfTransformReadsTheInstances) {
  const auto dir = wstest::scratch("instances-glb");
  const auto in = forest(200, 17);
  const auto all = assets();
  std::string files;
  for (bool draco : {true, false}) {
    const auto path = dir / (draco ? "draco.glb" : "plain.glb");
    wstest::write_file(path, exporters::instances_glb(in, kNames, all, draco, "test").bytes);
    files += " " + path.string();
    const auto t =
        wstest::shell(WORLDSMITH_SOURCE_DIR "/tools/node_modules/.bin/gltf-transform validate " + path.string());
    EXPECT_EQ(t.status, 0) << t.output;
    EXPECT_NE(t.output.find("No errors found"), std::string::npos) << t.output;
    EXPECT_NE(t.output.find("No warnings found"), std::string::npos) << t.output;
    const std::string script =
        "import { NodeIO } from '@gltf-transform/core'; import { ALL_EXTENSIONS } from '@gltf-transform/extensions';"
        "import draco3d from 'draco3dgltf';"
        "const io = new NodeIO().registerExtensions(ALL_EXTENSIONS).registerDependencies({'draco3d.decoder': await "
        "draco3d.createDecoderModule()});"
        "const doc = await io.read(process.argv[1]);"
        "console.log(JSON.stringify(doc.getRoot().listNodes().map((n) => { const b = "
        "n.getExtension('EXT_mesh_gpu_instancing');"
        "const t = b.getAttribute('TRANSLATION'), r = b.getAttribute('ROTATION');"
        "return {name: n.getName(), count: t.getCount(), t0: Array.from(t.getElement(0, [])), r0: "
        "Array.from(r.getElement(0, [])),"
        "vertices: n.getMesh().listPrimitives()[0].getAttribute('POSITION').getCount()}; })));";
    const auto read = wstest::shell("cd " WORLDSMITH_SOURCE_DIR "/tools && node --input-type=module -e \"" + script +
                                    "\" " + path.string());
    ASSERT_EQ(read.status, 0) << read.output;
    const json nodes = json::parse(read.output);
    ASSERT_EQ(nodes.size(), 3u);
    const int species[3] = {0, 1, 3};
    for (int k = 0; k < 3; ++k) {
      const auto& n = nodes[std::size_t(k)];
      EXPECT_EQ(n["name"], kNames[std::size_t(species[k])]);
      EXPECT_EQ(n["count"], 200);
      EXPECT_EQ(n["vertices"], all[std::size_t(species[k])].render.positions.size());
      const auto& first = in[std::size_t(200 * k)];
      const auto t = exporters::to_gltf(first.position);
      for (int c = 0; c < 3; ++c) EXPECT_EQ(n["t0"][std::size_t(c)].get<double>(), double(float(t[std::size_t(c)])));
      const auto ours = exporters::read_gltf(wstest::read_file(path), "x", ".")[std::size_t(k)].instances->rotations;
      for (int c = 0; c < 4; ++c) EXPECT_EQ(n["r0"][std::size_t(c)].get<double>(), double(ours[std::size_t(c)]));
    }
  }
  // No instances at all: still a valid (empty) file.
  const auto empty = exporters::instances_glb({}, kNames, all, true, "test");
  EXPECT_EQ(empty.instances, 0u);
  EXPECT_TRUE(exporters::read_gltf(empty.bytes, "empty.glb", ".").empty());
  wstest::write_file(dir / "empty.glb", empty.bytes);
  files += " " + (dir / "empty.glb").string();
  const auto v = wstest::node_tool("validate.mjs", files);
  EXPECT_EQ(v.status, 0) << v.output;
  std::size_t clean = 0;
  for (std::size_t at = 0; (at = v.output.find("\"errors\":0,\"warnings\":0", at)) != std::string::npos; ++at) ++clean;
  EXPECT_EQ(clean, 3u) << v.output;
  fs::remove_all(dir);
}

// Nodes without a colour keep the one shared material; a coloured node gets its own.
TEST(InstanceGltf, MaterialsPerNodeOnlyWhenAsked) {
  exporters::Node a;
  a.name = "a";
  a.mesh.positions = {0, 0, 0, 1, 0, 0, 0, 0, 1};
  a.mesh.indices = {0, 2, 1};
  exporters::Node b = a, c = a;
  b.name = "b", c.name = "c";
  c.base_color = std::array<float, 3>{0.25f, 0.5f, 0.125f};
  c.double_sided = true;
  auto glb = [](const std::vector<exporters::Node>& nodes) {
    std::vector<exporters::EncodedPrimitive> e;
    for (const auto& n : nodes) e.push_back(exporters::encode_primitive(n.mesh, n.draco));
    return glb_json(exporters::assemble_glb(nodes, e, "Shared", "test"));
  };
  const json plain = glb({a, b});
  ASSERT_EQ(plain["materials"].size(), 1u);
  EXPECT_EQ(plain["materials"][0]["name"], "Shared");
  EXPECT_FALSE(plain.contains("extensionsUsed"));
  const json mixed = glb({a, c, b});
  ASSERT_EQ(mixed["materials"].size(), 2u);
  EXPECT_EQ(mixed["materials"][1]["name"], "c");
  EXPECT_EQ(mixed["materials"][1]["pbrMetallicRoughness"]["baseColorFactor"], json::array({0.25, 0.5, 0.125, 1.0}));
  EXPECT_EQ(mixed["materials"][1]["doubleSided"], true);
  EXPECT_EQ(mixed["meshes"][0]["primitives"][0]["material"], 0);
  EXPECT_EQ(mixed["meshes"][1]["primitives"][0]["material"], 1);
  EXPECT_EQ(mixed["meshes"][2]["primitives"][0]["material"], 0);
  EXPECT_EQ(glb({c})["materials"].size(), 1u);  // no shared material nobody uses
  // Instancing with counts that disagree is refused when writing.
  exporters::Node d = a;
  d.instances = exporters::Instancing{{0, 0, 0, 1, 1, 1}, {0, 0, 0, 1}, {}};
  EXPECT_THROW(glb({d}), std::invalid_argument);
  d.instances = exporters::Instancing{};
  EXPECT_THROW(glb({d}), std::invalid_argument);
}

// A malformed EXT_mesh_gpu_instancing is a defect of the primitive (read_glb: InputError), never a crash.
TEST(InstanceGltf, MalformedInstancingIsADefect) {
  const auto in = forest(20, 21);
  const std::string bytes = exporters::instances_glb(in, kNames, assets(), false, "test").bytes;
  const json good = glb_json(bytes);
  ASSERT_TRUE(exporters::read_gltf(bytes, "ok.glb", ".")[0].defects.empty());
  auto attrs = [](json& j) -> json& { return j["nodes"][0]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]; };
  std::vector<std::pair<std::string, std::function<void(json&)>>> cases{
      {"does not exist", [&](json& j) { attrs(j)["ROTATION"] = 999; }},
      {"not an accessor index", [&](json& j) { attrs(j)["SCALE"] = "one"; }},
      {"runs past", [&](json& j) { j["accessors"][attrs(j)["TRANSLATION"].get<int>()]["count"] = 100000; }},
      {"instances where another",
       [&](json& j) {
         const int a = attrs(j)["SCALE"];
         j["accessors"][a]["count"] = j["accessors"][a]["count"].get<int>() - 1;
       }},
      {"expected 4 components", [&](json& j) { attrs(j)["ROTATION"] = attrs(j)["SCALE"]; }},
      {"without an attributes object", [&](json& j) { attrs(j) = 5; }},
      {"without instances",
       [&](json& j) {
         attrs(j) = {{"_COLOR", 1}};
       }},
      {"claims",
       [&](json& j) {
         auto& a = j["accessors"][attrs(j)["TRANSLATION"].get<int>()];
         a.erase("bufferView");
         a["count"] = 2000000000;
       }},
  };
  for (const auto& [expect, edit] : cases) {
    json j = good;
    edit(j);
    const std::string patched = with_json(bytes, j);
    std::vector<exporters::ReadPrimitive> prims;
    ASSERT_NO_THROW(prims = exporters::read_gltf(patched, "bad.glb", ".")) << expect;
    ASSERT_FALSE(prims.empty());
    ASSERT_FALSE(prims[0].defects.empty()) << expect;
    EXPECT_NE(prims[0].defects[0].find(expect), std::string::npos) << prims[0].defects[0];
    EXPECT_FALSE(prims[0].instances.has_value());
    EXPECT_TRUE(prims[1].defects.empty()) << expect;
    EXPECT_THROW(exporters::read_glb(patched, "bad.glb"), InputError) << expect;
  }
  // A rotation that is not a unit quaternion, written as it is.
  exporters::Node n;
  n.name = "n";
  n.mesh.positions = {0, 0, 0, 1, 0, 0, 0, 0, 1};
  n.mesh.indices = {0, 2, 1};
  n.instances = exporters::Instancing{{0, 0, 0}, {0, 0, 0, 2}, {1, 1, 1}};
  const auto glb = exporters::assemble_glb({n}, {exporters::encode_primitive(n.mesh, n.draco)}, "m", "test");
  const auto prims = exporters::read_gltf(glb, "q.glb", ".");
  ASSERT_EQ(prims[0].defects.size(), 1u);
  EXPECT_NE(prims[0].defects[0].find("not a unit quaternion"), std::string::npos) << prims[0].defects[0];
}
