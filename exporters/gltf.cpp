// The one translation unit with tinygltf's implementation and Draco's encoder.
#include "exporters/gltf.h"  // first: nlohmann::json with its default visibility

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_USE_CPP14
#include <tiny_gltf.h>

#include <draco/compression/decode.h>
#include <draco/compression/expert_encode.h>
#include <draco/mesh/mesh.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <stdexcept>

#include "exporters/json_input.h"
#include "mesh/error.h"

namespace worldsmith::exporters {

std::array<double, 3> to_gltf(const std::array<double, 3>& w) { return {w[0], w[2], -w[1]}; }
std::array<double, 3> from_gltf(const std::array<double, 3>& g) { return {g[0], -g[2], g[1]}; }

namespace {

constexpr int kComponentFloat = TINYGLTF_COMPONENT_TYPE_FLOAT;

int add_draco_attribute(draco::Mesh& m, draco::GeometryAttribute::Type type, int components,
                        const std::vector<float>& values) {
  draco::GeometryAttribute a;
  a.Init(type, nullptr, std::uint8_t(components), draco::DT_FLOAT32, false, std::int64_t(sizeof(float)) * components,
         0);
  const std::size_t n = values.size() / std::size_t(components);
  const int id = m.AddAttribute(a, true, std::uint32_t(n));
  auto* att = m.attribute(id);
  for (std::size_t k = 0; k < n; ++k)
    att->SetAttributeValue(draco::AttributeValueIndex(std::uint32_t(k)), values.data() + k * std::size_t(components));
  return id;
}

// Bits for a grid of `step` over [0, extent]; at most 30 (Draco's limit).
int bits_for(double extent, double step) {
  int bits = 1;
  while (bits < 30 && double((1u << bits) - 1) * step < extent) ++bits;
  return bits;
}

EncodedPrimitive encode_draco(const Primitive& p, const DracoSettings& s) {
  draco::Mesh m;
  const std::size_t n = p.vertex_count();
  m.set_num_points(std::uint32_t(n));
  EncodedPrimitive out;
  const int pos = add_draco_attribute(m, draco::GeometryAttribute::POSITION, 3, p.positions);
  const int nor = p.normals.empty() ? -1 : add_draco_attribute(m, draco::GeometryAttribute::NORMAL, 3, p.normals);
  const int tex =
      p.texcoords.empty() ? -1 : add_draco_attribute(m, draco::GeometryAttribute::TEX_COORD, 2, p.texcoords);
  m.SetNumFaces(p.indices.size() / 3);
  for (std::size_t f = 0; f < p.indices.size() / 3; ++f)
    m.SetFace(draco::FaceIndex(std::uint32_t(f)),
              {draco::PointIndex(p.indices[3 * f]), draco::PointIndex(p.indices[3 * f + 1]),
               draco::PointIndex(p.indices[3 * f + 2])});
  double extent = s.position_extent;
  for (std::size_t k = 0; k < p.positions.size(); ++k)
    extent = std::max(extent, double(p.positions[k]) - s.position_origin[k % 3]);
  const int bits = bits_for(extent, s.position_step);
  if (double((1u << bits) - 1) * s.position_step < extent)
    throw std::runtime_error("Draco: a position grid of " + std::to_string(s.position_step) +
                             " m needs more than 30 bits");
  draco::ExpertEncoder enc(m);
  const float origin[3] = {float(s.position_origin[0]), float(s.position_origin[1]), float(s.position_origin[2])};
  // range = step * (2^bits - 1) makes Draco's step exactly `position_step`.
  enc.SetAttributeExplicitQuantization(pos, bits, 3, origin, float(s.position_step * double((1u << bits) - 1)));
  if (nor >= 0) enc.SetAttributeQuantization(nor, s.normal_bits);
  if (tex >= 0) enc.SetAttributeQuantization(tex, s.texcoord_bits);
  // Speed 7 measured both smaller and faster than 5 on terrain tiles (docs/PERFORMANCE.md).
  enc.SetSpeedOptions(7, 7);
  draco::EncoderBuffer buffer;
  const draco::Status st = enc.EncodeToBuffer(&buffer);
  if (!st.ok()) throw std::runtime_error(std::string("Draco encoding failed: ") + st.error_msg());
  out.draco.assign(buffer.data(), buffer.size());
  out.position_id = int(m.attribute(pos)->unique_id());
  if (nor >= 0) out.normal_id = int(m.attribute(nor)->unique_id());
  if (tex >= 0) out.texcoord_id = int(m.attribute(tex)->unique_id());
  return out;
}

// A decoded attribute's values per point, and the faces' indices: both
// Draco readers (our own streams, and any file's) go through these.
std::vector<float> point_values(const draco::Mesh& m, const draco::PointAttribute* a, int components) {
  std::vector<float> v;
  if (!a) return v;
  v.resize(std::size_t(m.num_points()) * std::size_t(components));
  for (draco::PointIndex i(0); i < m.num_points(); ++i)
    a->ConvertValue<float>(a->mapped_index(i), std::int8_t(components),
                           v.data() + std::size_t(i.value()) * std::size_t(components));
  return v;
}

std::vector<std::uint32_t> face_indices(const draco::Mesh& m) {
  std::vector<std::uint32_t> idx;
  idx.reserve(std::size_t(m.num_faces()) * 3);
  for (draco::FaceIndex f(0); f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) idx.push_back(m.face(f)[c].value());
  return idx;
}

Primitive decode_draco(const std::string& bytes) {
  draco::DecoderBuffer buffer;
  buffer.Init(bytes.data(), bytes.size());
  draco::Decoder dec;
  auto result = dec.DecodeMeshFromBuffer(&buffer);
  if (!result.ok())
    throw std::runtime_error("Draco decoding of our own stream failed: " + result.status().error_msg_string());
  const draco::Mesh& m = *result.value();
  Primitive p;
  p.positions = point_values(m, m.GetNamedAttribute(draco::GeometryAttribute::POSITION), 3);
  p.normals = point_values(m, m.GetNamedAttribute(draco::GeometryAttribute::NORMAL), 3);
  p.texcoords = point_values(m, m.GetNamedAttribute(draco::GeometryAttribute::TEX_COORD), 2);
  p.indices = face_indices(m);
  return p;
}

tinygltf::Value to_value(const nlohmann::json& j) {
  if (j.is_boolean()) return tinygltf::Value(j.get<bool>());
  if (j.is_number_integer()) return tinygltf::Value(j.get<int>());
  if (j.is_number()) return tinygltf::Value(j.get<double>());
  if (j.is_string()) return tinygltf::Value(j.get<std::string>());
  if (j.is_array()) {
    tinygltf::Value::Array a;
    for (const auto& e : j) a.push_back(to_value(e));
    return tinygltf::Value(std::move(a));
  }
  tinygltf::Value::Object o;
  if (j.is_object())
    for (const auto& [k, e] : j.items()) o[k] = to_value(e);
  return tinygltf::Value(std::move(o));
}

nlohmann::json from_value(const tinygltf::Value& v) {
  if (v.IsBool()) return v.Get<bool>();
  if (v.IsInt()) return v.Get<int>();
  if (v.IsNumber()) return v.GetNumberAsDouble();
  if (v.IsString()) return v.Get<std::string>();
  if (v.IsArray()) {
    nlohmann::json a = nlohmann::json::array();
    for (std::size_t k = 0; k < v.ArrayLen(); ++k) a.push_back(from_value(v.Get(int(k))));
    return a;
  }
  if (v.IsObject()) {
    nlohmann::json o = nlohmann::json::object();
    for (const auto& k : v.Keys()) o[k] = from_value(v.Get(k));
    return o;
  }
  return nullptr;
}

// Appends bytes to the binary buffer, 4-byte aligned; returns the new buffer view.
int add_view(tinygltf::Model& model, const void* data, std::size_t size, int target) {
  auto& bin = model.buffers[0].data;
  while (bin.size() % 4) bin.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = bin.size();
  view.byteLength = size;
  view.target = target;
  const auto* b = static_cast<const unsigned char*>(data);
  bin.insert(bin.end(), b, b + size);
  model.bufferViews.push_back(view);
  return int(model.bufferViews.size() - 1);
}

int add_accessor(tinygltf::Model& model, int view, int component, std::size_t count, int type,
                 std::vector<double> min = {}, std::vector<double> max = {}) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.componentType = component;
  a.count = count;
  a.type = type;
  a.minValues = std::move(min);
  a.maxValues = std::move(max);
  model.accessors.push_back(a);
  return int(model.accessors.size() - 1);
}

}  // namespace

EncodedPrimitive encode_primitive(const Primitive& mesh, const std::optional<DracoSettings>& draco) {
  if (!draco) return EncodedPrimitive{{}, -1, -1, -1, mesh};
  EncodedPrimitive e = encode_draco(mesh, *draco);
  e.decoded = decode_draco(e.draco);
  // Callers check the decoded mesh vertex by vertex: Draco may reorder, never drop or merge.
  const auto& d = e.decoded;
  if (d.positions.size() != mesh.positions.size() || d.indices.size() != mesh.indices.size())
    throw std::runtime_error("Draco changed the mesh's size (" + std::to_string(mesh.vertex_count()) + " vertices, " +
                             std::to_string(mesh.indices.size() / 3) + " triangles in; " +
                             std::to_string(d.vertex_count()) + ", " + std::to_string(d.indices.size() / 3) + " out)");
  return e;
}

std::size_t Instancing::count() const {
  if (!translations.empty()) return translations.size() / 3;
  if (!rotations.empty()) return rotations.size() / 4;
  return scales.size() / 3;
}

std::string assemble_glb(const std::vector<Node>& nodes, const std::vector<EncodedPrimitive>& encoded,
                         const SharedMaterial& shared_look, const std::string& generator) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = generator;
  model.buffers.resize(1);
  auto add_material = [&](const std::string& name, const std::optional<std::array<float, 3>>& color, bool double_sided,
                          double roughness = 1.0) {
    tinygltf::Material material;
    material.name = name;
    material.pbrMetallicRoughness.metallicFactor = 0.0;
    material.pbrMetallicRoughness.roughnessFactor = roughness;
    // Six decimals: a float colour written as a double would show its binary tail.
    if (color)
      material.pbrMetallicRoughness.baseColorFactor = {std::round(double((*color)[0]) * 1e6) / 1e6,
                                                       std::round(double((*color)[1]) * 1e6) / 1e6,
                                                       std::round(double((*color)[2]) * 1e6) / 1e6, 1.0};
    material.doubleSided = double_sided;
    model.materials.push_back(material);
    return int(model.materials.size() - 1);
  };
  auto own_material = [](const Node& n) { return n.base_color.has_value() || n.double_sided; };
  // The shared material comes first, as it always has (existing files keep their bytes), unless no node uses it.
  const bool shared = std::any_of(nodes.begin(), nodes.end(), [&](const Node& n) { return !own_material(n); });
  if (shared) {
    add_material(shared_look.name, shared_look.base_color, false, shared_look.roughness);
    if (!shared_look.base_color_png.empty()) {
      tinygltf::Image image;
      image.name = shared_look.name;
      image.mimeType = "image/png";
      image.bufferView = add_view(model, shared_look.base_color_png.data(), shared_look.base_color_png.size(), 0);
      model.images.push_back(image);
      tinygltf::Sampler sampler;
      sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
      sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
      sampler.wrapS = sampler.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;  // one image over the whole world
      model.samplers.push_back(sampler);
      tinygltf::Texture texture;
      texture.source = 0;
      texture.sampler = 0;
      model.textures.push_back(texture);
      model.materials[0].pbrMetallicRoughness.baseColorTexture.index = 0;
    }
  }
  bool any_draco = false, any_instancing = false;
  tinygltf::Scene scene;
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const Node& node = nodes[k];
    const Primitive& d = encoded[k].decoded;
    std::vector<double> lo(3, 1e300), hi(3, -1e300);
    for (std::size_t v = 0; v < d.positions.size(); ++v)
      lo[v % 3] = std::min(lo[v % 3], double(d.positions[v])), hi[v % 3] = std::max(hi[v % 3], double(d.positions[v]));
    const std::size_t n = d.vertex_count();
    const bool small = n <= 65535;
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.material = own_material(node) ? add_material(node.name, node.base_color, node.double_sided) : 0;
    const int index_type = small ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT : TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    if (node.draco) {
      any_draco = true;
      const EncodedPrimitive& s = encoded[k];
      const int view = add_view(model, s.draco.data(), s.draco.size(), 0);
      prim.attributes["POSITION"] = add_accessor(model, -1, kComponentFloat, n, TINYGLTF_TYPE_VEC3, lo, hi);
      tinygltf::Value::Object attrs{{"POSITION", tinygltf::Value(s.position_id)}};
      if (s.normal_id >= 0) {
        prim.attributes["NORMAL"] = add_accessor(model, -1, kComponentFloat, n, TINYGLTF_TYPE_VEC3);
        attrs["NORMAL"] = tinygltf::Value(s.normal_id);
      }
      if (s.texcoord_id >= 0) {
        prim.attributes["TEXCOORD_0"] = add_accessor(model, -1, kComponentFloat, n, TINYGLTF_TYPE_VEC2);
        attrs["TEXCOORD_0"] = tinygltf::Value(s.texcoord_id);
      }
      prim.indices = add_accessor(model, -1, index_type, d.indices.size(), TINYGLTF_TYPE_SCALAR);
      prim.extensions["KHR_draco_mesh_compression"] = tinygltf::Value(
          tinygltf::Value::Object{{"bufferView", tinygltf::Value(view)}, {"attributes", tinygltf::Value(attrs)}});
    } else {
      const int pv = add_view(model, d.positions.data(), d.positions.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER);
      prim.attributes["POSITION"] = add_accessor(model, pv, kComponentFloat, n, TINYGLTF_TYPE_VEC3, lo, hi);
      if (!d.normals.empty()) {
        const int nv = add_view(model, d.normals.data(), d.normals.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER);
        prim.attributes["NORMAL"] = add_accessor(model, nv, kComponentFloat, n, TINYGLTF_TYPE_VEC3);
      }
      if (!d.texcoords.empty()) {
        const int tv = add_view(model, d.texcoords.data(), d.texcoords.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER);
        prim.attributes["TEXCOORD_0"] = add_accessor(model, tv, kComponentFloat, n, TINYGLTF_TYPE_VEC2);
      }
      int iv;
      if (small) {
        const std::vector<std::uint16_t> idx(d.indices.begin(), d.indices.end());
        iv = add_view(model, idx.data(), idx.size() * 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
      } else {
        iv = add_view(model, d.indices.data(), d.indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
      }
      prim.indices = add_accessor(model, iv, index_type, d.indices.size(), TINYGLTF_TYPE_SCALAR);
    }
    tinygltf::Mesh mesh;
    mesh.name = node.name;
    mesh.primitives.push_back(prim);
    model.meshes.push_back(mesh);
    tinygltf::Node gn;
    gn.name = node.name;
    gn.mesh = int(model.meshes.size() - 1);
    if (node.translation != std::array<double, 3>{})
      gn.translation = {node.translation[0], node.translation[1], node.translation[2]};
    if (!node.extras.is_null()) gn.extras = to_value(node.extras);
    if (node.instances) {
      any_instancing = true;
      const Instancing& in = *node.instances;
      const std::size_t count = in.count();
      const bool consistent = (in.translations.empty() || in.translations.size() == 3 * count) &&
                              (in.rotations.empty() || in.rotations.size() == 4 * count) &&
                              (in.scales.empty() || in.scales.size() == 3 * count);
      if (count == 0 || !consistent)
        throw std::invalid_argument(node.name + ": EXT_mesh_gpu_instancing needs one common, non-zero count (" +
                                    std::to_string(in.translations.size()) + " translation, " +
                                    std::to_string(in.rotations.size()) + " rotation, " +
                                    std::to_string(in.scales.size()) + " scale floats)");
      // Plain accessors in views of their own without a target: instance data is not a vertex attribute.
      tinygltf::Value::Object attrs;
      auto attribute = [&](const char* name, const std::vector<float>& v, int type) {
        if (v.empty()) return;
        const int view = add_view(model, v.data(), v.size() * 4, 0);
        attrs[name] = tinygltf::Value(add_accessor(model, view, kComponentFloat, count, type));
      };
      attribute("TRANSLATION", in.translations, TINYGLTF_TYPE_VEC3);
      attribute("ROTATION", in.rotations, TINYGLTF_TYPE_VEC4);
      attribute("SCALE", in.scales, TINYGLTF_TYPE_VEC3);
      gn.extensions["EXT_mesh_gpu_instancing"] =
          tinygltf::Value(tinygltf::Value::Object{{"attributes", tinygltf::Value(attrs)}});
    }
    model.nodes.push_back(gn);
    scene.nodes.push_back(int(model.nodes.size() - 1));
  }
  if (nodes.empty()) {
    // A valid empty file: no zero-length buffer, and a scene that is an object (tinygltf writes a default one as null).
    model.buffers.clear();
    scene.name = "empty";
  }
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  if (any_draco) {
    model.extensionsUsed.push_back("KHR_draco_mesh_compression");
    model.extensionsRequired.push_back("KHR_draco_mesh_compression");
  }
  // Used, never required: UE's Interchange and Blender 3.x abort on a required extension they lack.
  if (any_instancing) model.extensionsUsed.push_back("EXT_mesh_gpu_instancing");
  if (!model.buffers.empty())
    while (model.buffers[0].data.size() % 4) model.buffers[0].data.push_back(0);

  std::ostringstream stream;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, stream, false, true))
    throw std::runtime_error("tinygltf could not write the GLB");
  return stream.str();
}

namespace {

// glTF-Validator's normalisation of integer components (glTF 2.0, 3.11 and KHR_mesh_quantization).
double component(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      std::uint32_t u;
      std::memcpy(&u, p, 4);
      return normalized ? u / 4294967295.0 : u;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t u;
      std::memcpy(&u, p, 2);
      return normalized ? u / 65535.0 : u;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      std::int16_t i;
      std::memcpy(&i, p, 2);
      return normalized ? std::max(i / 32767.0, -1.0) : i;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? *p / 255.0 : *p;
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const auto i = static_cast<std::int8_t>(*p);
      return normalized ? std::max(i / 127.0, -1.0) : i;
    }
    default:
      return std::nan("");
  }
}

// The bytes of `count` elements of `element` bytes, `stride` apart, at
// `offset` into a buffer view: null (and a defect) when they run past it.
const unsigned char* view_bytes(const tinygltf::Model& model, int view_index, std::uint64_t offset, std::uint64_t count,
                                std::uint64_t element, std::uint64_t stride, std::vector<std::string>& defects,
                                const std::string& what) {
  if (view_index < 0 || view_index >= int(model.bufferViews.size())) {
    defects.push_back(what + ": buffer view " + std::to_string(view_index) + " does not exist");
    return nullptr;
  }
  const auto& view = model.bufferViews[std::size_t(view_index)];
  if (view.buffer < 0 || view.buffer >= int(model.buffers.size())) {
    defects.push_back(what + ": buffer view " + std::to_string(view_index) + " names a missing buffer");
    return nullptr;
  }
  const auto& buffer = model.buffers[std::size_t(view.buffer)].data;
  const std::uint64_t view_end = std::uint64_t(view.byteOffset) + view.byteLength;
  const std::uint64_t need = count == 0 ? 0 : offset + stride * (count - 1) + element;
  if (count > (std::uint64_t(1) << 31) || view_end > buffer.size() || need > view.byteLength) {
    defects.push_back(what + " (" + std::to_string(count) + " elements) runs past its buffer view or buffer");
    return nullptr;
  }
  return buffer.data() + view.byteOffset + offset;
}

// An accessor's values (sparse substitution applied), every offset checked
// against its buffer; a defect (and no values) for anything out of range.
// `components` 0 takes what the accessor says.
std::vector<double> read_accessor(const tinygltf::Model& model, int index, int components,
                                  std::vector<std::string>& defects, const std::string& what) {
  if (index < 0 || index >= int(model.accessors.size())) {
    defects.push_back(what + ": accessor " + std::to_string(index) + " does not exist");
    return {};
  }
  const auto& a = model.accessors[std::size_t(index)];
  const int csize = tinygltf::GetComponentSizeInBytes(std::uint32_t(a.componentType));
  const int ncomp = tinygltf::GetNumComponentsInType(std::uint32_t(a.type));
  if (csize <= 0 || ncomp <= 0 || (components != 0 && ncomp != components)) {
    defects.push_back(what + ": accessor " + std::to_string(index) + " has type " + std::to_string(a.type) + "/" +
                      std::to_string(a.componentType) +
                      (components ? ", expected " + std::to_string(components) + " components" : ""));
    return {};
  }
  components = ncomp;
  const std::string label = what + ": accessor " + std::to_string(index);
  // A count no real file has would only exhaust memory; with a buffer view the bytes bound it too.
  if (a.count > (std::size_t(1) << (a.bufferView < 0 ? 24 : 28))) {
    defects.push_back(label + " claims " + std::to_string(a.count) + " elements");
    return {};
  }
  const std::uint64_t element = std::uint64_t(csize) * std::uint64_t(components);
  std::vector<double> out;
  if (a.bufferView < 0) {
    out.assign(a.count * std::size_t(components), 0.0);  // all zeros, per the spec (sparse values may follow)
  } else {
    const std::uint64_t stride =
        a.bufferView < int(model.bufferViews.size()) && model.bufferViews[std::size_t(a.bufferView)].byteStride
            ? model.bufferViews[std::size_t(a.bufferView)].byteStride
            : element;
    const unsigned char* p = view_bytes(model, a.bufferView, a.byteOffset, a.count, element, stride, defects, label);
    if (!p) return {};
    out.reserve(a.count * std::size_t(components));
    for (std::size_t e = 0; e < a.count; ++e)
      for (int c = 0; c < components; ++c)
        out.push_back(component(p + e * stride + std::size_t(c) * std::size_t(csize), a.componentType, a.normalized));
  }
  if (a.sparse.isSparse) {
    const auto& sp = a.sparse;
    const int isize = tinygltf::GetComponentSizeInBytes(std::uint32_t(sp.indices.componentType));
    if (sp.count <= 0 || std::size_t(sp.count) > a.count || isize <= 0 ||
        sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
      defects.push_back(label + ": sparse count " + std::to_string(sp.count) + " or index type is invalid");
      return {};
    }
    const unsigned char* idx =
        view_bytes(model, sp.indices.bufferView, std::uint64_t(sp.indices.byteOffset), std::uint64_t(sp.count),
                   std::uint64_t(isize), std::uint64_t(isize), defects, label + " sparse indices");
    const unsigned char* val = view_bytes(model, sp.values.bufferView, std::uint64_t(sp.values.byteOffset),
                                          std::uint64_t(sp.count), element, element, defects, label + " sparse values");
    if (!idx || !val) return {};
    for (int k = 0; k < sp.count; ++k) {
      const double target = component(idx + std::size_t(k) * std::size_t(isize), sp.indices.componentType, false);
      if (!(target >= 0 && target < double(a.count))) {
        defects.push_back(label + ": sparse index " + std::to_string(std::uint64_t(target)) + " is past the " +
                          std::to_string(a.count) + " elements");
        return {};
      }
      for (int c = 0; c < components; ++c)
        out[std::size_t(target) * std::size_t(components) + std::size_t(c)] = component(
            val + std::size_t(k) * element + std::size_t(c) * std::size_t(csize), a.componentType, a.normalized);
    }
  }
  return out;
}

// An attribute's accessor with what it says of its components.
ReadAttribute read_attribute(const tinygltf::Model& model, int accessor, std::vector<std::string>& defects,
                             const std::string& what) {
  ReadAttribute a;
  a.values = read_accessor(model, accessor, 0, defects, what);
  if (accessor >= 0 && accessor < int(model.accessors.size())) {
    const auto& acc = model.accessors[std::size_t(accessor)];
    a.components = tinygltf::GetNumComponentsInType(std::uint32_t(acc.type)), a.component_type = acc.componentType,
    a.normalized = acc.normalized;
  }
  return a;
}

// A declared min or max as the data reads: glTF states them before normalisation.
double normalised(double v, int type, bool normalized) {
  if (!normalized) return v;
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return v / 4294967295.0;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return v / 65535.0;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
      return std::max(v / 32767.0, -1.0);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return v / 255.0;
    case TINYGLTF_COMPONENT_TYPE_BYTE:
      return std::max(v / 127.0, -1.0);
    default:
      return v;
  }
}

using Matrix = std::array<double, 16>;  // column-major, as glTF writes it

Matrix multiply(const Matrix& a, const Matrix& b) {
  Matrix m{};
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) m[std::size_t(c * 4 + r)] += a[std::size_t(k * 4 + r)] * b[std::size_t(c * 4 + k)];
  return m;
}

Matrix local_matrix(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    Matrix m;
    std::copy(n.matrix.begin(), n.matrix.end(), m.begin());
    return m;
  }
  const double tx = n.translation.size() == 3 ? n.translation[0] : 0,
               ty = n.translation.size() == 3 ? n.translation[1] : 0,
               tz = n.translation.size() == 3 ? n.translation[2] : 0;
  double qx = 0, qy = 0, qz = 0, qw = 1;
  if (n.rotation.size() == 4) qx = n.rotation[0], qy = n.rotation[1], qz = n.rotation[2], qw = n.rotation[3];
  const double sx = n.scale.size() == 3 ? n.scale[0] : 1, sy = n.scale.size() == 3 ? n.scale[1] : 1,
               sz = n.scale.size() == 3 ? n.scale[2] : 1;
  const Matrix r{1 - 2 * (qy * qy + qz * qz),
                 2 * (qx * qy + qz * qw),
                 2 * (qx * qz - qy * qw),
                 0,
                 2 * (qx * qy - qz * qw),
                 1 - 2 * (qx * qx + qz * qz),
                 2 * (qy * qz + qx * qw),
                 0,
                 2 * (qx * qz + qy * qw),
                 2 * (qy * qz - qx * qw),
                 1 - 2 * (qx * qx + qy * qy),
                 0,
                 0,
                 0,
                 0,
                 1};
  Matrix m = r;
  for (int k = 0; k < 3; ++k) m[std::size_t(k)] *= sx, m[std::size_t(4 + k)] *= sy, m[std::size_t(8 + k)] *= sz;
  m[12] = tx, m[13] = ty, m[14] = tz;
  return m;
}

// Decodes a primitive's Draco stream with Draco itself; every id and size is
// checked. Attributes the extension does not list are read from accessors.
void read_draco(const tinygltf::Model& model, const tinygltf::Primitive& prim, const tinygltf::Value& ext,
                MeshPrimitive& out, const std::string& what) {
  const auto& view_value = ext.Get("bufferView");
  const auto& attributes = ext.Get("attributes");
  if (!view_value.IsInt() || !attributes.IsObject()) {
    out.defects.push_back(what + ": KHR_draco_mesh_compression without bufferView and attributes");
    return;
  }
  const int view_index = view_value.Get<int>();
  if (view_index < 0 || view_index >= int(model.bufferViews.size())) {
    out.defects.push_back(what + ": Draco buffer view " + std::to_string(view_index) + " does not exist");
    return;
  }
  const auto& view = model.bufferViews[std::size_t(view_index)];
  if (view.buffer < 0 || view.buffer >= int(model.buffers.size()) ||
      std::uint64_t(view.byteOffset) + view.byteLength > model.buffers[std::size_t(view.buffer)].data.size()) {
    out.defects.push_back(what + ": Draco buffer view " + std::to_string(view_index) + " runs past its buffer");
    return;
  }
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(model.buffers[std::size_t(view.buffer)].data.data() + view.byteOffset),
              view.byteLength);
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) {
    out.defects.push_back(what + ": the Draco stream does not decode (" + decoded.status().error_msg_string() + ")");
    return;
  }
  const draco::Mesh& m = *decoded.value();
  for (const auto& [name, accessor] : prim.attributes) {
    ReadAttribute r;
    if (attributes.Has(name)) {
      const auto& id = attributes.Get(name);
      const draco::PointAttribute* a = id.IsInt() ? m.GetAttributeByUniqueId(std::uint32_t(id.Get<int>())) : nullptr;
      const int expected =
          accessor >= 0 && accessor < int(model.accessors.size())
              ? tinygltf::GetNumComponentsInType(std::uint32_t(model.accessors[std::size_t(accessor)].type))
              : -1;
      if (!a || a->num_components() != expected || expected <= 0) {
        out.defects.push_back(what + ": " + name + " is not in the Draco stream as " + std::to_string(expected) +
                              " components");
        continue;
      }
      const auto v = point_values(m, a, expected);
      r.values.assign(v.begin(), v.end());
      r.components = expected;
      r.component_type = model.accessors[std::size_t(accessor)].componentType;
      if (model.accessors[std::size_t(accessor)].count != std::size_t(m.num_points()))
        out.defects.push_back(what + ": " + name + " count " +
                              std::to_string(model.accessors[std::size_t(accessor)].count) +
                              " differs from the Draco stream's " + std::to_string(m.num_points()) + " points");
    } else {
      r = read_attribute(model, accessor, out.defects, what + " " + name);
    }
    out.attributes[name] = std::move(r);
  }
  out.data.indices = face_indices(m);
}

std::vector<float> to_floats(const std::vector<double>& v) { return {v.begin(), v.end()}; }

// tinygltf (2.7) insists that an indices accessor has a buffer view, which a
// Draco primitive's has not; with its own Draco support it fills one in, but
// that code indexes buffer views and buffers unchecked. So the JSON is read
// here first: Draco primitives lose their "indices" (the stream has them) and
// tinygltf parses the rest; the streams are decoded below with Draco itself.
// glTF JSON nests about 8 levels; extras may hold more, not without bound.
constexpr std::size_t kMaxGltfJsonDepth = 128;

std::string without_draco_indices(std::string_view bytes, const std::string& name,
                                  std::map<std::pair<int, int>, int>& draco_indices) {
  const bool binary = bytes.size() >= 4 && bytes.substr(0, 4) == "glTF";
  auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  std::string_view json_text = bytes, rest;
  if (binary) {
    if (bytes.size() < 20 || u32(4) != 2)
      throw InputError(name + ": not a glTF 2.0 GLB (header too short or version not 2)");
    if (u32(8) > bytes.size())
      throw InputError(name + ": truncated GLB: the header says " + std::to_string(u32(8)) + " bytes, the file has " +
                       std::to_string(bytes.size()));
    const std::uint32_t json_length = u32(12);
    if (u32(16) != 0x4E4F534Au || 20 + std::uint64_t(json_length) > bytes.size())
      throw InputError(name + ": GLB without a complete JSON chunk");
    json_text = bytes.substr(20, json_length);
    rest = bytes.substr(20 + json_length, u32(8) - 20 - json_length);
  }
  const auto first = json_text.find_first_not_of(" \t\r\n");
  if (!binary && (first == std::string_view::npos || json_text[first] != '{'))
    throw InputError(name + ": not a glTF file (neither a GLB header nor a JSON object)");
  // Read here before tinygltf reads it again: bounded in depth (its reader of extras recurses, as do dump and
  // copy), a key once per object (glTF 2.0, 3.2: keys are unique), numbers within double range.
  nlohmann::json j;
  try {
    j = parse_json_input(json_text, kMaxGltfJsonDepth);
  } catch (const JsonInputError& e) {
    throw InputError(printable(name + ": the glTF JSON " + (e.syntax ? "does not parse" : "is refused") + " at " +
                               std::to_string(e.line) + ":" + std::to_string(e.column) +
                               (e.pointer.empty() ? "" : " (" + e.pointer + ")") + ": " + e.what()));
  }
  bool patched = false;
  // EXT_meshopt_compression's fallback buffers hold no bytes (tinygltf would
  // refuse them): three zero bytes stand in until the views are decoded.
  if (j.contains("buffers") && j["buffers"].is_array())
    for (auto& b : j["buffers"])
      if (b.is_object() && b.contains("extensions") && b["extensions"].is_object() &&
          b["extensions"].contains("EXT_meshopt_compression")) {
        b["byteLength"] = 3, b["uri"] = "data:application/octet-stream;base64,AAAA";
        patched = true;
      }
  if (j.contains("meshes") && j["meshes"].is_array())
    for (std::size_t m = 0; m < j["meshes"].size(); ++m) {
      auto& mesh = j["meshes"][m];
      if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
      for (std::size_t k = 0; k < mesh["primitives"].size(); ++k) {
        auto& prim = mesh["primitives"][k];
        if (!prim.is_object() || !prim.contains("extensions") || !prim["extensions"].is_object() ||
            !prim["extensions"].contains("KHR_draco_mesh_compression"))
          continue;
        if (prim.contains("indices") && prim["indices"].is_number_integer())  // -1 (none) outside int, never truncated
          draco_indices[{int(m), int(k)}] =
              prim["indices"].is_number_unsigned() && prim["indices"].get<std::uint64_t>() <= INT32_MAX
                  ? int(prim["indices"].get<std::uint64_t>())
                  : -1;
        patched = prim.erase("indices") > 0 || patched;
      }
    }
  if (!patched) return std::string(bytes);
  std::string text = j.dump();
  if (!binary) return text;
  while (text.size() % 4) text += ' ';
  std::string glb(20, '\0');
  auto put = [&](std::size_t at, std::uint32_t v) { std::memcpy(glb.data() + at, &v, 4); };
  glb.replace(0, 4, "glTF");
  put(4, 2);
  put(8, std::uint32_t(20 + text.size() + rest.size()));
  put(12, std::uint32_t(text.size()));
  put(16, 0x4E4F534Au);
  return glb + text + std::string(rest);
}

// A node's EXT_mesh_gpu_instancing with every accessor checked: a defect, and
// no instances, for anything malformed.
std::optional<Instancing> read_instancing(const tinygltf::Model& model, const tinygltf::Node& node,
                                          std::vector<std::string>& defects, const std::string& what) {
  const auto ext = node.extensions.find("EXT_mesh_gpu_instancing");
  if (ext == node.extensions.end()) return std::nullopt;
  if (!ext->second.IsObject() || !ext->second.Get("attributes").IsObject()) {
    defects.push_back(what + ": EXT_mesh_gpu_instancing without an attributes object");
    return std::nullopt;
  }
  const auto& attributes = ext->second.Get("attributes");
  Instancing in;
  std::optional<std::size_t> count;
  bool ok = true;
  auto read = [&](const char* name, int components, std::vector<float>& to) {
    if (!attributes.Has(name)) return;
    const auto& id = attributes.Get(name);
    const std::string label = what + " instance " + name;
    if (!id.IsInt()) {
      defects.push_back(label + ": not an accessor index");
      ok = false;
      return;
    }
    const std::size_t before = defects.size();
    const auto v = read_accessor(model, id.Get<int>(), components, defects, label);
    if (defects.size() != before) {
      ok = false;
      return;
    }
    const std::size_t n = v.size() / std::size_t(components);
    if (count && *count != n) {
      defects.push_back(label + ": " + std::to_string(n) + " instances where another attribute has " +
                        std::to_string(*count));
      ok = false;
      return;
    }
    count = n;
    to = to_floats(v);
  };
  read("TRANSLATION", 3, in.translations);
  read("ROTATION", 4, in.rotations);
  read("SCALE", 3, in.scales);
  if (!ok) return std::nullopt;
  if (!count || *count == 0) {
    defects.push_back(what + ": EXT_mesh_gpu_instancing without instances");
    return std::nullopt;
  }
  for (std::size_t k = 0; k < in.rotations.size() / 4; ++k) {
    const float* q = in.rotations.data() + 4 * k;
    const double len = std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2] + double(q[3]) * q[3]);
    if (!(std::fabs(len - 1.0) <= 1e-3)) {
      defects.push_back(what + ": instance " + std::to_string(k) + "'s rotation is not a unit quaternion (length " +
                        std::to_string(len) + ")");
      return std::nullopt;
    }
  }
  return in;
}

}  // namespace

std::array<double, 16> instance_matrix(const Instancing& in, std::size_t k) {
  tinygltf::Node n;
  if (in.translations.size() >= 3 * (k + 1))
    n.translation.assign(in.translations.begin() + 3 * k, in.translations.begin() + 3 * k + 3);
  if (in.rotations.size() >= 4 * (k + 1))
    n.rotation.assign(in.rotations.begin() + 4 * k, in.rotations.begin() + 4 * k + 4);
  if (in.scales.size() >= 3 * (k + 1)) n.scale.assign(in.scales.begin() + 3 * k, in.scales.begin() + 3 * k + 3);
  return local_matrix(n);
}

namespace {

std::uint32_t big_endian(const unsigned char* p) {
  return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}
std::uint32_t little_endian(const unsigned char* p) {
  return std::uint32_t(p[3]) << 24 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[1]) << 8 | p[0];
}

// The format and size an image's header states (PNG, JPEG, WebP, KTX2); QA of
// geometry does not need the pixels.
void sniff_image(const unsigned char* p, std::size_t n, ReadImage& r) {
  r.bytes = n;
  if (n >= 24 && std::memcmp(p, "\x89PNG\r\n\x1a\n", 8) == 0 && std::memcmp(p + 12, "IHDR", 4) == 0) {
    r.width = int(big_endian(p + 16)), r.height = int(big_endian(p + 20));
    if (r.mime.empty()) r.mime = "image/png";
    return;
  }
  if (n >= 4 && p[0] == 0xFF && p[1] == 0xD8) {
    for (std::size_t k = 2; k + 9 < n;) {
      if (p[k] != 0xFF) break;
      const unsigned marker = p[k + 1];
      if (marker == 0xFF) {
        ++k;
        continue;
      }
      const std::size_t length = std::size_t(p[k + 2]) << 8 | p[k + 3];
      if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
        r.height = int(std::size_t(p[k + 5]) << 8 | p[k + 6]), r.width = int(std::size_t(p[k + 7]) << 8 | p[k + 8]);
        if (r.mime.empty()) r.mime = "image/jpeg";
        return;
      }
      k += 2 + length;
    }
    r.defect = "a JPEG without a frame header";
    return;
  }
  if (n >= 30 && std::memcmp(p, "RIFF", 4) == 0 && std::memcmp(p + 8, "WEBP", 4) == 0) {
    if (std::memcmp(p + 12, "VP8X", 4) == 0)
      r.width = int(1 + (p[24] | p[25] << 8 | p[26] << 16)), r.height = int(1 + (p[27] | p[28] << 8 | p[29] << 16));
    else if (std::memcmp(p + 12, "VP8L", 4) == 0)
      r.width = int(1 + ((p[21] | p[22] << 8) & 0x3FFF)),
      r.height = int(1 + ((p[22] >> 6 | p[23] << 2 | p[24] << 10) & 0x3FFF));
    else if (std::memcmp(p + 12, "VP8 ", 4) == 0)
      r.width = int((p[26] | p[27] << 8) & 0x3FFF), r.height = int((p[28] | p[29] << 8) & 0x3FFF);
    if (r.mime.empty()) r.mime = "image/webp";
    return;
  }
  if (n >= 28 && std::memcmp(p, "\xABKTX 20\xBB\r\n\x1A\n", 12) == 0) {
    r.width = int(little_endian(p + 20)), r.height = int(little_endian(p + 24));
    if (r.mime.empty()) r.mime = "image/ktx2";
    return;
  }
  r.defect = n == 0 ? "empty" : "not a PNG, JPEG, WebP or KTX2 image";
}

bool note_image(tinygltf::Image*, const int index, std::string*, std::string*, int, int, const unsigned char* bytes,
                int size, void* user) {
  auto& images = *static_cast<std::vector<ReadImage>*>(user);
  if (index < 0) return true;
  if (std::size_t(index) >= images.size()) images.resize(std::size_t(index) + 1);
  sniff_image(bytes, std::size_t(std::max(size, 0)), images[std::size_t(index)]);
  return true;  // a bad image is the QA's finding, not a reason to drop the file
}

std::string percent_decoded(const std::string& uri) {
  std::string out;
  for (std::size_t k = 0; k < uri.size(); ++k)
    if (uri[k] == '%' && k + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[k + 1])) &&
        std::isxdigit(static_cast<unsigned char>(uri[k + 2])))
      out += char(std::stoi(uri.substr(k + 1, 2), nullptr, 16)), k += 2;
    else
      out += uri[k];
  return out;
}

// glTF 3.7.2.1: strips and fans as the triangles they draw.
std::vector<std::uint32_t> triangulated(const std::vector<std::uint32_t>& v, int mode) {
  std::vector<std::uint32_t> t;
  for (std::size_t i = 0; i + 2 < v.size(); ++i) {
    if (mode == TINYGLTF_MODE_TRIANGLE_STRIP)
      t.insert(t.end(), {v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]});
    else
      t.insert(t.end(), {v[i + 1], v[i + 2], v[0]});
  }
  return t;
}

MeshPrimitive read_primitive(const tinygltf::Model& model, int mesh_index, std::size_t k,
                             const std::map<std::pair<int, int>, int>& draco_indices, const std::string& file) {
  const auto& mesh = model.meshes[std::size_t(mesh_index)];
  const auto& prim = mesh.primitives[k];
  MeshPrimitive r;
  r.mesh = mesh_index, r.index = int(k);
  r.name = mesh.name.empty() ? "mesh " + std::to_string(mesh_index) : mesh.name;
  if (mesh.primitives.size() > 1) r.name += " primitive " + std::to_string(k);
  r.mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
  const std::string what = file + ": " + r.name;
  if (r.mode > TINYGLTF_MODE_TRIANGLE_FAN)
    r.defects.push_back(what + ": mode " + std::to_string(r.mode) + " is not a glTF primitive mode");
  const auto position = prim.attributes.find("POSITION");
  if (position == prim.attributes.end()) {
    r.defects.push_back(what + ": no POSITION attribute");
    return r;
  }
  const tinygltf::Accessor* pa = position->second >= 0 && position->second < int(model.accessors.size())
                                     ? &model.accessors[std::size_t(position->second)]
                                     : nullptr;
  if (pa && pa->minValues.size() == 3 && pa->maxValues.size() == 3) {
    std::array<double, 3> lo, hi;
    for (std::size_t c = 0; c < 3; ++c)
      lo[c] = normalised(pa->minValues[c], pa->componentType, pa->normalized),
      hi[c] = normalised(pa->maxValues[c], pa->componentType, pa->normalized);
    r.declared_min = lo, r.declared_max = hi;
  }
  const auto draco = prim.extensions.find("KHR_draco_mesh_compression");
  if (draco != prim.extensions.end()) {
    r.draco = true;
    read_draco(model, prim, draco->second, r, what);
    const auto idx = draco_indices.find({mesh_index, int(k)});
    if (idx != draco_indices.end() && idx->second >= 0 && idx->second < int(model.accessors.size()) &&
        model.accessors[std::size_t(idx->second)].count != r.data.indices.size())
      r.defects.push_back(what + ": indices count " + std::to_string(model.accessors[std::size_t(idx->second)].count) +
                          " differs from the Draco stream's " + std::to_string(r.data.indices.size()));
  } else {
    for (const auto& [name, accessor] : prim.attributes)
      r.attributes[name] = read_attribute(model, accessor, r.defects, what + " " + name);
    if (prim.indices >= 0) {
      const auto idx = read_accessor(model, prim.indices, 1, r.defects, what + " indices");
      r.data.indices.reserve(idx.size());
      for (double v : idx) r.data.indices.push_back(v >= 0 && v < 4294967296.0 ? std::uint32_t(v) : std::uint32_t(-1));
    }
  }
  // The three attributes every caller wants, as floats; the rest stay in `attributes`.
  auto take = [&](const char* name, int components, std::vector<float>& to) {
    const auto it = r.attributes.find(name);
    if (it == r.attributes.end()) return;
    if (it->second.components != components) {
      if (it->second.components > 0)
        r.defects.push_back(what + " " + name + ": " + std::to_string(it->second.components) +
                            " components, expected " + std::to_string(components));
    } else {
      to = to_floats(it->second.values);
    }
    if (std::string_view(name) == "POSITION") r.attributes.erase(it);
  };
  take("POSITION", 3, r.data.positions);
  take("NORMAL", 3, r.data.normals);
  take("TEXCOORD_0", 2, r.data.texcoords);
  for (const auto& [name, a] : r.attributes)
    if (a.count() != r.data.vertex_count() && a.components > 0)
      r.defects.push_back(what + " " + name + ": " + std::to_string(a.count()) + " values for " +
                          std::to_string(r.data.vertex_count()) + " vertices");
  if (prim.indices < 0 && !r.draco)
    for (std::size_t v = 0; v < r.data.vertex_count(); ++v) r.data.indices.push_back(std::uint32_t(v));
  r.stored_indices = r.data.indices.size();
  if (r.mode == TINYGLTF_MODE_TRIANGLE_STRIP || r.mode == TINYGLTF_MODE_TRIANGLE_FAN)
    r.data.indices = triangulated(r.data.indices, r.mode);
  else if (r.mode == TINYGLTF_MODE_TRIANGLES && r.data.indices.size() % 3)
    r.defects.push_back(what + ": " + std::to_string(r.data.indices.size()) + " indices, not a multiple of 3");
  for (std::size_t t = 0; t < prim.targets.size(); ++t) {
    std::map<std::string, ReadAttribute> target;
    for (const auto& [name, accessor] : prim.targets[t])
      target[name] = read_attribute(model, accessor, r.defects, what + " target " + std::to_string(t) + " " + name);
    r.targets.push_back(std::move(target));
  }
  return r;
}

// EXT_meshopt_compression: each compressed view decoded by meshoptimizer into
// a buffer of its own, which the view then names; what does not decode is a
// defect, and the view is left on its empty fallback.
void decode_meshopt(tinygltf::Model& model, std::vector<std::string>& defects) {
  for (std::size_t v = 0; v < model.bufferViews.size(); ++v) {
    auto& view = model.bufferViews[v];
    const auto ext = view.extensions.find("EXT_meshopt_compression");
    if (ext == view.extensions.end()) continue;
    const auto& e = ext->second;
    const std::string what = "buffer view " + std::to_string(v) + " (EXT_meshopt_compression)";
    auto integer = [&](const char* key, double fallback) {
      return e.Has(key) && e.Get(key).IsNumber() ? e.Get(key).GetNumberAsDouble() : e.Has(key) ? -1.0 : fallback;
    };
    const double buffer = integer("buffer", -1), offset = integer("byteOffset", 0), length = integer("byteLength", -1),
                 stride = integer("byteStride", -1), count = integer("count", -1);
    const std::string mode = e.Has("mode") && e.Get("mode").IsString() ? e.Get("mode").Get<std::string>() : "";
    const std::string filter =
        e.Has("filter") && e.Get("filter").IsString() ? e.Get("filter").Get<std::string>() : "NONE";
    if (!(buffer >= 0 && buffer < double(model.buffers.size()) && offset >= 0 && length >= 0 && stride > 0 &&
          stride <= 256 && count >= 0 && count <= double(1 << 28))) {
      defects.push_back(what + ": buffer, byteOffset, byteLength, byteStride or count missing or out of range");
      continue;
    }
    const auto& source = model.buffers[std::size_t(buffer)].data;
    if (offset + length > double(source.size())) {
      defects.push_back(what + ": its " + std::to_string(std::uint64_t(length)) + " bytes run past buffer " +
                        std::to_string(std::uint64_t(buffer)));
      continue;
    }
    const auto n = std::size_t(count), size = std::size_t(stride);
    std::vector<unsigned char> out(n * size);
    const unsigned char* in = source.data() + std::size_t(offset);
    int rc = -1;
    if (mode == "ATTRIBUTES" && size % 4 == 0)
      rc = meshopt_decodeVertexBuffer(out.data(), n, size, in, std::size_t(length));
    else if (mode == "TRIANGLES" && (size == 2 || size == 4) && n % 3 == 0)
      rc = meshopt_decodeIndexBuffer(out.data(), n, size, in, std::size_t(length));
    else if (mode == "INDICES" && (size == 2 || size == 4))
      rc = meshopt_decodeIndexSequence(out.data(), n, size, in, std::size_t(length));
    else {
      defects.push_back(what + ": mode \"" + mode + "\" with byteStride " + std::to_string(size) +
                        " is not one the extension defines");
      continue;
    }
    if (rc != 0) {
      defects.push_back(what + ": the meshopt stream does not decode (" + std::to_string(rc) + ")");
      continue;
    }
    if (filter == "OCTAHEDRAL" && (size == 4 || size == 8))
      meshopt_decodeFilterOct(out.data(), n, size);
    else if (filter == "QUATERNION" && size == 8)
      meshopt_decodeFilterQuat(out.data(), n, size);
    else if (filter == "EXPONENTIAL" && size % 4 == 0)
      meshopt_decodeFilterExp(out.data(), n, size);
    else if (filter != "NONE") {
      defects.push_back(what + ": filter \"" + filter + "\" with byteStride " + std::to_string(size) +
                        " is not one the extension defines");
      continue;
    }
    tinygltf::Buffer decoded;
    decoded.data = std::move(out);
    view.buffer = int(model.buffers.size()), view.byteOffset = 0, view.byteLength = n * size;
    model.buffers.push_back(std::move(decoded));
  }
}

}  // namespace

GltfAsset read_gltf_asset(std::string_view bytes, const std::string& name, const std::string& base_dir) {
  std::map<std::pair<int, int>, int> draco_indices;
  const std::string patched = without_draco_indices(bytes, name, draco_indices);
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  GltfAsset asset;
  std::vector<ReadImage> images;  // filled by index as tinygltf meets them
  loader.SetImageLoader(note_image, &images);
  std::string err, warn;
  const bool binary = patched.size() >= 4 && patched.substr(0, 4) == "glTF";
  const bool ok =
      binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(patched.data()),
                                           unsigned(patched.size()), base_dir)
             : loader.LoadASCIIFromString(&model, &err, &warn, patched.data(), unsigned(patched.size()), base_dir);
  if (!ok) {
    std::string why = err.empty() ? warn : err;
    while (!why.empty() && std::isspace(static_cast<unsigned char>(why.back()))) why.pop_back();
    throw InputError(printable(name + ": not a readable glTF file: " + why));
  }

  decode_meshopt(model, asset.decoding_defects);
  images.resize(model.images.size());
  for (std::size_t k = 0; k < model.images.size(); ++k) {
    const auto& im = model.images[k];
    auto& r = images[k];
    r.name = !im.name.empty()                                   ? im.name
             : !im.uri.empty() && im.uri.rfind("data:", 0) != 0 ? im.uri
                                                                : "image " + std::to_string(k);
    if (r.mime.empty()) r.mime = im.mimeType;
    if (r.bytes || !r.defect.empty()) continue;  // seen by note_image
    if (!im.uri.empty() && im.uri.rfind("data:", 0) != 0) {
      const std::string path = (std::filesystem::path(base_dir) / percent_decoded(im.uri)).string();
      std::ifstream in(path, std::ios::binary);
      if (!in) {
        r.defect = "the external file '" + im.uri + "' cannot be read";
        continue;
      }
      const std::string data((std::istreambuf_iterator<char>(in)), {});
      sniff_image(reinterpret_cast<const unsigned char*>(data.data()), data.size(), r);
    } else {
      r.defect = "no image data (buffer view " + std::to_string(im.bufferView) + ")";
    }
  }
  asset.images = std::move(images);

  // Every scene, the default first; a node is read in the first scene that reaches it.
  asset.scenes = model.scenes.size();
  asset.default_scene =
      model.defaultScene >= 0 && model.defaultScene < int(model.scenes.size()) ? model.defaultScene : 0;
  asset.uses.resize(model.meshes.size());
  std::vector<int> scene_order;
  if (!model.scenes.empty()) scene_order.push_back(asset.default_scene);
  for (int s = 0; s < int(model.scenes.size()); ++s)
    if (s != asset.default_scene) scene_order.push_back(s);
  std::vector<char> seen(model.nodes.size(), 0);
  const Matrix identity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  auto node_name = [&](int k) {
    return model.nodes[std::size_t(k)].name.empty() ? "node " + std::to_string(k) : model.nodes[std::size_t(k)].name;
  };
  // A node's path names its root and at most kPathTail nodes above it, so that a hierarchy thousands of
  // levels deep costs linear time and memory in paths, as a wide one does.
  constexpr int kPathTail = 15;
  std::vector<int> walked_parent(model.nodes.size(), -1), walked_root(model.nodes.size(), -1),
      walked_depth(model.nodes.size(), 0);
  auto path_of = [&](int k) {
    std::vector<int> chain;
    for (int up = k; up >= 0 && chain.size() < std::size_t(kPathTail); up = walked_parent[std::size_t(up)])
      chain.push_back(up);
    const int root = walked_root[std::size_t(k)];
    std::string path;
    if (chain.back() != root)
      path = node_name(root) + (walked_depth[std::size_t(k)] - int(chain.size()) == 0 ? "" : "/...");
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) path += (path.empty() ? "" : "/") + node_name(*it);
    return path;
  };
  auto walk = [&](int scene, const std::vector<int>& roots) {
    struct Todo {
      int node, parent;
      Matrix to_parent;
    };
    std::vector<Todo> todo;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) todo.push_back({*it, -1, identity});
    while (!todo.empty()) {
      const Todo t = todo.back();
      todo.pop_back();
      const int index = t.node;
      if (index < 0 || index >= int(model.nodes.size()) || seen[std::size_t(index)]) continue;
      seen[std::size_t(index)] = 1;
      walked_parent[std::size_t(index)] = t.parent;
      walked_root[std::size_t(index)] = t.parent >= 0 ? walked_root[std::size_t(t.parent)] : index;
      walked_depth[std::size_t(index)] = t.parent >= 0 ? walked_depth[std::size_t(t.parent)] + 1 : 0;
      const auto& node = model.nodes[std::size_t(index)];
      const Matrix world = multiply(t.to_parent, local_matrix(node));
      const std::string path = path_of(index);
      for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) {
        if (*c < 0 || *c >= int(model.nodes.size()))
          asset.broken_references.push_back(path + ": child " + std::to_string(*c) + " does not exist");
        todo.push_back({*c, index, world});
      }
      if (node.mesh >= int(model.meshes.size()))
        asset.broken_references.push_back(path + ": mesh " + std::to_string(node.mesh) + " does not exist");
      if (node.mesh < 0 || node.mesh >= int(model.meshes.size())) continue;
      MeshUse use;
      use.node = index, use.path = path, use.scene = scene, use.to_world = world, use.extras = from_value(node.extras);
      use.instances = read_instancing(model, node, use.defects, name + ": " + path);
      if (node.skin >= 0) {
        if (node.skin < int(model.skins.size()))
          use.skin_joints = int(model.skins[std::size_t(node.skin)].joints.size());
        else
          use.defects.push_back(name + ": " + path + ": skin " + std::to_string(node.skin) + " does not exist");
      }
      if (scene == asset.default_scene)
        asset.default_order.push_back({node.mesh, asset.uses[std::size_t(node.mesh)].size()});
      asset.uses[std::size_t(node.mesh)].push_back(std::move(use));
    }
  };
  // glTF 3.5.3: a node has at most one parent, and the hierarchy has no loops.
  {
    std::vector<int> parent(model.nodes.size(), -1), parents(model.nodes.size(), 0);
    for (int k = 0; k < int(model.nodes.size()); ++k)
      for (int c : model.nodes[std::size_t(k)].children)
        if (c >= 0 && c < int(model.nodes.size())) parent[std::size_t(c)] = k, ++parents[std::size_t(c)];
    // The nodes on a loop of parent links, each link followed once: 1 while on the chain being followed, 2 after.
    std::vector<char> state(model.nodes.size(), 0), on_loop(model.nodes.size(), 0);
    std::vector<int> chain;
    for (int k = 0; k < int(model.nodes.size()); ++k) {
      chain.clear();
      int up = k;
      for (; up >= 0 && !state[std::size_t(up)]; up = parent[std::size_t(up)])
        state[std::size_t(up)] = 1, chain.push_back(up);
      if (up >= 0 && state[std::size_t(up)] == 1)
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
          on_loop[std::size_t(*it)] = 1;
          if (*it == up) break;
        }
      for (int c : chain) state[std::size_t(c)] = 2;
    }
    for (int k = 0; k < int(model.nodes.size()); ++k) {
      if (parents[std::size_t(k)] > 1)
        asset.broken_references.push_back(node_name(k) + ": the child of " + std::to_string(parents[std::size_t(k)]) +
                                          " nodes");
      if (on_loop[std::size_t(k)])
        asset.broken_references.push_back(node_name(k) + ": its own ancestor (a loop of children)");
    }
  }
  for (int s : scene_order) walk(s, model.scenes[std::size_t(s)].nodes);
  if (model.scenes.empty()) {
    // No scene: the nodes no other node holds are the roots.
    std::vector<char> child(model.nodes.size(), 0);
    for (const auto& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && c < int(child.size())) child[std::size_t(c)] = 1;
    std::vector<int> roots;
    for (int k = 0; k < int(model.nodes.size()); ++k)
      if (!child[std::size_t(k)]) roots.push_back(k);
    walk(0, roots);
  }

  for (int m = 0; m < int(model.meshes.size()); ++m)
    for (std::size_t k = 0; k < model.meshes[std::size_t(m)].primitives.size(); ++k)
      asset.primitives.push_back(read_primitive(model, m, k, draco_indices, name));
  return asset;
}

std::vector<ReadPrimitive> read_gltf(std::string_view bytes, const std::string& name, const std::string& base_dir) {
  GltfAsset asset = read_gltf_asset(bytes, name, base_dir);
  std::vector<std::size_t> first(asset.uses.size() + 1, 0);  // the mesh's first primitive
  for (const auto& p : asset.primitives) ++first[std::size_t(p.mesh) + 1];
  for (std::size_t m = 1; m < first.size(); ++m) first[m] += first[m - 1];
  std::vector<ReadPrimitive> out;
  for (const auto& [mesh, u] : asset.default_order) {
    const MeshUse& use = asset.uses[std::size_t(mesh)][u];
    for (std::size_t k = first[std::size_t(mesh)]; k < first[std::size_t(mesh) + 1]; ++k) {
      const MeshPrimitive& p = asset.primitives[k];
      ReadPrimitive r;
      const auto& node_name = use.path.substr(use.path.rfind('/') + 1);
      r.name = node_name.rfind("node ", 0) == 0 && p.name.rfind("mesh ", 0) != 0 ? p.name : node_name;
      if (p.name.find(" primitive ") != std::string::npos && r.name.find(" primitive ") == std::string::npos)
        r.name += " primitive " + std::to_string(p.index);
      r.node = use.node, r.mesh = mesh, r.index = p.index;
      r.to_world = use.to_world;
      r.extras = use.extras;
      r.mode = p.mode;
      r.data = p.data;
      r.declared_min = p.declared_min, r.declared_max = p.declared_max;
      r.draco = p.draco;
      r.instances = use.instances;
      r.defects = use.defects;
      r.defects.insert(r.defects.end(), p.defects.begin(), p.defects.end());
      out.push_back(std::move(r));
    }
  }
  return out;
}

std::vector<ReadPrimitive> read_gltf_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading");
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return read_gltf(bytes, path, dir.empty() ? "." : dir);
}

std::vector<Node> read_glb(std::string_view bytes, const std::string& name) {
  std::vector<Node> nodes;
  for (auto& r : read_gltf(bytes, name, ".")) {
    if (!r.defects.empty()) throw InputError(r.defects.front());
    Node n;
    n.name = r.name;
    n.translation = {r.to_world[12], r.to_world[13], r.to_world[14]};
    n.extras = std::move(r.extras);
    n.mesh = std::move(r.data);
    if (r.draco) n.draco = DracoSettings{};
    n.instances = std::move(r.instances);
    nodes.push_back(std::move(n));
  }
  return nodes;
}

}  // namespace worldsmith::exporters
