// The scatter stage: the spec's species on the shipped terrain and road meshes.
#pragma once
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "exporters/files.h"
#include "exporters/landscape.h"
#include "exporters/manifest.h"
#include "exporters/preview.h"
#include "pipeline/spec.h"
#include "terrain/terrain.h"
#include "scatter/ground.h"
#include "scatter/scatter.h"

namespace worldsmith::pipeline {

struct ScatterOutput {
  scatter::ScatterResult result;
  std::vector<std::string> names;      // per species
  std::vector<scatter::Asset> assets;  // per species (render mesh for instances.glb)
  double ground_build_seconds = 0.0;   // reading the meshes and building the Embree scene
  std::size_t ground_triangles = 0;
  // Per instance: the base height (world metres) on what UE draws, for the UE
  // tables. The Landscape as UE triangulates it; on a road deck the higher of
  // the Landscape and the deck (both are drawn, the top one is seen).
  std::vector<double> ue_z;
};

// The triangles of GLB files this program wrote (terrain LOD0, roads), in
// world metres; vertical triangles (skirts) are left out: nothing stands on them.
scatter::TriangleSoup ground_triangles(std::string_view glb, const std::string& name);

// The species' assets, one per species, loaded before anything is written:
// InputError naming /scatter/species/<k>/asset (or /collision) for a file that
// is not a usable glTF, or for a species that would need too many candidates.
std::vector<scatter::Asset> load_scatter_assets(const WorldSpec& spec);

// Makes each species' density map from the biotope weights, noise and mask,
// and places every species on the ground.
// Instances stand on the meshes (their Instance::position); ue_z puts them on the Landscape
// as UE draws it from the heights, `encoding` and `import` (made once the maps are gone).
// water_mask (per sample, may be empty): none stands in water or one sample from it.
// bridges_mask (per sample, may be empty): none stands there (under a bridge).
ScatterOutput run_scatter(const WorldSpec& spec, std::vector<scatter::Asset> assets, const terrain::Terrain& terrain,
                          const exporters::HeightEncoding& encoding, const exporters::LandscapeImport& import,
                          std::string_view lod0_glb, std::string_view roads_glb,
                          const std::vector<std::uint8_t>& water_mask = {},
                          const std::vector<std::uint8_t>& bridges_mask = {},
                          const std::function<void(double)>& progress = {});

// Writes scatter/instances.csv, instances_datatable.csv, instances.json,
// instances.glb (and rejected.csv when the spec asks) and fills info.scatter.
void write_scatter_files(exporters::OutputDir& out, const WorldSpec& spec, const ScatterOutput& sc, bool draco,
                         exporters::ManifestInfo& info);

// Every instance as a preview dot of its footprint, the smallest species drawn first.
std::vector<exporters::PreviewDot> preview_dots(const ScatterOutput& sc);
// Every rejected candidate (when kept) as a one-pixel dot in the colour of its reason.
std::vector<exporters::PreviewDot> rejected_dots(const ScatterOutput& sc);

}  // namespace worldsmith::pipeline
