// Every input the fuzzer kept (tests/fuzz/corpus/gltf) reads or is refused
// with InputError, and QA of what reads completes: regression tests for what
// fuzzing once found.
#include <gtest/gtest.h>

#include <array>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "exporters/gltf.h"
#include "exporters/png.h"
#include "pipeline/spec.h"
#include "mesh/error.h"
#include "qa/qa.h"
#include "test_util.h"

using namespace worldsmith;

TEST(Fuzz, CorpusFilesReadOrAreRefused) {
  std::size_t files = 0, readable = 0;
  for (const auto& e : std::filesystem::directory_iterator(WORLDSMITH_SOURCE_DIR "/tests/fuzz/corpus/gltf")) {
    const std::string bytes = wstest::read_file(e.path());
    ++files;
    try {
      exporters::read_gltf(bytes, e.path().filename().string(), "/nonexistent");
      qa::check_file(bytes, e.path().filename().string(), "/nonexistent", qa::profile("default").base);
      ++readable;
    } catch (const InputError& error) {
      EXPECT_EQ(std::string(error.what()).rfind(e.path().filename().string() + ": ", 0), 0u) << error.what();
    }
  }
  EXPECT_GE(files, 3u);
  EXPECT_GE(readable, 3u);  // the seeds at least
}

// Mutants of the third-party sample models (bytes overwritten, files cut
// short, numbers in the JSON changed): each is read and checked, or refused
// with a message that names the file; never another exception, a crash or a hang.
TEST(Fuzz, MutatedSampleModelsReadOrAreRefusedByName) {
  std::uint64_t state = 0x5eed;
  auto next = [&] {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  const auto rules = qa::profile("strict").base;
  std::size_t mutants = 0, read = 0, refused = 0;
  for (const auto& e :
       std::filesystem::recursive_directory_iterator(WORLDSMITH_SOURCE_DIR "/tests/data/gltf-corpus/valid")) {
    const auto ext = e.path().extension();
    if (ext != ".glb" && ext != ".gltf") continue;
    const std::string original = wstest::read_file(e.path()), name = e.path().filename().string(),
                      dir = e.path().parent_path().string();
    for (int k = 0; k < 60; ++k) {
      std::string bytes = original;
      const auto kind = next() % 3;
      if (kind == 0) {
        for (std::uint64_t n = 1 + next() % 8; n > 0; --n) bytes[next() % bytes.size()] = char(next());
      } else if (kind == 1) {
        bytes.resize(next() % bytes.size());
      } else {
        // A number in the JSON becomes another: an index, a count, an offset, a component type.
        std::uint32_t json_length = std::uint32_t(bytes.size());
        if (ext == ".glb") std::memcpy(&json_length, bytes.data() + 12, 4);
        const std::size_t json_end = ext == ".glb" ? 20 + std::size_t(json_length) : bytes.size();
        std::vector<std::size_t> digits;
        for (std::size_t i = 0; i < std::min(json_end, bytes.size()); ++i)
          if (bytes[i] >= '0' && bytes[i] <= '9') digits.push_back(i);
        if (digits.empty()) continue;
        static const char* replacements[] = {"0", "1", "9", "-1", "65535", "4294967295", "1e9"};
        const std::string r = replacements[next() % 7];
        const std::size_t at = digits[next() % digits.size()];
        bytes.replace(at, 1, r);
        if (ext == ".glb" && r.size() != 1)
          bytes = original;  // a GLB's chunk lengths would no longer hold: overwrite instead
        if (ext == ".glb") bytes[at] = r[0];
      }
      ++mutants;
      try {
        const auto report = qa::check_file(bytes, name, dir, rules);
        (void)qa::qa_json({report});
        ++read;
      } catch (const InputError& error) {
        ++refused;
        const std::string what = error.what();
        EXPECT_EQ(what.rfind(name + ": ", 0), 0u) << what;
        EXPECT_GT(what.size(), name.size() + 10) << what;
      }
    }
  }
  EXPECT_GT(mutants, 1200u);
  EXPECT_GT(read, 100u);
  EXPECT_GT(refused, 100u);
}

namespace {

std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// PNG's CRC-32 (ISO 3309), for headers rewritten to claim other things.
std::uint32_t png_crc(const char* data, std::size_t n) {
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= std::uint8_t(data[i]);
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

// Every value's JSON Pointer in a document, containers included.
void pointers(const nlohmann::json& j, const std::string& at, std::vector<std::string>& out) {
  out.push_back(at);
  if (j.is_object())
    for (const auto& [k, v] : j.items()) pointers(v, at + "/" + k, out);
  else if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i) pointers(j[i], at + "/" + std::to_string(i), out);
}

}  // namespace

// Mutants of the default world spec, each with the verdict its mutation calls
// for: what cannot be valid (a number beyond double, nesting deeper than the
// limit, a duplicate key, an unknown key full of / ~ and control characters,
// a value of the wrong kind) is refused naming where; the rest is valid or
// refused with a JSON path. Never another exception, a crash or a hang.
TEST(Fuzz, MutatedSpecsAreValidOrRefusedWhereTheyWereChanged) {
  using nlohmann::json;
  const json base = json::parse(pipeline::default_world_json());
  std::vector<std::string> where;
  pointers(base, "", where);
  std::vector<std::string> leaves;
  for (const auto& p : where)
    if (!p.empty() && base.at(json::json_pointer(p)).is_primitive()) leaves.push_back(p);
  std::uint64_t state = 0x5bec;
  const std::string marker = "\"@@mutant@@\"";
  auto with_raw = [&](const std::string& at, const std::string& raw) {  // the value at `at` replaced by raw text
    json j = base;
    j[json::json_pointer(at)] = "@@mutant@@";
    std::string text = j.dump();
    text.replace(text.find(marker), marker.size(), raw);
    return text;
  };
  std::size_t refused = 0, valid = 0;
  for (int n = 0; n < 360; ++n) {
    const std::string at = leaves[splitmix(state) % leaves.size()];
    const std::string parent = at.substr(0, at.rfind('/'));
    std::string text, must_name;
    bool must_refuse = true;
    switch (n % 9) {
      case 0:
        text = with_raw(at, "1e999"), must_name = at;
        break;
      case 1:
        text = with_raw(at, std::string(5000, '[') + std::string(5000, ']')),
        must_name = "nested at most 64 levels deep";
        break;
      case 2: {  // an object's first key twice
        const std::string obj = parent.empty() ? "" : parent;
        const json& o = base.at(json::json_pointer(obj));
        if (!o.is_object()) continue;
        const std::string key = o.begin().key();
        text = with_raw(at, "0");
        const std::string opened = "{\"" + key + "\":";
        const std::size_t first = text.find(opened);
        if (first == std::string::npos) continue;
        text.insert(first + 1, "\"" + key + "\":0,");
        must_name = "expected each key once in an object";
        break;
      }
      case 3: {
        if (!base.at(json::json_pointer(parent)).is_object()) continue;
        json j = base;
        j[json::json_pointer(parent)]["a/b~c\x07"] = 1;
        text = j.dump(), must_name = parent + "/a~1b~0c\\u0007";
        break;
      }
      case 4:
        text = with_raw(at, base.at(json::json_pointer(at)).is_string() ? "[[1]]" : "\"x\\u0001\""), must_name = parent;
        break;
      default: {  // values that may or may not be valid there
        static const char* kValues[] = {"-1e308", "1e308", "4294967424", "-1",   "0",   "0.5",
                                        "1e-300", "-0.0",  "true",       "null", "\"\""};
        text = with_raw(at, kValues[splitmix(state) % std::size(kValues)]);
        must_refuse = false;
      }
    }
    const std::string v = wstest::spec_error(text);
    (v.empty() ? valid : refused) += 1;
    if (must_refuse) {
      EXPECT_FALSE(v.empty()) << "case " << n % 9 << " at " << at << " was accepted";
      EXPECT_NE(v.find(must_name), std::string::npos) << "case " << n % 9 << " at " << at << ": " << v.substr(0, 400);
    } else if (!v.empty()) {
      EXPECT_EQ(v.rfind("test.json", 0), 0u) << v.substr(0, 400);
      EXPECT_NE(v.find(": /"), std::string::npos) << "no JSON path: " << v.substr(0, 400);
    }
    EXPECT_EQ(v.find('\x07'), std::string::npos) << "a control character reached the message";
  }
  EXPECT_GT(refused, 200u);
  EXPECT_GT(valid, 10u);
}

// Mutants of small valid PNGs (bytes flipped, files cut short, headers that
// claim other sizes and formats with a valid CRC, chunk lengths that lie):
// each decodes, or is refused naming the file; and through a spec, naming the
// field. Never another exception, a crash, a hang or a huge allocation.
TEST(Fuzz, MutatedPngsDecodeOrAreRefusedByFileAndField) {
  const auto dir = wstest::scratch("fuzz-png");
  std::vector<std::uint16_t> h16(127 * 127);
  std::vector<std::uint8_t> m8(127 * 127);
  for (std::size_t k = 0; k < h16.size(); ++k) h16[k] = std::uint16_t(k * 977);
  for (std::size_t k = 0; k < m8.size(); ++k) m8[k] = std::uint8_t(k % 3 == 0 ? 0 : 255);
  const auto e16 = exporters::encode_png_gray16(127, 127, h16);
  const auto e8 = exporters::encode_png_gray8(127, 127, m8);
  const std::vector<std::string> seeds = {std::string(e16.begin(), e16.end()), std::string(e8.begin(), e8.end())};
  auto put_u32 = [](std::string& s, std::size_t at, std::uint32_t v) {
    for (int k = 0; k < 4; ++k) s[at + std::size_t(k)] = char((v >> (24 - 8 * k)) & 0xff);
  };
  auto fix_ihdr_crc = [&](std::string& s) {  // IHDR is bytes 12..29, its CRC 29..33
    put_u32(s, 29, png_crc(s.data() + 12, 17));
  };
  std::uint64_t state = 0x9e6;
  std::size_t decoded = 0, refused = 0;
  for (int n = 0; n < 240; ++n) {
    std::string png = seeds[std::size_t(n) % 2];
    switch (n % 7) {  // 6: the seed itself
      case 0:
        for (int k = 0; k < 4; ++k) png[8 + splitmix(state) % (png.size() - 8)] ^= char(1 + splitmix(state) % 255);
        break;
      case 1:
        png.resize(8 + splitmix(state) % (png.size() - 8));
        break;
      case 2:
        put_u32(png, 16, std::uint32_t(1 + splitmix(state) % 70000)),
            put_u32(png, 20, std::uint32_t(1 + splitmix(state) % 70000)), fix_ihdr_crc(png);
        break;
      case 3:
        put_u32(png, 16, 0xffffffffu - std::uint32_t(splitmix(state) % 16)), fix_ihdr_crc(png);
        break;
      case 4:
        png[24] = char(std::array<int, 6>{1, 2, 4, 8, 16, 32}[splitmix(state) % 6]),
        png[25] = char(splitmix(state) % 8), fix_ihdr_crc(png);
        break;
      case 5:
        put_u32(png, 33, std::uint32_t(splitmix(state)));
        break;  // the IDAT length
    }
    const auto file = dir / ("m" + std::to_string(n) + ".png");
    wstest::write_file(file, png);
    try {
      const auto image = exporters::read_png(file.string());
      EXPECT_EQ(image.values.size(),
                std::size_t(image.width) * std::size_t(image.height) * std::size_t(image.channels));
      ++decoded;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(file.string() + ": ", 0), 0u) << e.what();
      ++refused;
    }
    if (n % 4 == 0) {  // as a base heightmap: valid, or refused by the field
      const std::string spec =
          R"({"size": 127, "biotopes": [{"name": "a", "noise": {"octaves": 2}}], "base_heightmap": {"path": ")" +
          file.string() + R"(", "range_m": [0, 100]}})";
      const std::string v = wstest::spec_error(spec);
      if (!v.empty()) EXPECT_EQ(v.rfind("test.json: /base_heightmap/path: ", 0), 0u) << v.substr(0, 300);
    }
  }
  EXPECT_GT(refused, 150u);
  EXPECT_GT(decoded, 240u / 7);
  std::filesystem::remove_all(dir);
}
