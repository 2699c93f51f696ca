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

// EXT_mesh_gpu_instancing: the node's mesh drawn once per instance, with the
// instance's T * R * S before the node's own transform. glTF axes; one common
// count; an empty array leaves that attribute out (at least one is needed).
struct Instancing {
  std::vector<float> translations;  // xyz per instance
  std::vector<float> rotations;     // unit quaternions, xyzw per instance
  std::vector<float> scales;        // xyz per instance
  std::size_t count() const;        // of the first non-empty attribute
};

// The matrix of instance k (column-major, T * R * S; missing attributes are identity).
std::array<double, 16> instance_matrix(const Instancing& in, std::size_t k);

struct Node {
  std::string name;
  std::array<double, 3> translation{};  // glTF axes
  nlohmann::json extras;                // null for none
  Primitive mesh;
  std::optional<DracoSettings> draco;   // none: plain accessors
  std::optional<Instancing> instances;  // none: drawn once
  // A node with a base colour (linear RGB) or double_sided gets a material of
  // its own, named after the node; the others share the file's one material.
  std::optional<std::array<float, 3>> base_color;
  bool double_sided = false;
};

// A node's mesh ready for the file: its Draco stream (empty without Draco)
// and what a consumer decodes from it.
struct EncodedPrimitive {
  std::string draco;
  int position_id = -1, normal_id = -1, texcoord_id = -1;  // Draco attribute ids
  Primitive decoded;
};
// The decoded mesh has as many vertices and indices as the input (else a runtime error).
EncodedPrimitive encode_primitive(const Primitive& mesh, const std::optional<DracoSettings>& draco);

// A GLB of the nodes (each with its own mesh, encoded[k] for nodes[k]), one
// shared PBR material named material_name (and one per node that asks for its
// own); the same inputs give the same bytes. Instanced nodes list
// EXT_mesh_gpu_instancing in extensionsUsed only: a consumer without it still
// draws the mesh once, and UE and Blender 3.x refuse files that require it.
std::string assemble_glb(const std::vector<Node>& nodes, const std::vector<EncodedPrimitive>& encoded,
                         const std::string& material_name, const std::string& generator);

// One primitive as read from a file, in glTF axes.
struct ReadPrimitive {
  std::string name;  // the node's (or mesh's) name, for messages
  int node = -1, mesh = -1, index = -1;
  std::array<double, 16> to_world{};  // the node's world matrix, column-major
  nlohmann::json extras;              // the node's
  int mode = 4;                       // 4: triangles
  Primitive data;                     // decoded; indices 0..n-1 when the file has none
  std::optional<std::array<double, 3>> declared_min, declared_max;  // POSITION's
  bool draco = false;
  // The node's EXT_mesh_gpu_instancing, as stored (normalized rotations as
  // floats); instances sit in the node's frame: to_world * instance_matrix.
  std::optional<Instancing> instances;
  // What reading found wrong (an accessor past its buffer, a Draco stream that
  // does not decode, ...); the data is then incomplete.
  std::vector<std::string> defects;
};

// Reads a .glb or .gltf (buffers relative to base_dir) and every primitive of
// the default scene. Draco streams are decoded by Draco with every id and size
// checked (tinygltf's own Draco path indexes without checks). Throws
// InputError when the file cannot be parsed at all.
std::vector<ReadPrimitive> read_gltf(std::string_view bytes, const std::string& name, const std::string& base_dir);
std::vector<ReadPrimitive> read_gltf_file(const std::string& path);

// The nodes of a GLB this program wrote (translation-only nodes, their
// instancing included; materials are not read back); InputError on any defect.
std::vector<Node> read_glb(std::string_view bytes, const std::string& name_for_messages);

}  // namespace worldsmith::exporters
