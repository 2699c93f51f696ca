// Mesh QA over glTF files: `worldsmith qa`, and the check of every build's own meshes.
#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "exporters/qa_report.h"
#include "mesh/heightfield.h"
#include "mesh/mesh_checks.h"
#include "pipeline/log.h"

namespace worldsmith::pipeline {

struct QaSettings {
  mesh::QaRules rules;
  std::optional<std::size_t> max_file_triangles;
  std::optional<double> max_error_m;   // for heightmap_error when a file states no bound
  const mesh::Heightfield* heightfield = nullptr;  // world axes; heightmap_error is checked when given
};

// Reads a rules file (JSON object; unknown keys and bad values are InputError naming the key).
QaSettings read_qa_rules(const std::string& path);

// Checks one file (bytes as read; `name` in messages and the report). Throws
// InputError when it cannot be parsed as glTF at all.
exporters::QaFileReport qa_file(std::string_view bytes, const std::string& name, const std::string& base_dir, const QaSettings& settings);

// Terrain and roads meet exactly: every open edge of the road meshes is an
// edge around a hole in the terrain file, with identical end points, and every
// such hole edge belongs to a road. (World glTF axes, decoded positions.)
mesh::QaCheck road_seams(std::string_view terrain_glb, std::string_view roads_glb, const std::string& name);

struct QaCommand {
  std::vector<std::string> inputs;  // files or directories (searched for .glb and .gltf)
  std::optional<std::string> rules;
  std::optional<std::string> heightmap;
  double z_min = 0.0, z_max = 0.0, spacing = 1.0;
  bool json = false;
  std::string out_dir;  // report.json and report.html; empty: none
};

// Returns true when every check passed. InputError for unreadable input (nothing written).
bool run_qa_command(const QaCommand& command, Log& log);

}  // namespace worldsmith::pipeline
