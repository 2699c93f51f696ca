// manifest.json: every file written, the spec hash, the UE5 import settings, timings.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "exporters/files.h"
#include "exporters/landscape.h"

namespace worldsmith::exporters {

struct StageTime {
  std::string name;
  double seconds = 0.0;
};

// One terrain LOD file as the manifest lists it.
struct MeshLodEntry {
  std::string path;
  int lod = 0;
  double error_bound_m = 0.0, max_error_m = 0.0;
  std::size_t triangles = 0, tiles = 0;
  double draco_position_step_m = 0.0;        // 0: no Draco
  std::optional<std::size_t> max_triangles;  // when the LOD was asked for as a budget
};

// One road as the manifest lists it (its centerline is in roads/roads.json).
struct RoadEntry {
  std::string name, planner;
  double length_m = 0.0, width_m = 0.0, max_grade = 0.0, profile_max_grade = 0.0;
  double max_cut_m = 0.0, max_fill_m = 0.0;
  std::size_t triangles = 0;
};

// The QA verdict on one written file (details in qa/report.json).
struct QaSummary {
  std::string path;
  bool passed = true;
  std::vector<std::string> failed_checks;
};

struct ManifestInfo {
  std::string world_name;
  std::string spec_sha256;
  std::vector<WrittenFile> inputs;  // files the spec refers to (bytes unused)
  std::vector<std::string> biotopes;
  int width = 0, height = 0;
  double spacing = 1.0;
  HeightEncoding encoding;
  LandscapeImport landscape;
  std::vector<MeshLodEntry> meshes;
  std::vector<QaSummary> qa;
  std::vector<RoadEntry> roads;
  std::optional<std::string> roads_mesh;             // meshes/roads.glb when there are roads
  std::optional<std::string> water_mesh;             // meshes/water.glb when there is water
  std::optional<std::string> bridges_mesh;           // meshes/bridges.glb when a road crosses water
  nlohmann::json bridges = nlohmann::json::array();  // per bridge: name, road, length, clearance, ...
  std::optional<std::string> instances_mesh;         // scatter/instances.glb when anything was scattered
  int mesh_tile_quads = 0;
  double mesh_skirt_depth_m = 0.0;
  nlohmann::json scatter;                          // the scatter stage's summary; null without species
  nlohmann::json landform;                         // the terrain's measures (terrain/landform.h)
  nlohmann::json erosion;                          // the erosion parameters that ran; null without erosion
  nlohmann::json water;                            // lakes, rivers, what was filled; null without water
  nlohmann::json masks = nlohmann::json::array();  // landscape/masks/*.png: path, meaning, encoding
  std::vector<StageTime> stages;
  std::vector<std::string> notes;
};

// The manifest's text: keys sorted, two-space indent; `files` as given.
std::string manifest_json(const ManifestInfo& info, const std::vector<WrittenFile>& files);

}  // namespace worldsmith::exporters
