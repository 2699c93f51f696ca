// glTF 2.0 binary files (GLB) with KHR_draco_mesh_compression: writing and reading.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace worldsmith::exporters {

// The one place world axes meet glTF's: worldsmith is X east, Y north, Z up,
// metres, right-handed; glTF is Y up, metres, right-handed. (X, Y, Z) -> (X, Z, -Y).
std::array<double, 3> to_gltf(const std::array<double, 3>& world);
std::array<double, 3> from_gltf(const std::array<double, 3>& gltf);

// One triangle primitive in glTF axes: xyz per vertex, uv per vertex.
struct Primitive {
  std::vector<float> positions, normals, texcoords;
  std::vector<std::uint32_t> indices;
  std::size_t vertex_count() const { return positions.size() / 3; }
};

// Draco settings for one primitive. Positions are quantised on a grid of
// `position_step` metres from `position_origin`, so a caller that knows its
// error budget chooses the step (the decoded position is within step / 2).
struct DracoSettings {
  double position_step = 1.0 / 1024;
  std::array<double, 3> position_origin{};
  int normal_bits = 12;
  int texcoord_bits = 16;
};

struct Node {
  std::string name;
  std::array<double, 3> translation{};  // glTF axes
  nlohmann::json extras;                // null for none
  Primitive mesh;
  std::optional<DracoSettings> draco;   // none: plain accessors
};

// A node's mesh ready for the file: its Draco stream (empty without Draco)
// and what a consumer decodes from it.
struct EncodedPrimitive {
  std::string draco;
  int position_id = -1, normal_id = -1, texcoord_id = -1;  // Draco attribute ids
  Primitive decoded;
};
EncodedPrimitive encode_primitive(const Primitive& mesh, const std::optional<DracoSettings>& draco);

// A GLB of the nodes (each with its own mesh, encoded[k] for nodes[k]), one
// PBR material; the same inputs give the same bytes.
std::string assemble_glb(const std::vector<Node>& nodes, const std::vector<EncodedPrimitive>& encoded,
                         const std::string& material_name, const std::string& generator);

// Reads a GLB (Draco decoded through tinygltf). Throws InputError on anything unreadable.
std::vector<Node> read_glb(std::string_view bytes, const std::string& name_for_messages);

}  // namespace worldsmith::exporters
