// Hostile input, as a sanitizer build's fuzzing found it: nesting deep enough to
// overflow a stack, headers that claim gigabytes, files that block or have no
// contents, messages that would hide where the problem is. Each is refused
// with exit 2 and a message naming the JSON path or the file, or read in
// linear time and memory.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>

#include "exporters/gltf.h"
#include "mesh/error.h"
#include "qa/qa.h"
#include "test_util.h"

using namespace worldsmith;
namespace fs = std::filesystem;

namespace {

const std::string kHostile = WORLDSMITH_SOURCE_DIR "/tests/data/hostile/";

const std::string kWorld =
    R"({"size": 127, "biotopes": [{"name": "a", "noise": {"octaves": 3}}], "layout": {"type": "random_voronoi", "count": 4}})";

// kWorld with more top-level keys (`extra` starts with a comma).
std::string world(const std::string& extra) { return kWorld.substr(0, kWorld.size() - 1) + extra + "}"; }

std::string nested(std::size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); }

// A GLB of one triangle drawn by `nodes` (the glTF "nodes" array as JSON); `extras` goes into node 0.
std::string triangle_glb(const std::string& nodes, const std::string& scene_nodes = "[0]") {
  std::string bin(44, '\0');
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 0, 1};
  const std::uint16_t idx[3] = {0, 1, 2};
  std::memcpy(bin.data(), pos, 36);
  std::memcpy(bin.data() + 36, idx, 6);
  std::string json =
      R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":44}],)"
      R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,0,1]},)"
      R"({"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
      R"("nodes":)" +
      nodes + R"(,"scenes":[{"nodes":)" + scene_nodes + "}]}";
  return wstest::glb_of(json, bin);
}

// A chain of `n` nodes, each drawing the triangle and holding the next.
std::string chain_nodes(int n) {
  std::string nodes = "[";
  for (int k = 0; k < n; ++k)
    nodes += std::string(k ? "," : "") + R"({"mesh":0)" +
             (k + 1 < n ? R"(,"children":[)" + std::to_string(k + 1) + "]}" : "}");
  return nodes + "]";
}

std::string refusal(const std::string& bytes, const std::string& name) {
  try {
    qa::check_file(bytes, name, ".", qa::profile("default").base);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// ---- 1. nesting ----

TEST(Hostile, SpecNested100kLevelsIsRefusedWithLineColumnAndPath) {
  const std::string msg = wstest::spec_error(world(R"(, "x": )" + nested(100000)));
  EXPECT_EQ(msg.rfind("test.json:1:", 0), 0u) << msg.substr(0, 300);
  EXPECT_NE(msg.find(": /x/0/0/0/0/0/0/0/.../0/0/0/0: expected JSON nested at most 64 levels deep"), std::string::npos)
      << msg.substr(0, 300);
  EXPECT_LT(msg.size(), 300u);
  // As deep as a spec may go, it parses (and is then only an unknown key).
  EXPECT_NE(wstest::spec_error(world(R"(, "x": )" + nested(63))).find("test.json: /x: unknown key"), std::string::npos);
}

TEST(Hostile, GlbExtrasNested100kLevelsAreRefusedNamingTheFile) {
  const std::string msg = refusal(triangle_glb(R"([{"mesh":0,"extras":)" + nested(100000) + "}]"), "deep.glb");
  EXPECT_EQ(msg.rfind("deep.glb: the glTF JSON is refused at 1:", 0), 0u) << msg.substr(0, 300);
  EXPECT_NE(msg.find("(/nodes/0/extras/0/0/0/0/0/.../0/0/0/0): expected JSON nested at most 128 levels deep"),
            std::string::npos)
      << msg;
  // extras 100 levels deep are read, and the asset checked.
  EXPECT_EQ(refusal(triangle_glb(R"([{"mesh":0,"extras":)" + nested(100) + "}]"), "ok.glb"), "");
}

TEST(Hostile, GltfTextNested100kLevelsIsRefusedThroughTheCli) {
  const auto dir = wstest::scratch("hostile-gltf");
  wstest::write_file(dir / "deep.gltf", R"({"asset":{"version":"2.0"},"extras":)" + nested(100000) + "}");
  const auto r = wstest::run("qa " + (dir / "deep.gltf").string());
  EXPECT_EQ(r.status, 2) << r.output.substr(0, 400);
  EXPECT_NE(r.output.find("deep.gltf: the glTF JSON is refused at 1:"), std::string::npos) << r.output.substr(0, 400);
  fs::remove_all(dir);
}

// ---- 2. node hierarchies ----

TEST(Hostile, NodeHierarchy3000DeepIsWalkedWithBoundedPaths) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto report = qa::check_file(triangle_glb(chain_nodes(3000)), "chain.glb", ".", qa::profile("default").base);
  ASSERT_EQ(report.primitives.size(), 1u);
  const auto& nodes = report.primitives[0].nodes;
  ASSERT_EQ(nodes.size(), 3000u);
  // Shallow paths are whole; deep ones keep the root and the last 15 names (they were O(depth) each: 42 MB of report).
  EXPECT_EQ(nodes[2], "node 0/node 1/node 2");
  EXPECT_EQ(nodes[15],
            "node 0/node 1/node 2/node 3/node 4/node 5/node 6/node 7/node 8/node 9/node 10/node 11/node 12/node "
            "13/node 14/node 15");
  EXPECT_EQ(nodes[16].rfind("node 0/.../node 2/node 3/", 0), 0u) << nodes[16];
  EXPECT_EQ(nodes[2999].rfind("node 0/.../node 2985/", 0), 0u) << nodes[2999];
  std::size_t chars = 0;
  for (const auto& p : nodes) chars += p.size();
  EXPECT_LT(chars, 3000u * 200);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
}

TEST(Hostile, LoopsOfChildrenAreFoundInLinearTime) {
  // 0 -> 1 -> ... -> 4999 -> 1: nodes 1..4999 are their own ancestors, node 0 is not.
  std::string nodes = "[";
  for (int k = 0; k < 5000; ++k)
    nodes += std::string(k ? "," : "") + R"({"mesh":0,"children":[)" + std::to_string(k + 1 < 5000 ? k + 1 : 1) + "]}";
  nodes += "]";
  const auto report = qa::check_file(triangle_glb(nodes), "loop.glb", ".", qa::profile("default").base);
  const auto refs = std::find_if(report.file_checks.begin(), report.file_checks.end(),
                                 [](const auto& c) { return c.name == "references"; });
  ASSERT_NE(refs, report.file_checks.end());
  EXPECT_FALSE(refs->passed);
  EXPECT_EQ(refs->summary.find("node 0: its own ancestor"), std::string::npos);
  EXPECT_NE(refs->summary.find("node 1: its own ancestor (a loop of children)"), std::string::npos);
  EXPECT_NE(refs->summary.find("node 4999: its own ancestor (a loop of children)"), std::string::npos);
  EXPECT_NE(refs->summary.find("node 1: the child of 2 nodes"), std::string::npos);
}

// ---- 3. claimed image sizes ----

namespace {

std::string with_mask(const std::string& image) {
  return R"({"size": 127, "biotopes": [{"name": "a", "noise": {"octaves": 3}}], "layout": {"type": "mask", "image": ")" +
         image + R"(", "values": {"0": "a"}}})";
}
std::string with_base(const std::string& path) {
  return world(R"(, "base_heightmap": {"path": ")" + path + R"(", "range_m": [0, 100]})");
}
std::string with_density_mask(const std::string& path) {
  return world(
      R"(, "scatter": {"species": [{"name": "t", "asset": "builtin:tree", "biotopes": ["a"], "density": 1, "density_mask": ")" +
      path + R"("}]})");
}

// A PNG whose header claims width x height and whose one IDAT chunk holds `idat` bytes (not valid deflate:
// a reader that looks past the header fails).
std::string png_claiming(std::uint32_t width, std::uint32_t height, int depth, std::size_t idat) {
  auto be = [](std::uint32_t v) { return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)}; };
  auto crc = [](const std::string& bytes) {  // PNG's CRC-32 of the chunk type and data
    std::uint32_t c = 0xffffffffu;
    for (unsigned char b : bytes) {
      c ^= b;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
    }
    return c ^ 0xffffffffu;
  };
  const std::string ihdr = "IHDR" + be(width) + be(height) + char(depth) + std::string(4, '\0');
  return std::string("\x89PNG\r\n\x1a\n", 8) + be(13) + ihdr + be(crc(ihdr)) + be(std::uint32_t(idat)) + "IDAT" +
         std::string(idat, '\0') + be(0) + be(0) + "IEND" + be(0xae426082u);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST(Hostile, SmallPngClaimingGigabytesIsRefusedFromItsHeaderWhereverNamed) {
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(wstest::spec_error(with_base("claim65535x65535_16bit.png"), kHostile)
                .find("test.json: /base_heightmap/path: " + kHostile +
                      "claim65535x65535_16bit.png: corrupt PNG (the header claims 65535 x 65535 pixels"),
            std::string::npos);
  EXPECT_NE(
      wstest::spec_error(with_mask("claim65535x65535_8bit.png"), kHostile)
          .find("test.json: /layout/image: " + kHostile + "claim65535x65535_8bit.png: corrupt PNG (the header claims"),
      std::string::npos);
  EXPECT_NE(wstest::spec_error(with_density_mask("claim65535x65535_8bit.png"), kHostile)
                .find("test.json: /scatter/species/0/density_mask: " + kHostile +
                      "claim65535x65535_8bit.png: corrupt PNG (the header claims"),
            std::string::npos);
  EXPECT_LT(seconds_since(t0), 5.0);  // was 74 s and 8.4 GB each
}

TEST(Hostile, PlausiblePngBeyondTheImageLimitIsRefusedBeforeDecoding) {
  const auto dir = wstest::scratch("hostile-big-png");
  // 20000 x 20000 8-bit: 400 MB of rows, which 400 kB of deflate could hold; beyond the 2^28-pixel limit.
  wstest::write_file(dir / "big.png", png_claiming(20000, 20000, 8, 400000));
  EXPECT_NE(wstest::spec_error(with_mask("big.png"), dir.string())
                .find("/layout/image: " + (dir / "big.png").string() +
                      ": expected an image of at most 268435456 pixels (16384 x 16384), got 20000 x 20000"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(Hostile, MeshRefusesAClaimedSizeBeforeAllocatingTheGrid) {
  const auto dir = wstest::scratch("hostile-mesh");
  const auto t0 = std::chrono::steady_clock::now();
  for (const std::string file : {kHostile + "claim65535x65535_16bit.png", (dir / "claim40000.png").string()}) {
    if (file.find("40000") != std::string::npos) wstest::write_file(file, png_claiming(40000, 40000, 16, 16));
    const auto r = wstest::run("mesh " + file + " --z-range 0 100 --max-error 1 -o " + (dir / "out.glb").string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(file + ": corrupt PNG (the header claims"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out.glb"));
  }
  // A heightmap whose rows could be in the file, but whose grid this machine cannot hold.
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  const double phys_gb = double(pages) * double(page) / 1e9;
  if (phys_gb < 30) {  // 65535^2 samples need 34 GB to mesh
    wstest::write_file(dir / "huge.png", png_claiming(65535, 65535, 16, 8400000));
    const auto r = wstest::run("mesh " + (dir / "huge.png").string() + " --z-range 0 100 --max-error 1 -o " +
                               (dir / "out.glb").string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("huge.png: 65535 x 65535 samples need about 34.4 GB to mesh; this machine has"),
              std::string::npos)
        << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
  EXPECT_LT(seconds_since(t0), 10.0);
  fs::remove_all(dir);
}

// ---- 4. files that are not regular files ----

TEST(Hostile, FifosAndKernelFilesAreRefusedByTheFieldThatNamesThem) {
  const auto dir = wstest::scratch("hostile-fifo");
  ASSERT_EQ(::mkfifo((dir / "fifo.png").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((dir / "fifo.r16").c_str(), 0600), 0);
  fs::create_symlink("/proc/self/mem", dir / "mem.glb");
  fs::create_symlink("/proc/self/mem", dir / "mem.png");
  const std::string fifo = (dir / "fifo.png").string();
  EXPECT_NE(wstest::spec_error(with_mask("fifo.png"), dir.string())
                .find("test.json: /layout/image: " + fifo + ": expected a regular file, got a FIFO"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(with_base("fifo.png"), dir.string())
                .find("test.json: /base_heightmap/path: " + fifo + ": expected a regular file, got a FIFO"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(with_base("fifo.r16"), dir.string())
                .find("/base_heightmap/path: " + (dir / "fifo.r16").string() + ": expected a regular file, got a FIFO"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(with_density_mask("fifo.png"), dir.string())
                .find("/scatter/species/0/density_mask: " + fifo + ": expected a regular file, got a FIFO"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(with_base("mem.png"), dir.string())
                .find("/base_heightmap/path: " + (dir / "mem.png").string() +
                      ": expected a regular file, got a file of /proc or /sys"),
            std::string::npos);
  const std::string asset =
      world(R"(, "scatter": {"species": [{"name": "t", "asset": "mem.glb", "biotopes": ["a"], "density": 1}]})");
  EXPECT_NE(wstest::spec_error(asset, dir.string())
                .find("test.json: /scatter/species/0/asset: " + (dir / "mem.glb").string() +
                      ": expected a regular file, got a file of /proc or /sys"),
            std::string::npos);
  wstest::write_file(dir / "asset.json", asset);
  const auto v = wstest::run("validate " + (dir / "asset.json").string());
  EXPECT_EQ(v.status, 2) << v.output;
  EXPECT_NE(v.output.find("asset.json: /scatter/species/0/asset: "), std::string::npos) << v.output;
  // The commands that take a file themselves.
  const auto m = wstest::run("mesh " + fifo + " --z-range 0 1 --max-error 1 -o " + (dir / "out.glb").string());
  EXPECT_EQ(m.status, 2) << m.output;
  EXPECT_NE(m.output.find(fifo + ": expected a regular file, got a FIFO"), std::string::npos) << m.output;
  ASSERT_EQ(::mkfifo((dir / "fifo.glb").c_str(), 0600), 0);
  const auto q = wstest::run("qa " + (dir / "fifo.glb").string() + " " + (dir / "mem.glb").string());
  EXPECT_EQ(q.status, 2) << q.output;
  EXPECT_NE(q.output.find((dir / "fifo.glb").string() + ": expected a regular file, got a FIFO"), std::string::npos)
      << q.output;
  EXPECT_NE(q.output.find((dir / "mem.glb").string() + ": expected a regular file, got a file of /proc or /sys"),
            std::string::npos)
      << q.output;
  // qa's own inputs: a rules file and a heightmap that are FIFOs, and rules nested 100k deep.
  wstest::write_file(dir / "ok.glb", triangle_glb(R"([{"mesh":0}])"));
  ASSERT_EQ(::mkfifo((dir / "rules.json").c_str(), 0600), 0);
  const auto rules = wstest::run("qa " + (dir / "ok.glb").string() + " --rules " + (dir / "rules.json").string());
  EXPECT_EQ(rules.status, 2) << rules.output;
  EXPECT_NE(rules.output.find((dir / "rules.json").string() + ": expected a regular file, got a FIFO"),
            std::string::npos)
      << rules.output;
  const auto height =
      wstest::run("qa " + (dir / "ok.glb").string() + " --heightmap " + (dir / "fifo.r16").string() + " --z-range 0 1");
  EXPECT_EQ(height.status, 2) << height.output;
  EXPECT_NE(height.output.find((dir / "fifo.r16").string() + ": expected a regular file, got a FIFO"),
            std::string::npos)
      << height.output;
  wstest::write_file(dir / "deep.json", R"({"default": )" + nested(100000) + "}");
  const auto deep = wstest::run("qa " + (dir / "ok.glb").string() + " --rules " + (dir / "deep.json").string());
  EXPECT_EQ(deep.status, 2) << deep.output.substr(0, 300);
  EXPECT_NE(deep.output.find("nested at most 64 levels deep"), std::string::npos) << deep.output.substr(0, 300);
  fs::remove_all(dir);
}

// ---- 5. messages with their place ----

TEST(Hostile, MessagesNameTheLineColumnAndEscapedPath) {
  const auto validate = [](const std::string& file) { return wstest::run("validate " + kHostile + file); };
  const auto overflow = validate("number_overflow.json");
  EXPECT_EQ(overflow.status, 2);
  EXPECT_NE(
      overflow.output.find(
          "number_overflow.json:2:20: invalid JSON at /biotopes/0/noise/amplitude: number overflow parsing '1e999'"),
      std::string::npos)
      << overflow.output;
  const auto duplicate = validate("duplicate_key.json");
  EXPECT_EQ(duplicate.status, 2);
  EXPECT_NE(duplicate.output.find(
                "duplicate_key.json:2:58: /layout/count: expected each key once in an object, got \"count\" twice"),
            std::string::npos)
      << duplicate.output;
  // "/" and "~" in keys as RFC 6901 has them; control characters shown, not sent to the terminal.
  const auto odd = validate("odd_keys.json");
  EXPECT_EQ(odd.status, 2);
  EXPECT_NE(odd.output.find("odd_keys.json: /biotopes/0/a~1b~0c: unknown key"), std::string::npos) << odd.output;
  EXPECT_NE(odd.output.find("odd_keys.json: /biotopes/0/bell\\u0007\\u001b[2J: unknown key"), std::string::npos)
      << odd.output;
  EXPECT_EQ(odd.output.find('\x07'), std::string::npos);
  EXPECT_EQ(odd.output.find('\x1b'), std::string::npos);
  const auto colour = validate("colour_overflow.json");
  EXPECT_EQ(colour.status, 2);
  EXPECT_NE(colour.output.find(
                "colour_overflow.json: /biotopes/0/color: expected a colour \"#rrggbb\" or [r, g, b] in 0..255"),
            std::string::npos)
      << colour.output;
  // Values and file names with control characters are escaped too.
  EXPECT_NE(wstest::spec_error(
                world(R"(, "name": 5, "base_heightmap": {"path": "x\u001b]0;owned\u0007.png", "range_m": [0, 1]})"))
                .find("/base_heightmap/path: x\\u001b]0;owned\\u0007.png: cannot open for reading"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(R"({"size": 127, "biotopes": [{"name": "a\u0085b", "noise": {}}]})")
                .find("/biotopes/0/name: expected a name of letters"),
            std::string::npos);
  EXPECT_EQ(wstest::spec_error(R"({"size": 127, "biotopes": [{"name": "a\u0085b", "noise": {}}]})").find("\xc2\x85"),
            std::string::npos);
}

TEST(Hostile, IntegersOutOfRangeAreRefusedNotTruncated) {
  EXPECT_NE(wstest::spec_error(R"({"size": 4294967424, "biotopes": [{"name": "a", "noise": {}}]})")
                .find("/size: expected an integer in 2..1048576, got 4294967424"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(
                R"({"size": 127, "biotopes": [{"name": "a", "color": [0, 0, 18446744073709551615], "noise": {}}]})")
                .find("/biotopes/0/color: expected a colour"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(R"({"size": 127, "biotopes": [{"name": "a", "color": [-1, 0, 0], "noise": {}}]})")
                .find("/biotopes/0/color: expected a colour"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(R"({"size": 127, "biotopes": [{"name": "a", "noise": {"octaves": 4294967297}}]})")
                .find("/biotopes/0/noise/octaves: expected an integer in 1..24"),
            std::string::npos);
  EXPECT_NE(wstest::spec_error(R"({"size": 127, "biotopes": [{"name": "a", "noise": {"octaves": 1e300}}]})")
                .find("/biotopes/0/noise/octaves: expected an integer in 1..24"),
            std::string::npos);
  EXPECT_EQ(wstest::spec_error(R"({"size": 127, "biotopes": [{"name": "a", "color": [255, 0, 7], "noise": {}}]})"), "");
}

// ---- 6. specs validate accepted and the build then failed on ----

TEST(Hostile, SpecsBeyondWhatTheBuildCanMakeAreRefusedAtValidation) {
  const std::string b = R"("biotopes": [{"name": "a", "noise": {"octaves": 3, "amplitude": 5}}])";
  const auto spec = [](const std::string& body) {
    return R"({"size": 127, "layout": {"type": "random_voronoi", "count": 4}, )" + body + "}";
  };
  const struct {
    const char* name;
    std::string json, expect;
  } cases[] = {
      {"amplitude 1e5", spec(R"("biotopes": [{"name": "a", "noise": {"octaves": 3, "amplitude": -100000}}])"),
       "test.json: /biotopes/0/noise: expected heights within 100000 m across with the world"},
      {"24 octaves at persistence 4",
       spec(R"("biotopes": [{"name": "a", "noise": {"octaves": 24, "persistence": 4}}])"),
       "test.json: /biotopes/0/noise: expected heights within 100000 m across with the world"},
      {"lods [100000]", spec(b + R"(, "export": {"meshes": {"lods": [100000]}})"),
       "test.json: /export/meshes/lods/0: expected at most 8064 m (64 x the smallest mesh tile, 126 m"},
      {"max_triangles 2e9", spec(b + R"(, "export": {"meshes": {"lods": [{"max_triangles": 2000000000}]}})"),
       "test.json: /export/meshes/lods/0/max_triangles: expected at most 31752 (the full-resolution mesh, 2 per quad)"},
      {"tile_quads 1 with roads",
       spec(b +
            R"(, "export": {"meshes": {"tile_quads": 1}}, "roads": [{"name": "r", "points": [[20, 20], [100, 100]]}])"),
       "test.json: /export/meshes/tile_quads: expected tiles at least 12 m across (twice the widest road deck, 6 m) in "
       "a world with roads, got 1 quads of 1 m"},
      {"spacing 1000", spec(b + R"(, "spacing": 1000)"),
       "test.json: /spacing: expected a world at most 100000 m across"},
      {"250-character name", spec(R"("biotopes": [{"name": ")" + std::string(250, 'b') + R"(", "noise": {}}])"),
       "test.json: /biotopes/0/name: expected a name of at most 231 characters"},
  };
  for (const auto& c : cases) {
    const std::string msg = wstest::spec_error(c.json);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << "\n  wanted: " << c.expect << "\n  got:    " << msg;
  }
}

TEST(Hostile, SpecsAtTheLimitsBuild) {
  const auto dir = wstest::scratch("hostile-limits");
  wstest::write_file(dir / "limits.json", R"({"size": 127, "layout": {"type": "random_voronoi", "count": 4},
    "biotopes": [{"name": ")" + std::string(231, 'b') +
                                              R"(", "noise": {"octaves": 1, "amplitude": 45000}}],
    "export": {"meshes": {"lods": [8064, {"max_triangles": 31752}]}}})");
  const auto r = wstest::run("build " + (dir / "limits.json").string() + " -q -o " + (dir / "out").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "out/manifest.json"));
  fs::remove_all(dir);
}
