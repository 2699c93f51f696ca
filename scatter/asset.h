// Scatter assets: the meshes instances show and collide with, and the built-in proxies.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace worldsmith::scatter {

// A triangle mesh in an asset's own frame: world axes (X east, Y north, Z up),
// metres, the base (where the asset meets the ground) at the origin.
struct AssetMesh {
  std::vector<std::array<float, 3>> positions;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  // Largest distance of a vertex from the origin: the bounding sphere at scale 1.
  double radius() const;
  // Smallest and largest corner of the vertices.
  std::array<std::array<float, 3>, 2> bounds() const;
};

struct Asset {
  std::string name;                              // "builtin:tree", or the file as written in the spec
  AssetMesh render;                              // what instances.glb shows
  AssetMesh collision;                           // what the exact collision tests use
  std::array<float, 3> color{0.5f, 0.5f, 0.5f};  // linear base colour of its material in instances.glb
};

// The built-in proxies, generated in code so that a world scatters without
// external files: "tree" (a trunk and a cone; collides with its trunk),
// "rock" (a lumpy icosphere), "bush" (a squat lumpy icosphere), "grass" (three blades fanning out).
std::optional<Asset> builtin_asset(std::string_view name);
const std::vector<std::string>& builtin_asset_names();

}  // namespace worldsmith::scatter
