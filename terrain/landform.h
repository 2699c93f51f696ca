// Measures of how a heightfield reads as a landscape, the figures the manifest
// reports and the tests hold the default world to: slopes, closed pits, the
// slope-area law of its drainage, and how biotope borders compare with the
// biotopes' insides.
#pragma once
#include <cstdint>
#include <vector>

#include "mesh/heightfield.h"
#include "terrain/drainage.h"

namespace worldsmith::terrain {

struct Landform {
  double steeper_than_45 = 0.0, steeper_than_60 = 0.0;  // fractions of the samples
  double slope_p50 = 0.0, slope_p99 = 0.0;              // rise over run
  double pit_area = 0.0;  // fraction of the samples more than 0.5 m below their spill height
  // Closed depressions (connected samples below their spill height) of at
  // least 1 ha and 1 m deep are lake candidates; the pits are the rest.
  int lake_candidates = 0;
  double lake_candidate_area = 0.0;     // fraction of the samples
  double pit_area_outside_lakes = 0.0;  // as pit_area, outside the lake candidates
  // Slope S = k A^-theta fitted to the medians of 0.1-decade bins of drainage
  // area A from 1e4 m² (and from 1e3 m²) to 5 % of the world, bins wholly
  // inside that range (least squares in log-log); r2 of that fit. Channels
  // only: samples more than 1 cm below their spill height lie under a lake
  // or in a pit, whose floor is no river's.
  double concavity = 0.0, concavity_r2 = 0.0;
  double concavity_from_1e3 = 0.0, concavity_r2_from_1e3 = 0.0;
  // The bins the fit from 1e3 m² used, for plotting: bin centre log10(A / m²),
  // median slope, samples.
  struct SlopeAreaBin {
    double log10_area, median_slope;
    std::size_t samples;
  };
  std::vector<SlopeAreaBin> slope_area;
  // Biotope borders: samples where no biotope has the whole weight, against those
  // where one has (the p99 of the steepest biotope's inside, the largest step of any).
  double band_slope_p99 = 0.0, inside_slope_p99 = 0.0;
  double band_max_step = 0.0, inside_max_step = 0.0;  // metres between 4-neighbours
};

// layers: per biotope one weight per sample summing to 255 (terrain::Terrain's);
// empty: no border figures. surface: h's drainage if already made (else made
// here, O(n log n)). Sequential.
Landform measure_landform(const mesh::Heightfield& h, const std::vector<std::vector<std::uint8_t>>& layers,
                          const SurfaceDrainage* surface = nullptr);

// Rise over run at sample (i, j) by central differences (one-sided at the
// edges; 0 on a grid narrower than 2).
float slope_at(const mesh::Heightfield& h, int i, int j);

}  // namespace worldsmith::terrain
