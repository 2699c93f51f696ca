// A road's elevation along its centerline: smoothed, and never steeper than its grade limit.
#pragma once
#include <span>
#include <vector>

namespace worldsmith::roads {

// `ground`: terrain heights sampled every `spacing` metres along the
// centerline. The profile is their moving average over `smoothing_m` metres,
// then limited so that no step rises or falls more than max_grade * spacing
// (a forward and a backward pass: the road cuts and fills instead of
// following every bump). Throws std::invalid_argument for a non-positive
// spacing or a negative grade or smoothing.
std::vector<double> road_profile(std::span<const double> ground, double spacing, double max_grade, double smoothing_m);

}  // namespace worldsmith::roads
