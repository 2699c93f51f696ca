// Third-party glTF files (tests/data/gltf-corpus, licences in LICENSES.md):
// the Khronos sample models must pass and are read as their features say;
// the glTF-Validator's invalid files are refused or failed, each for its reason.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "qa/qa.h"
#include "test_util.h"

using namespace worldsmith;
using Set = std::set<std::string>;

namespace {

const std::string kCorpus = WORLDSMITH_SOURCE_DIR "/tests/data/gltf-corpus/";

qa::FileReport check(const std::string& file, const qa::Rules& rules = qa::profile("default").base) {
  return qa::check_file_or_report(kCorpus + file, file, rules);
}

Set names(const std::vector<const qa::QaCheck*>& checks) {
  Set s;
  for (const auto* c : checks) s.insert(c->name);
  return s;
}

const qa::QaCheck& find(const qa::FileReport& r, const std::string& name, std::size_t primitive = 0) {
  static const qa::QaCheck none;
  if (primitive < r.primitives.size())
    for (const auto& c : r.primitives[primitive].checks)
      if (c.name == name) return c;
  for (const auto& c : r.file_checks)
    if (c.name == name) return c;
  ADD_FAILURE() << r.path << ": no check " << name;
  return none;
}

}  // namespace

// The default profile: every valid sample passes; warnings only where the model has them.
TEST(QaCorpus, EveryValidSampleModelPasses) {
  const std::map<std::string, Set> warnings = {{"valid/Duck.glb", {"self_intersections"}}};
  std::size_t files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(kCorpus + "valid")) {
    const auto ext = e.path().extension();
    if (ext != ".glb" && ext != ".gltf") continue;
    ++files;
    const std::string file = std::filesystem::relative(e.path(), kCorpus).generic_string();
    const auto r = check(file);
    EXPECT_TRUE(r.readable()) << r.unreadable;
    EXPECT_EQ(names(r.failed()), Set{}) << file;
    EXPECT_EQ(names(r.warnings()), warnings.count(file) ? warnings.at(file) : Set{}) << file;
  }
  EXPECT_EQ(files, 22u);
}

// The strict profile finds what the models really have, and nothing else.
TEST(QaCorpus, StrictProfileFindsExactlyWhatTheModelsHave) {
  const std::map<std::string, Set> expected = {{"valid/AnimatedTriangle.gltf", {"open_boundaries"}},
                                               {"valid/Cameras.gltf", {"open_boundaries"}},
                                               {"valid/Duck.glb", {"self_intersections"}},
                                               {"valid/Fox.glb", {"duplicate_vertices"}},
                                               {"valid/MeshPrimitiveModes.gltf", {"open_boundaries"}},
                                               {"valid/MultipleScenes.gltf", {"open_boundaries"}},
                                               {"valid/NegativeScaleTest.glb", {"open_boundaries"}},
                                               {"valid/SimpleMeshes.gltf", {"open_boundaries"}},
                                               {"valid/SimpleMorph.gltf", {"open_boundaries"}},
                                               {"valid/SimpleSkin.gltf", {"open_boundaries"}},
                                               {"valid/SimpleSparseAccessor.gltf", {"open_boundaries"}},
                                               {"valid/TextureCoordinateTest.glb", {"open_boundaries"}},
                                               {"valid/Triangle.gltf", {"open_boundaries"}},
                                               {"valid/TriangleWithoutIndices.gltf", {"open_boundaries"}},
                                               {"valid/Box.glb", {}},
                                               {"valid/BoxInterleaved.glb", {}},
                                               {"valid/BoxTextured.glb", {}},
                                               {"valid/BoxVertexColors.glb", {}},
                                               {"valid/Box-Draco/Box.gltf", {}},
                                               {"valid/AnimatedMorphCube-Quantized/AnimatedMorphCube.gltf", {}},
                                               {"valid/OrientationTest.glb", {}},
                                               {"valid/RiggedSimple.glb", {}}};
  for (const auto& [file, checks] : expected)
    EXPECT_EQ(names(check(file, qa::profile("strict").base).failed()), checks) << file;
}

TEST(QaCorpus, ValidatorsInvalidFilesAreRefusedOrFailedForTheirReason) {
  const std::map<std::string, std::string> unreadable = {
      {"invalid/buffer__not_found.gltf", "File not found : not_found.bin"},
      {"invalid/buffer__wrong_bytelength.glb", "Invalid `byteLength'"},
      {"invalid/glb__chunk_too_big.glb", "Invalid glTF binary"},
      {"invalid/glb__empty_file.glb", "neither a GLB header nor a JSON object"},
      {"invalid/glb__invalid_json_chunk.glb", "the glTF JSON does not parse"},
      {"invalid/glb__invalid_magic.glb", "neither a GLB header nor a JSON object"},
      {"invalid/glb__no_header.glb", "neither a GLB header nor a JSON object"},
      {"invalid/glb__truncated_chunk_data.glb", "truncated GLB: the header says 48 bytes, the file has 47"},
      {"invalid/glb__truncated_chunk_header.glb", "not a glTF 2.0 GLB"},
      {"invalid/json__invalid_syntax.gltf", "the glTF JSON does not parse"},
      {"invalid/mesh__unresolved_indices.gltf", "primitive indices accessor out of bounds"}};
  for (const auto& [file, why] : unreadable) {
    const auto r = check(file);
    EXPECT_FALSE(r.readable()) << file;
    EXPECT_EQ(r.unreadable.rfind(file + ": ", 0), 0u) << r.unreadable;  // the message names the file
    EXPECT_NE(r.unreadable.find(why), std::string::npos) << r.unreadable;
  }
  const std::map<std::string, Set> failed = {
      {"invalid/buffer_view__invalid_length.gltf", {"nothing_checked"}},
      {"invalid/mesh__accessor_unequal_count.gltf", {"structure", "position_bounds", "nothing_checked"}},
      {"invalid/mesh_data__index_buffer_oob/index_buffer_oob.gltf", {"indices", "position_bounds"}},
      {"invalid/node__node_loop.gltf", {"references", "nothing_checked"}}};
  for (const auto& [file, checks] : failed) EXPECT_EQ(names(check(file).failed()), checks) << file;
  EXPECT_NE(find(check("invalid/mesh__accessor_unequal_count.gltf"), "structure")
                .summary.find("COLOR_0: 4 values for 3 vertices"),
            std::string::npos);
  EXPECT_EQ(find(check("invalid/mesh_data__index_buffer_oob/index_buffer_oob.gltf"), "indices").summary,
            "1 triangles index past the 4 vertices");
}

// The cube split at its normal seams is one closed surface (it once failed with 40 crossings and 6 holes).
TEST(QaCorpus, SplitCubeIsOneClosedSurface) {
  const auto r = check("valid/Box.glb", qa::profile("strict").base);
  EXPECT_EQ(r.primitives[0].vertices, 24u);
  EXPECT_EQ(find(r, "attribute_seams").count, 8u);
  EXPECT_EQ(find(r, "open_boundaries").summary, "0 boundary loops (at most 0 allowed)");
  EXPECT_TRUE(find(r, "self_intersections").passed);
  EXPECT_TRUE(find(r, "normal_orientation").passed);
}

TEST(QaCorpus, FeaturesAreReadAsTheModelsHaveThem) {
  // Sparse: position_bounds only matches with the substituted values.
  EXPECT_TRUE(find(check("valid/SimpleSparseAccessor.gltf"), "position_bounds").passed);
  // Draco: the declared box encloses the decoded data within its quantisation.
  EXPECT_EQ(find(check("valid/Box-Draco/Box.gltf"), "position_bounds").summary,
            "POSITION min/max enclose the decoded data within its quantisation");
  // KHR_mesh_quantization with morph targets.
  EXPECT_EQ(find(check("valid/AnimatedMorphCube-Quantized/AnimatedMorphCube.gltf"), "morph_targets").summary,
            "2 morph targets of matching size");
  // Skins: weights and joints.
  EXPECT_EQ(find(check("valid/Fox.glb"), "skin").summary, "weights sum to 1 and name the skin's 24 joints");
  EXPECT_EQ(find(check("valid/RiggedSimple.glb"), "skin").summary, "weights sum to 1 and name the skin's 2 joints");
  // Images in GLBs are read (their headers).
  EXPECT_EQ(find(check("valid/Duck.glb"), "images").summary, "1 images, 0.262 Mpixels, headers read");
  EXPECT_EQ(find(check("valid/BoxTextured.glb"), "images").summary, "1 images, 0.0655 Mpixels, headers read");
  // A mesh drawn by two nodes is checked once, with both.
  EXPECT_EQ(check("valid/SimpleMeshes.gltf").primitives.at(0).nodes.size(), 2u);
  // Both scenes' meshes.
  EXPECT_EQ(check("valid/MultipleScenes.gltf").primitives.size(), 2u);
  // Every primitive mode: strips and fans triangulated, points and lines reported.
  const auto modes = check("valid/MeshPrimitiveModes.gltf");
  std::map<int, std::size_t> triangles;
  for (const auto& p : modes.primitives) triangles[p.mode] = p.triangles;
  EXPECT_EQ(triangles,
            (std::map<int, std::size_t>{{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 18 / 3}, {5, 6 - 2}, {6, 8 - 2}}));
  std::size_t reported = 0;
  for (std::size_t k = 0; k < modes.primitives.size(); ++k)
    for (const auto& c : modes.primitives[k].checks) reported += c.name == "primitive_mode";
  EXPECT_EQ(reported, 4u);
  // Mirrored nodes (4 of 11): winding flipped with the determinant, so no normal opposes its face.
  const auto mirrored = check("valid/NegativeScaleTest.glb", qa::profile("strict").base);
  for (std::size_t k = 0; k < mirrored.primitives.size(); ++k)
    EXPECT_TRUE(find(mirrored, "normal_orientation", k).passed) << mirrored.primitives[k].name;
}

// The valid set is valid to the Khronos glTF-Validator too (0 errors; RiggedSimple has one warning).
TEST(QaCorpus, KhronosValidatorFindsNoErrorInTheValidSet) {
  std::string files;
  std::size_t n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(kCorpus + "valid"))
    if (e.path().extension() == ".glb" || e.path().extension() == ".gltf") files += " " + e.path().string(), ++n;
  const auto r = wstest::node_tool("validate.mjs", files);
  std::size_t lines = 0;
  std::istringstream in(r.output);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] != '{') continue;
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["errors"], 0) << line;
    ++lines;
  }
  EXPECT_EQ(lines, n);
}

// EXT_meshopt_compression as glTF-Transform (meshoptimizer's own encoder) writes it:
// the Fox decodes to the same triangles, its declared bounds hold exactly, and a
// corrupted stream is a finding, not a crash.
TEST(QaCorpus, MeshoptCompressedFilesAreDecoded) {
  const auto dir = wstest::scratch("qa-meshopt");
  const auto out = (dir / "fox.glb").string();
  const auto t = wstest::shell(WORLDSMITH_SOURCE_DIR "/tools/node_modules/.bin/gltf-transform meshopt " + kCorpus +
                               "valid/Fox.glb " + out);
  ASSERT_EQ(t.status, 0) << t.output;
  const std::string bytes = wstest::read_file(out);
  ASSERT_NE(bytes.find("EXT_meshopt_compression"), std::string::npos);
  const auto r = qa::check_file(bytes, "fox.glb", dir.string(), qa::profile("default").base);
  EXPECT_EQ(names(r.failed()), Set{});
  ASSERT_EQ(r.primitives.size(), 1u);
  EXPECT_EQ(r.primitives[0].triangles, 576u);
  EXPECT_TRUE(find(r, "position_bounds").passed) << find(r, "position_bounds").summary;
  EXPECT_TRUE(find(r, "skin").passed) << find(r, "skin").summary;
  EXPECT_EQ(find(r, "compression").summary, "every compressed buffer view decodes");
  // Overwrite the header byte of every compressed stream (the BIN chunk starts after the JSON chunk).
  std::uint32_t json_length;
  std::memcpy(&json_length, bytes.data() + 12, 4);
  const auto gltf = nlohmann::json::parse(bytes.substr(20, json_length));
  std::string broken = bytes;
  for (const auto& view : gltf["bufferViews"])
    if (view.contains("extensions"))
      broken[20 + json_length + 8 + view["extensions"]["EXT_meshopt_compression"].value("byteOffset", 0u)] = '\x00';
  const auto b = qa::check_file(broken, "fox.glb", dir.string(), qa::profile("default").base);
  EXPECT_TRUE(find(b, "compression").fails()) << find(b, "compression").summary;
  EXPECT_NE(find(b, "compression").summary.find("does not decode"), std::string::npos)
      << find(b, "compression").summary;
  std::filesystem::remove_all(dir);
}
