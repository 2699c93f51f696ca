// glTF 2.0 binary files (GLB) with KHR_draco_mesh_compression: writing and reading.
#pragma once
#include <array>
#include <cstdint>
#include <map>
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
  // Quantise as for at least this extent (metres from the origin): Draco
  // dequantises through its bit count, so primitives whose shared vertices
  // must decode to the same bits (a LOD's tiles) need the same count.
  double position_extent = 0.0;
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

// The material the nodes without one of their own share: metallic 0, its
// roughness, and its base colour: a factor (linear RGB; white if none) times,
// when png is not empty, that image (sRGB, embedded) over TEXCOORD_0, clamped
// to its edges.
struct SharedMaterial {
  std::string name;
  std::optional<std::array<float, 3>> base_color;
  std::vector<std::uint8_t> base_color_png;
  double roughness = 1.0;
};

// A GLB of the nodes (each with its own mesh, encoded[k] for nodes[k]), one
// shared PBR material (and one per node that asks for its own, named after
// it); the same inputs give the same bytes. Instanced nodes list
// EXT_mesh_gpu_instancing in extensionsUsed only: a consumer without it still
// draws the mesh once, and UE and Blender 3.x refuse files that require it.
std::string assemble_glb(const std::vector<Node>& nodes, const std::vector<EncodedPrimitive>& encoded,
                         const SharedMaterial& material, const std::string& generator);
inline std::string assemble_glb(const std::vector<Node>& nodes, const std::vector<EncodedPrimitive>& encoded,
                                const std::string& material_name, const std::string& generator) {
  return assemble_glb(nodes, encoded, SharedMaterial{material_name, std::nullopt, {}, 1.0}, generator);
}

// One primitive as read from a file, in glTF axes.
struct ReadPrimitive {
  std::string name;  // the node's (or mesh's) name, for messages
  int node = -1, mesh = -1, index = -1;
  std::array<double, 16> to_world{};  // the node's world matrix, column-major
  nlohmann::json extras;              // the node's
  int mode = 4;                       // as stored; strips and fans arrive as triangles in data.indices
  Primitive data;                     // decoded; indices 0..n-1 when the file has none
  std::optional<std::array<double, 3>> declared_min, declared_max;  // POSITION's, normalised as the data is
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
// checked, EXT_meshopt_compression views by meshoptimizer (tinygltf's own Draco path indexes without checks). Throws
// InputError when the file cannot be parsed at all.
std::vector<ReadPrimitive> read_gltf(std::string_view bytes, const std::string& name, const std::string& base_dir);
std::vector<ReadPrimitive> read_gltf_file(const std::string& path);

// The whole file for QA: every mesh once, with every node of every scene that
// draws it, every attribute and morph target, and what its images are.
struct ReadAttribute {
  std::vector<double> values;  // as glTF defines them: normalised integers in 0..1 or -1..1
  int components = 0, component_type = 0;
  bool normalized = false;
  std::size_t count() const { return components > 0 ? values.size() / std::size_t(components) : 0; }
};

struct MeshUse {
  int node = -1;
  std::string path;                   // node names from the scene root, "/"-separated ("node N" for unnamed ones)
  int scene = -1;                     // the first scene that reaches it
  std::array<double, 16> to_world{};  // column-major
  nlohmann::json extras;              // the node's
  int skin_joints = -1;               // joints in the node's skin; -1: no skin
  std::optional<Instancing> instances;
  std::vector<std::string> defects;  // of the node: its instancing, its skin
};

struct MeshPrimitive {
  int mesh = -1, index = -1;
  std::string name;  // the mesh's name (or "mesh N"), with " primitive K" when it has several
  int mode = 4;      // as stored
  Primitive data;    // POSITION, NORMAL, TEXCOORD_0; strips and fans triangulated; points and lines as stored
  std::size_t stored_indices = 0;                             // before strips and fans were triangulated
  std::map<std::string, ReadAttribute> attributes;            // every attribute but POSITION
  std::vector<std::map<std::string, ReadAttribute>> targets;  // morph targets
  std::optional<std::array<double, 3>> declared_min, declared_max;
  bool draco = false;
  std::vector<std::string> defects;
};

struct ReadImage {
  std::string name, mime;  // name: the image's name, URI or index
  std::size_t bytes = 0;
  int width = 0, height = 0;  // from the PNG, JPEG, WebP or KTX2 header; the pixels are not decoded
  std::string defect;         // empty: found and its header read
};

struct GltfAsset {
  std::vector<MeshPrimitive> primitives;   // mesh by mesh
  std::vector<std::vector<MeshUse>> uses;  // per mesh, in scene order; empty: the mesh is in no scene
  std::vector<ReadImage> images;
  std::vector<std::string> broken_references;  // nodes naming meshes, skins or children that do not exist
  std::vector<std::string> decoding_defects;   // EXT_meshopt_compression views that do not decode
  std::size_t scenes = 0;
  int default_scene = 0;
  // The (mesh, use) pairs of the default scene in depth-first order, as read_gltf lists them.
  std::vector<std::pair<int, std::size_t>> default_order;
};
GltfAsset read_gltf_asset(std::string_view bytes, const std::string& name, const std::string& base_dir);

// The nodes of a GLB this program wrote (translation-only nodes, their
// instancing included; materials are not read back); InputError on any defect.
std::vector<Node> read_glb(std::string_view bytes, const std::string& name_for_messages);

}  // namespace worldsmith::exporters
