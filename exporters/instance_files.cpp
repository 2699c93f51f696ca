#include "exporters/instance_files.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <string_view>

#include "exporters/gltf.h"

namespace worldsmith::exporters {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// Draco's grid for instanced assets: a quarter millimetre, fine for a grass blade.
constexpr double kAssetPositionStep = 1.0 / 4096;

// Fixed-point text, the same on every machine and locale; never "-0.000".
// Through a rounded integer, written in place: several times faster than
// to_chars' exact decimal rounding and string appends, which matters at 15
// numbers for each of a million rows. Writes at most kNumberChars.
constexpr std::size_t kNumberChars = 340;
char* put_number(char* p, double v, int decimals) {
  static constexpr double kPow10[] = {1, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
  if (!std::isfinite(v)) throw std::invalid_argument("instance files: a coordinate is not finite");
  const double scaled = std::round(v * kPow10[decimals]);
  if (std::fabs(scaled) >= 1e15) {  // beyond any world: exact decimal text
    const auto r = std::to_chars(p, p + kNumberChars, v, std::chars_format::fixed, decimals);
    if (r.ec != std::errc()) throw std::invalid_argument("instance files: a coordinate is too large to write");
    return r.ptr;
  }
  auto i = static_cast<long long>(scaled);
  if (i < 0) *p++ = '-', i = -i;
  char digits[24];
  const auto n =
      std::size_t(std::to_chars(digits, digits + sizeof digits, static_cast<unsigned long long>(i)).ptr - digits);
  const auto d = std::size_t(decimals);
  if (n <= d) {
    *p++ = '0';
    *p++ = '.';
    for (std::size_t k = n; k < d; ++k) *p++ = '0';
    for (std::size_t k = 0; k < n; ++k) *p++ = digits[k];
  } else {
    for (std::size_t k = 0; k < n - d; ++k) *p++ = digits[k];
    if (d) *p++ = '.';
    for (std::size_t k = n - d; k < n; ++k) *p++ = digits[k];
  }
  return p;
}

// RFC 4180 quoting, which UE's CSV parser understands, for names with a comma, quote or line break.
void put_csv_text(std::string& out, const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) {
    out += s;
    return;
  }
  out += '"';
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

const std::string& lookup(const std::vector<std::string>& names, int species, const char* what) {
  if (species < 0 || std::size_t(species) >= names.size())
    throw std::invalid_argument(std::string("instance files: species ") + std::to_string(species) + " has no " + what);
  return names[std::size_t(species)];
}

// Decimals: location 0.01 mm, quaternion components ~9 significant digits, angles 1e-6 degree.
constexpr int kCm = 3, kQuat = 9, kAngle = 6, kScale = 6;

// ",x,y,z,qx,qy,qz,qw,pitch,yaw,roll,sx,sy,sz" of one row.
void put_transform(std::string& out, const UeTransform& t) {
  char buf[15 * (kNumberChars + 1)];
  char* p = buf;
  for (double v : t.location_cm) *p++ = ',', p = put_number(p, v, kCm);
  for (double v : t.quat) *p++ = ',', p = put_number(p, v, kQuat);
  for (double v : {t.pitch, t.yaw, t.roll}) *p++ = ',', p = put_number(p, v, kAngle);
  for (double v : t.scale) *p++ = ',', p = put_number(p, v, kScale);
  out.append(buf, p);
}

constexpr std::string_view kCsvHeader =
    "species,asset,x_cm,y_cm,z_cm,qx,qy,qz,qw,pitch,yaw,roll,scale_x,scale_y,scale_z\n";

std::string csv(std::span<const scatter::Instance> instances, const std::vector<std::string>& names,
                const std::vector<std::string>& assets, bool row_names) {
  std::size_t longest = 0;
  for (std::size_t s = 0; s < names.size(); ++s)
    longest = std::max(longest, names[s].size() + (s < assets.size() ? assets[s].size() : 0));
  std::string out;
  // Numbers take ~130 characters a row: one allocation for the whole file.
  out.reserve(64 + instances.size() * (140 + longest * (row_names ? 2 : 1) + (row_names ? 10 : 0)));
  if (row_names) out += "Name,";
  out += kCsvHeader;
  for (std::size_t k = 0; k < instances.size(); ++k) {
    const auto& in = instances[k];
    const std::string& name = lookup(names, in.species, "name");
    if (row_names) {
      // FNames ignore case and stop at odd characters: keep letters, digits, '_' and '-'; the row index makes it
      // unique.
      for (char c : name)
        out += ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-')
                   ? c
                   : '_';
      out += '_';
      out += std::to_string(k);
      out += ',';
    }
    put_csv_text(out, name);
    out += ',';
    put_csv_text(out, lookup(assets, in.species, "asset"));
    put_transform(out, ue_transform(in));
    out += '\n';
  }
  return out;
}

std::string json_text(const std::string& s) { return nlohmann::json(s).dump(); }

// glTF axes are (x, z, -y) of ours: Rg = C R C^T with C's rows e_x, e_z, -e_y.
constexpr int kAxis[3] = {0, 2, 1};
constexpr double kSign[3] = {1, 1, -1};

// A unit quaternion (x, y, z, w, w >= 0) of a rotation matrix m[row][col] (column vectors).
std::array<double, 4> quaternion_of(const double m[3][3]) {
  std::array<double, 4> q;
  const double tr = m[0][0] + m[1][1] + m[2][2];
  if (tr > 0) {
    const double s = 2 * std::sqrt(tr + 1);
    q = {(m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s, s / 4};
  } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
    const double s = 2 * std::sqrt(1 + m[0][0] - m[1][1] - m[2][2]);
    q = {s / 4, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s, (m[2][1] - m[1][2]) / s};
  } else if (m[1][1] > m[2][2]) {
    const double s = 2 * std::sqrt(1 + m[1][1] - m[0][0] - m[2][2]);
    q = {(m[0][1] + m[1][0]) / s, s / 4, (m[1][2] + m[2][1]) / s, (m[0][2] - m[2][0]) / s};
  } else {
    const double s = 2 * std::sqrt(1 + m[2][2] - m[0][0] - m[1][1]);
    q = {(m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, s / 4, (m[1][0] - m[0][1]) / s};
  }
  const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double sign = q[3] < 0 ? -1.0 : 1.0;
  for (double& c : q) c *= sign / len;
  return q;
}

std::array<double, 3> ue_location(const scatter::Instance& in) {
  return {100 * in.position[0], -100 * in.position[1], 100 * in.position[2]};
}

}  // namespace

UeTransform ue_transform(const scatter::Instance& in) {
  UeTransform t;
  t.location_cm = ue_location(in);
  t.scale = {in.scale, in.scale, in.scale};
  // M = F R F (F = diag(1, -1, 1)): world and UE differ by the flip of Y, and
  // the asset's own frame flips with it (UE's glTF importer makes a vertex
  // (x, -y, z) of ours). Its columns, UE's rows, are the images of the axes.
  const double f[3] = {1, -1, 1};
  double m[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m[r][c] = f[r] * f[c] * in.rotation[std::size_t(3 * c + r)];
  const std::array<double, 3> x{m[0][0], m[1][0], m[2][0]}, y{m[0][1], m[1][1], m[2][1]}, z{m[0][2], m[1][2], m[2][2]};
  // FMatrix::Rotator(): pitch and yaw from the X axis, roll from Y and Z
  // against FRotationMatrix(pitch, yaw, 0)'s Y axis, (-sin yaw, cos yaw, 0).
  const double pitch = std::atan2(x[2], std::sqrt(x[0] * x[0] + x[1] * x[1]));
  const double yaw = std::atan2(x[1], x[0]);
  const double sy0 = -std::sin(yaw), cy0 = std::cos(yaw);
  const double roll = std::atan2(z[0] * sy0 + z[1] * cy0, y[0] * sy0 + y[1] * cy0);
  t.pitch = pitch * kDeg, t.yaw = yaw * kDeg, t.roll = roll * kDeg;
  // FRotator::Quaternion(), from the same angles.
  const double sp = std::sin(pitch / 2), cp = std::cos(pitch / 2), sy = std::sin(yaw / 2), cy = std::cos(yaw / 2),
               sr = std::sin(roll / 2), cr = std::cos(roll / 2);
  t.quat = {cr * sp * sy - sr * cp * cy, -cr * sp * cy - sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy};
  return t;
}

std::string instances_csv(std::span<const scatter::Instance> instances, const std::vector<std::string>& species_names,
                          const std::vector<std::string>& species_assets) {
  return csv(instances, species_names, species_assets, false);
}

std::string instances_datatable_csv(std::span<const scatter::Instance> instances,
                                    const std::vector<std::string>& species_names,
                                    const std::vector<std::string>& species_assets) {
  return csv(instances, species_names, species_assets, true);
}

std::string instances_json(std::span<const scatter::Instance> instances, const std::vector<std::string>& species_names,
                           const std::vector<std::string>& species_assets, std::span<const double> mesh_z) {
  if (!mesh_z.empty() && mesh_z.size() != instances.size())
    throw std::invalid_argument("instances.json: " + std::to_string(mesh_z.size()) + " mesh heights for " +
                                std::to_string(instances.size()) + " instances");
  if (instances.size() > 0xffffffffu) throw std::invalid_argument("instances.json: more than 2^32 instances");
  if (species_assets.size() != species_names.size())
    throw std::invalid_argument("instances.json: " + std::to_string(species_names.size()) + " species but " +
                                std::to_string(species_assets.size()) + " asset names");
  // Instances by species, keeping their order within one (a counting sort).
  const std::size_t species = species_names.size();
  std::vector<std::size_t> start(species + 1, 0);
  for (const auto& in : instances) {
    lookup(species_names, in.species, "name");
    lookup(species_assets, in.species, "asset");
    ++start[std::size_t(in.species) + 1];
  }
  for (std::size_t s = 0; s < species; ++s) start[s + 1] += start[s];
  // Indices, not transforms: computing the rotation twice is cheaper than touching 112 more bytes per instance.
  std::vector<std::uint32_t> sorted(instances.size());
  {
    std::vector<std::size_t> next(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < instances.size(); ++k)
      sorted[next[std::size_t(instances[k].species)]++] = std::uint32_t(k);
  }
  std::string out;
  out.reserve(512 + instances.size() * 150);
  out += "{\"units\":\"cm\",\"axes\":\"UE (X east, Y south, Z up, left-handed)\",";
  out += "\"rotation\":\"quat_xyzw = FRotator(rotator_pyr_deg).Quaternion()\",";
  out +=
      "\"layout\":\"per species, flat arrays: 3 numbers per instance in location_cm, rotator_pyr_deg and scale, 4 in "
      "quat_xyzw\",";
  out += "\n\"species\":[";
  for (std::size_t s = 0; s < species; ++s) {
    const std::size_t b = start[s], e = start[s + 1];
    out += s ? ",\n{" : "\n{";
    out += "\"name\":" + json_text(species_names[s]) + ",\"asset\":" + json_text(species_assets[s]) +
           ",\"count\":" + std::to_string(e - b);
    auto array = [&](const char* key, auto&& values, int decimals) {
      out += ",\n\"";
      out += key;
      out += "\":[";
      for (std::size_t k = b; k < e; ++k) {
        char buf[4 * (kNumberChars + 1)];
        char* p = buf;
        for (double v : values(sorted[k])) *p++ = ',', p = put_number(p, v, decimals);
        out.append(buf + (k == b), p);  // no comma before the first
      }
      out += ']';
    };
    array(
        "location_cm", [&](std::uint32_t i) { return ue_location(instances[i]); }, kCm);
    if (!mesh_z.empty())
      array(
          "mesh_z_cm", [&](std::uint32_t i) { return std::array<double, 1>{100 * mesh_z[i]}; }, kCm);
    array(
        "quat_xyzw", [&](std::uint32_t i) { return ue_transform(instances[i]).quat; }, kQuat);
    array(
        "rotator_pyr_deg",
        [&](std::uint32_t i) {
          const auto t = ue_transform(instances[i]);
          return std::array<double, 3>{t.pitch, t.yaw, t.roll};
        },
        kAngle);
    array(
        "scale",
        [&](std::uint32_t i) {
          const double s = instances[i].scale;
          return std::array<double, 3>{s, s, s};
        },
        kScale);
    out += '}';
  }
  out += "\n]}\n";
  return out;
}

std::string rejected_csv(std::span<const scatter::Rejected> rejected, const std::vector<std::string>& species_names) {
  std::string out = "species,reason,x_cm,y_cm,z_cm\n";
  out.reserve(out.size() + rejected.size() * 48);
  for (const auto& r : rejected) {
    put_csv_text(out, lookup(species_names, r.species, "name"));
    out += ',';
    out += scatter::reason_name(r.reason);
    char buf[3 * (kNumberChars + 1)];
    char* p = buf;
    // As ue_location.
    for (double v : {100 * r.position[0], -100 * r.position[1], 100 * r.position[2]})
      *p++ = ',', p = put_number(p, v, kCm);
    out.append(buf, p);
    out += '\n';
  }
  return out;
}

InstancesGlb instances_glb(std::span<const scatter::Instance> instances, const std::vector<std::string>& species_names,
                           const std::vector<scatter::Asset>& species_assets, bool draco,
                           const std::string& generator) {
  if (species_assets.size() != species_names.size())
    throw std::invalid_argument("instances.glb: " + std::to_string(species_names.size()) + " species but " +
                                std::to_string(species_assets.size()) + " assets");
  std::vector<Instancing> per_species(species_names.size());
  {
    std::vector<std::size_t> count(species_names.size(), 0);
    for (const auto& in : instances) {
      lookup(species_names, in.species, "name");
      ++count[std::size_t(in.species)];
    }
    for (std::size_t s = 0; s < count.size(); ++s) {
      per_species[s].translations.reserve(3 * count[s]);
      per_species[s].rotations.reserve(4 * count[s]);
      per_species[s].scales.reserve(3 * count[s]);
    }
  }
  for (const auto& in : instances) {
    Instancing& out = per_species[std::size_t(in.species)];
    const auto t = to_gltf(in.position);
    for (double v : t) out.translations.push_back(float(v));
    double m[3][3];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m[r][c] = kSign[r] * kSign[c] * in.rotation[std::size_t(3 * kAxis[c] + kAxis[r])];
    for (double v : quaternion_of(m)) out.rotations.push_back(float(v));
    for (int c = 0; c < 3; ++c) out.scales.push_back(float(in.scale));
  }
  InstancesGlb result;
  std::vector<Node> nodes;
  for (std::size_t s = 0; s < species_names.size(); ++s) {
    if (per_species[s].translations.empty()) continue;
    const scatter::Asset& asset = species_assets[s];
    const auto& mesh = asset.render;
    if (mesh.positions.empty() || mesh.triangles.empty())
      throw std::invalid_argument("instances.glb: species " + species_names[s] + "'s asset " + asset.name +
                                  " has no triangles");
    // Smooth normals: area-weighted face normals summed at each vertex (the cross product's length is twice the area).
    std::vector<std::array<double, 3>> normals(mesh.positions.size(), {0, 0, 0});
    for (const auto& tri : mesh.triangles) {
      for (auto v : tri)
        if (v >= mesh.positions.size())
          throw std::invalid_argument("instances.glb: asset " + asset.name + " has a triangle with vertex " +
                                      std::to_string(v) + " of " + std::to_string(mesh.positions.size()));
      const auto& a = mesh.positions[tri[0]];
      const auto& b = mesh.positions[tri[1]];
      const auto& c = mesh.positions[tri[2]];
      const double u[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
      const double w[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
      const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      for (auto v : tri)
        for (int k = 0; k < 3; ++k) normals[v][std::size_t(k)] += n[k];
    }
    Node node;
    node.name = species_names[s];
    std::array<double, 3> lo{1e300, 1e300, 1e300};
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
      const auto& p = mesh.positions[v];
      const auto g = to_gltf({p[0], p[1], p[2]});
      auto n = normals[v];
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (len > 0)
        n = {n[0] / len, n[1] / len, n[2] / len};
      else
        n = {0, 0, 1};  // a vertex of no (or only degenerate) triangles: up
      const auto gn = to_gltf(n);
      for (int k = 0; k < 3; ++k) {
        node.mesh.positions.push_back(float(g[std::size_t(k)]));
        node.mesh.normals.push_back(float(gn[std::size_t(k)]));
        lo[std::size_t(k)] = std::min(lo[std::size_t(k)], double(float(g[std::size_t(k)])));
      }
    }
    for (const auto& tri : mesh.triangles) node.mesh.indices.insert(node.mesh.indices.end(), tri.begin(), tri.end());
    DracoSettings d;
    d.position_step = kAssetPositionStep;
    d.position_origin = lo;
    node.draco = d;
    node.base_color = asset.color;
    node.double_sided = asset.name == "builtin:grass";  // single blades, seen from both sides
    result.instances += per_species[s].count();
    node.extras = {{"species", species_names[s]}, {"asset", asset.name}, {"instances", per_species[s].count()}};
    node.instances = std::move(per_species[s]);
    nodes.push_back(std::move(node));
  }
  std::vector<EncodedPrimitive> encoded;
  for (auto& n : nodes) {
    encoded.push_back(encode_primitive(n.mesh, n.draco));
    if (!draco) n.draco.reset();  // plain accessors of what Draco decodes: the same meshes either way
  }
  result.bytes = assemble_glb(nodes, encoded, "Instance", generator);
  return result;
}

}  // namespace worldsmith::exporters
