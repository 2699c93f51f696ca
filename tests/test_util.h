// Helpers shared by the tests: small specs, running the CLI, reading files.
#pragma once
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "mesh/error.h"
#include "pipeline/spec.h"

namespace wstest {

inline worldsmith::pipeline::WorldSpec spec_from(const std::string& json, const std::string& base_dir = ".") {
  return worldsmith::pipeline::parse_world_spec(json, "test.json", base_dir);
}

// The spec's refusal ("" when it is valid); any other exception is the test's failure.
inline std::string spec_error(const std::string& json, const std::string& base_dir = ".") {
  try {
    spec_from(json, base_dir);
  } catch (const worldsmith::InputError& e) {
    return e.what();
  }
  return "";
}

// A GLB of a JSON text and a BIN chunk (each padded as the format asks; no BIN chunk when empty).
inline std::string glb_of(std::string json, std::string bin) {
  while (json.size() % 4) json += ' ';
  while (bin.size() % 4) bin += '\0';
  std::string glb = "glTF";
  auto u32 = [&](std::uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
  u32(2), u32(std::uint32_t(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size())));
  u32(std::uint32_t(json.size())), u32(0x4E4F534Au), glb += json;
  if (!bin.empty()) u32(std::uint32_t(bin.size())), u32(0x004E4942u), glb += bin;
  return glb;
}

// A GLB's JSON chunk and its BIN chunk (empty when it has none).
inline std::pair<nlohmann::json, std::string> glb_chunks(const std::string& glb) {
  auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, glb.data() + at, 4);
    return v;
  };
  const std::size_t json_len = u32(12), bin_at = 20 + json_len;
  return {nlohmann::json::parse(glb.substr(20, json_len)),
          glb.size() > bin_at + 8 ? glb.substr(bin_at + 8, u32(bin_at)) : std::string()};
}

// The thesis's plains (table 5.1) west of its mountains (table 5.2), 100 m per amplitude unit.
inline std::string plains_beside_mountains(const std::string& blend, int size = 505) {
  return R"({"size": )" + std::to_string(size) + R"(,
    "biotopes": [
      {"name": "plains", "height_scale": 100, "noise": {"seed": 0, "octaves": 3, "amplitude": 0.25, "persistence": 0.5, "frequency": 0.015, "lacunarity": 1.0}},
      {"name": "mountains", "height_scale": 100, "noise": {"seed": 0, "octaves": 12, "amplitude": 7.0, "persistence": 0.5, "frequency": 0.0015, "lacunarity": 2.0, "modifier": "turbulence"}}
    ],
    "layout": {"type": "manual_voronoi", "sites": [{"x": )" +
         std::to_string(size / 5) + R"(, "y": )" + std::to_string(size / 2) + R"(, "biotope": "plains"}, {"x": )" +
         std::to_string(4 * size / 5) + R"(, "y": )" + std::to_string(size / 2) +
         R"(, "biotope": "mountains"}]},
    "blend": )" +
         blend + "}";
}

// 253 m of ground 10 m high round a pond biotope at 0 m in the middle: a lake once it has `water`.
inline std::string pond_world() {
  return R"({"size": 253, "spacing": 1,
    "biotopes": [{"name": "ground", "base_height": 10, "noise": {"octaves": 2, "amplitude": 1, "frequency": 0.01}},
                 {"name": "pond", "base_height": 0, "noise": {"octaves": 2, "amplitude": 0.5, "frequency": 0.01}}],
    "layout": {"type": "manual_voronoi", "sites": [{"x": 20, "y": 20, "biotope": "ground"},
      {"x": 232, "y": 20, "biotope": "ground"}, {"x": 20, "y": 232, "biotope": "ground"},
      {"x": 232, "y": 232, "biotope": "ground"}, {"x": 126, "y": 126, "biotope": "pond"}]},
    "blend": {"width": 30}})";
}

struct RunResult {
  int status = -1;
  std::string output;  // stdout and stderr
};

// Runs a shell command; stdout and stderr together.
inline RunResult shell(const std::string& command) {
  RunResult r;
  const std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline RunResult run(const std::string& args) { return shell(std::string(WORLDSMITH_BINARY) + " " + args); }

// A script of tools/ (the npm glTF clients `make test` installs) run with node.
inline RunResult node_tool(const std::string& script, const std::string& args) {
  return shell("node " WORLDSMITH_SOURCE_DIR "/tools/" + script + " " + args);
}

// tools/validate_schema.mjs (Ajv, draft 2020-12, strict): one line per file, "FILE: valid" or "FILE: invalid: ...".
inline RunResult validate_schema(const std::string& schema, const std::vector<std::filesystem::path>& files) {
  std::string args = schema;
  for (const auto& f : files) args += " " + f.string();
  return node_tool("validate_schema.mjs", args);
}

// The validator's verdict for `file`: "valid" or "invalid: ...".
inline std::string schema_verdict(const std::string& output, const std::filesystem::path& file) {
  std::istringstream lines(output);
  std::string line;
  while (std::getline(lines, line))
    if (line.rfind(file.string() + ": ", 0) == 0) return line.substr(file.string().size() + 2);
  return "(no line for " + file.string() + ")";
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_file(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// A fresh empty directory for one test.
inline std::filesystem::path scratch(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() / ("worldsmith-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

// Base64 for data URIs in hand-made glTF files.
inline std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t k = 0; k < in.size(); k += 3) {
    const std::size_t n = std::min<std::size_t>(3, in.size() - k);
    unsigned v = 0;
    for (std::size_t i = 0; i < 3; ++i) v = v << 8 | (i < n ? unsigned(std::uint8_t(in[k + i])) : 0u);
    for (std::size_t i = 0; i < 4; ++i) out += i <= n ? t[(v >> (18 - 6 * i)) & 63] : '=';
  }
  return out;
}

}  // namespace wstest
