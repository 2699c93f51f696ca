// WorldSpec: the parsed, fully validated world description (docs/world-spec.md).
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mesh/image.h"
#include "roads/road.h"
#include "scatter/scatter.h"
#include "terrain/terrain.h"
#include "water/water.h"

namespace worldsmith::pipeline {

// One terrain mesh LOD: a maximum vertical error (metres) or a triangle budget.
struct MeshLodSpec {
  std::optional<double> max_error;
  std::optional<std::int64_t> max_triangles;
};

struct MeshesSpec {
  std::vector<MeshLodSpec> lods;  // empty: derived from the relief
  std::optional<int> tile_quads;  // default: whole UE landscape components, <= 512 quads
  double skirt_depth = 0.0;       // metres; 0 = no skirts
  bool draco = true;
};

// What of the offline viewer a pack carries (docs/viewer.md).
enum class ViewerExport { full, without_masks, none };

struct ExportSpec {
  std::optional<std::array<int, 2>> landscape_tiles;  // World Partition tiles [nx, ny]
  int preview_max_size = 2048;
  MeshesSpec meshes;
  ViewerExport viewer = ViewerExport::full;
};

enum class RoadPlanner { manual, astar, thesis };

// One road (docs/world-spec.md "roads"). Points are world metres, X east, Y north.
struct RoadSpec {
  std::string name;
  RoadPlanner planner = RoadPlanner::manual;
  std::vector<std::array<double, 2>> points;  // manual: control points; astar/thesis: start, waypoints, end
  // The deck, its verges, shoulders, profile and banking, as the roads stage takes them
  // (width, shoulder, strength, cross_fall, max_grade, smoothing, bank, bank_radius, verge, verge_fall).
  roads::RoadParams params;
  double tangent_jitter = 0.0;  // manual: metres of seeded displacement of the interior control points' tangents
  std::int64_t seed = 0;
  // astar
  double grade_weight = 10.0, curvature_weight = 1.0, water_penalty = 10.0, reuse_factor = 1.0, bridge_cost = 100.0;
  std::optional<int> headings;  // 16, 32, 48 or 80; none: 16, more only if the road cannot be found
  std::optional<double> water_level;
  std::vector<std::pair<int, double>> avoid;  // biotope index, cost multiplier
  // thesis
  double thesis_tile = 64.0;
  int thesis_tries = 16;
};

// One scattered species (docs/world-spec.md "scatter"): where and how densely
// it grows, as written, and the placement rules the scatter stage takes as they are.
struct SpeciesSpec {
  std::string name;
  std::string asset;                             // "builtin:<name>" or a .glb/.gltf path as written in the spec
  std::string asset_path;                        // resolved against the spec's folder ("" for built-ins)
  std::string collision, collision_path;         // optional collision mesh, the same way; "" = the asset itself
  std::vector<std::pair<int, double>> biotopes;  // biotope index, density factor (the weights blend them)
  double density = 0.0;                          // instances per hectare where the biotope weights sum to 1
  std::optional<std::int64_t> count;  // instead of density: this many in the world (fewer if the rules refuse)
  std::optional<terrain::NoiseLayer> density_noise;  // density factor clamp(0.5 + noise, 0, 1)
  std::string density_mask, density_mask_path;       // optional grayscale PNG over the world, north up
  mesh::Image16 density_mask_raster;                 // decoded at validation (values 0..65535)
  std::int64_t seed = 0;                             // as written; the stage joins the name to it
  // spacing, spacing_others, slope, altitude, relative_height and _radius,
  // road_distance, priority and its radius, yaw, align, scale, collide.
  scatter::SpeciesRules rules;
  scatter::Interval water_distance;  // metres from the nearest water sample (through the density map)
};

struct ScatterSpec {
  std::vector<SpeciesSpec> species;  // in spec order
  bool write_rejected = false;       // scatter/rejected.csv: every refused candidate and why
};

struct InputFile {
  std::string path;  // as written in the spec
  std::string sha256;
};

struct WorldSpec {
  std::string name = "world";
  std::string source;               // file name used in messages
  std::string base_dir = ".";       // the folder its relative paths are relative to
  int width = 2017, height = 2017;  // samples
  double spacing = 1.0;             // metres
  std::array<double, 2> origin{0.0, 0.0};
  std::vector<terrain::Biotope> biotopes;
  terrain::Layout layout;
  terrain::Blend blend;
  std::optional<terrain::ErosionParams> erosion;  // none: the blended heights as they are
  std::optional<water::WaterParams> water;        // none: no lakes, rivers or sea
  std::optional<terrain::BaseHeightmap> base_heightmap;
  std::vector<RoadSpec> roads;
  ScatterSpec scatter;
  ExportSpec exports;
  std::vector<InputFile> inputs;  // files the spec refers to, for the manifest
  std::string normalised_json;    // sorted keys, no whitespace: what spec_sha256 hashes
};

// The terrain stage's view of a spec.
terrain::TerrainParams terrain_params(const WorldSpec& spec);
// The erosion stage's: the spec's erosion section with the biotopes' materials.
terrain::ErosionParams erosion_params(const WorldSpec& spec);

// Parses and validates a spec completely; throws InputError listing every problem
// ("<source>: <json path>: expected ..., got ..."). `base_dir` resolves relative paths.
WorldSpec parse_world_spec(const std::string& text, const std::string& source, const std::string& base_dir);

// Reads the file and parses it; unreadable files are InputErrors too.
WorldSpec load_world_spec(const std::string& path);

// The embedded default world (examples/default.json).
WorldSpec default_world_spec();
const std::string& default_world_json();

}  // namespace worldsmith::pipeline
