// The one translation unit with tinygltf's implementation and Draco's encoder.
#include "exporters/gltf.h"  // first: nlohmann::json with its default visibility

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_ENABLE_DRACO
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_USE_CPP14
#include <tiny_gltf.h>

#include <draco/compression/decode.h>
#include <draco/compression/expert_encode.h>
#include <draco/mesh/mesh.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "mesh/error.h"

namespace worldsmith::exporters {

std::array<double, 3> to_gltf(const std::array<double, 3>& w) { return {w[0], w[2], -w[1]}; }
std::array<double, 3> from_gltf(const std::array<double, 3>& g) { return {g[0], -g[2], g[1]}; }

namespace {

constexpr int kComponentFloat = TINYGLTF_COMPONENT_TYPE_FLOAT;

int add_draco_attribute(draco::Mesh& m, draco::GeometryAttribute::Type type, int components, const std::vector<float>& values) {
  draco::GeometryAttribute a;
  a.Init(type, nullptr, std::uint8_t(components), draco::DT_FLOAT32, false, std::int64_t(sizeof(float)) * components, 0);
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
  const int tex = p.texcoords.empty() ? -1 : add_draco_attribute(m, draco::GeometryAttribute::TEX_COORD, 2, p.texcoords);
  m.SetNumFaces(p.indices.size() / 3);
  for (std::size_t f = 0; f < p.indices.size() / 3; ++f)
    m.SetFace(draco::FaceIndex(std::uint32_t(f)), {draco::PointIndex(p.indices[3 * f]), draco::PointIndex(p.indices[3 * f + 1]),
                                                   draco::PointIndex(p.indices[3 * f + 2])});
  double extent = 0.0;
  for (std::size_t k = 0; k < p.positions.size(); ++k)
    extent = std::max(extent, double(p.positions[k]) - s.position_origin[k % 3]);
  const int bits = bits_for(extent, s.position_step);
  if (double((1u << bits) - 1) * s.position_step < extent)
    throw std::runtime_error("Draco: a position grid of " + std::to_string(s.position_step) + " m needs more than 30 bits");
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

std::vector<float> read_draco_attribute(const draco::Mesh& m, draco::GeometryAttribute::Type type, int components) {
  const draco::PointAttribute* a = m.GetNamedAttribute(type);
  std::vector<float> v;
  if (!a) return v;
  v.resize(std::size_t(m.num_points()) * std::size_t(components));
  for (draco::PointIndex i(0); i < m.num_points(); ++i)
    a->ConvertValue<float>(a->mapped_index(i), std::int8_t(components), v.data() + std::size_t(i.value()) * std::size_t(components));
  return v;
}

Primitive decode_draco(const std::string& bytes) {
  draco::DecoderBuffer buffer;
  buffer.Init(bytes.data(), bytes.size());
  draco::Decoder dec;
  auto result = dec.DecodeMeshFromBuffer(&buffer);
  if (!result.ok()) throw std::runtime_error("Draco decoding of our own stream failed: " + result.status().error_msg_string());
  const draco::Mesh& m = *result.value();
  Primitive p;
  p.positions = read_draco_attribute(m, draco::GeometryAttribute::POSITION, 3);
  p.normals = read_draco_attribute(m, draco::GeometryAttribute::NORMAL, 3);
  p.texcoords = read_draco_attribute(m, draco::GeometryAttribute::TEX_COORD, 2);
  for (draco::FaceIndex f(0); f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) p.indices.push_back(m.face(f)[c].value());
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
  return e;
}

std::string assemble_glb(const std::vector<Node>& nodes, const std::vector<EncodedPrimitive>& encoded,
                         const std::string& material_name, const std::string& generator) {

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = generator;
  model.buffers.resize(1);
  tinygltf::Material material;
  material.name = material_name;
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 1.0;
  model.materials.push_back(material);
  bool any_draco = false;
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
    prim.material = 0;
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
      prim.extensions["KHR_draco_mesh_compression"] =
          tinygltf::Value(tinygltf::Value::Object{{"bufferView", tinygltf::Value(view)}, {"attributes", tinygltf::Value(attrs)}});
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
    if (node.translation != std::array<double, 3>{}) gn.translation = {node.translation[0], node.translation[1], node.translation[2]};
    if (!node.extras.is_null()) gn.extras = to_value(node.extras);
    model.nodes.push_back(gn);
    scene.nodes.push_back(int(model.nodes.size() - 1));
  }
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  if (any_draco) {
    model.extensionsUsed.push_back("KHR_draco_mesh_compression");
    model.extensionsRequired.push_back("KHR_draco_mesh_compression");
  }
  while (model.buffers[0].data.size() % 4) model.buffers[0].data.push_back(0);

  std::ostringstream stream;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, stream, false, true)) throw std::runtime_error("tinygltf could not write the GLB");
  return stream.str();
}

namespace {

template <class T>
std::vector<T> read_accessor(const tinygltf::Model& model, int index, int components, const std::string& what) {
  if (index < 0 || index >= int(model.accessors.size())) throw InputError(what + ": accessor " + std::to_string(index) + " missing");
  const auto& a = model.accessors[std::size_t(index)];
  if (a.bufferView < 0 || a.bufferView >= int(model.bufferViews.size())) throw InputError(what + ": accessor without data");
  const auto& view = model.bufferViews[std::size_t(a.bufferView)];
  const auto& buffer = model.buffers.at(std::size_t(view.buffer)).data;
  const std::size_t csize = std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(a.componentType)));
  const std::size_t stride = view.byteStride ? view.byteStride : csize * std::size_t(components);
  const std::size_t start = view.byteOffset + a.byteOffset;
  if (a.count > 0 && start + stride * (a.count - 1) + csize * std::size_t(components) > std::min(buffer.size(), view.byteOffset + view.byteLength))
    throw InputError(what + ": accessor " + std::to_string(index) + " runs past its buffer view");
  std::vector<T> out;
  out.reserve(a.count * std::size_t(components));
  for (std::size_t e = 0; e < a.count; ++e)
    for (int c = 0; c < components; ++c) {
      const unsigned char* p = buffer.data() + start + e * stride + std::size_t(c) * csize;
      switch (a.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); out.push_back(T(f)); break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { std::uint32_t u; std::memcpy(&u, p, 4); out.push_back(T(u)); break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { std::uint16_t u; std::memcpy(&u, p, 2); out.push_back(T(u)); break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out.push_back(T(*p)); break;
        default: throw InputError(what + ": unsupported component type " + std::to_string(a.componentType));
      }
    }
  return out;
}

}  // namespace

std::vector<Node> read_glb(std::string_view bytes, const std::string& name) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  if (!loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                   unsigned(bytes.size())))
    throw InputError(name + ": not a readable GLB: " + (err.empty() ? warn : err));
  std::vector<Node> nodes;
  for (const auto& gn : model.nodes) {
    Node n;
    n.name = gn.name;
    if (gn.translation.size() == 3) n.translation = {gn.translation[0], gn.translation[1], gn.translation[2]};
    n.extras = from_value(gn.extras);
    if (gn.mesh >= 0 && gn.mesh < int(model.meshes.size()) && !model.meshes[std::size_t(gn.mesh)].primitives.empty()) {
      const auto& prim = model.meshes[std::size_t(gn.mesh)].primitives[0];
      const std::string what = name + ": node " + gn.name;
      auto attr = [&](const char* key) { auto it = prim.attributes.find(key); return it == prim.attributes.end() ? -1 : it->second; };
      n.mesh.positions = read_accessor<float>(model, attr("POSITION"), 3, what);
      if (attr("NORMAL") >= 0) n.mesh.normals = read_accessor<float>(model, attr("NORMAL"), 3, what);
      if (attr("TEXCOORD_0") >= 0) n.mesh.texcoords = read_accessor<float>(model, attr("TEXCOORD_0"), 2, what);
      n.mesh.indices = read_accessor<std::uint32_t>(model, prim.indices, 1, what);
      if (prim.extensions.count("KHR_draco_mesh_compression")) n.draco = DracoSettings{};
    }
    nodes.push_back(std::move(n));
  }
  return nodes;
}

}  // namespace worldsmith::exporters
