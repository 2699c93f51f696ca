// The scatter stage's files: instances as UE transforms (CSV, DataTable CSV,
// JSON), the rejected candidates (CSV) and instances.glb (EXT_mesh_gpu_instancing).
#pragma once
#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "scatter/asset.h"
#include "scatter/scatter.h"

namespace worldsmith::exporters {

// An instance as UE places it. UE is X forward (= east), Y right (= south),
// Z up, left-handed, centimetres: location = (100 x, -100 y, 100 z) for world
// metres, the same map as the Landscape (LandscapeImport) and the glTF meshes.
struct UeTransform {
  std::array<double, 3> location_cm{};
  std::array<double, 4> quat{0, 0, 0, 1};  // x, y, z, w in UE axes: FRotator(pitch, yaw, roll).Quaternion()
  double pitch = 0, yaw = 0, roll = 0;     // degrees, FRotator
  std::array<double, 3> scale{1, 1, 1};
};

// The rotation in UE axes is F * R * F with F = diag(1, -1, 1); pitch, yaw and
// roll follow UE's FMatrix::Rotator() and the quaternion FRotator::Quaternion(),
// so FRotationMatrix(rotator) and the quaternion give the same matrix.
// Meant for meshes imported from instances.glb (or any glTF in our axes) by
// UE's glTF importer: UE vertex = 100 * (x, -y, z) of the asset's own.
UeTransform ue_transform(const scatter::Instance& instance);

// instances.csv: a header `species,asset,x_cm,y_cm,z_cm,qx,qy,qz,qw,pitch,yaw,roll,scale_x,scale_y,scale_z`
// and one row per instance, in the given order. species_names and
// species_assets are indexed by Instance::species. Fixed-point numbers,
// locale-independent ('.' always), '\n' line ends.
std::string instances_csv(std::span<const scatter::Instance> instances, const std::vector<std::string>& species_names,
                          const std::vector<std::string>& species_assets);

// instances_datatable.csv: the same rows behind a leading `Name` column,
// `<species>_<row>` (row = 0-based index in the file), because UE's DataTable
// CSV import takes the first column as the row name and a row name must be
// unique (UE drops a repeated one as a duplicate).
std::string instances_datatable_csv(std::span<const scatter::Instance> instances,
                                    const std::vector<std::string>& species_names,
                                    const std::vector<std::string>& species_assets);

// instances.json: the same data, columnar per species (about half the size
// of one object per instance):
// {"units":"cm","axes":"...","species":[{"name","asset","count","location_cm":[x,y,z,...],
//  "mesh_z_cm":[z,...],"quat_xyzw":[...],"rotator_pyr_deg":[...],"scale":[...]}]}, every species
// listed (count 0 for none), instances in the given order within a species.
// mesh_z (world metres, per instance; "mesh_z_cm" is left out when empty): the
// base height on the glTF meshes when location_cm stands on the Landscape.
std::string instances_json(std::span<const scatter::Instance> instances, const std::vector<std::string>& species_names,
                           const std::vector<std::string>& species_assets, std::span<const double> mesh_z = {});

// rejected.csv: `species,reason,x_cm,y_cm,z_cm` per rejected candidate, in UE centimetres.
std::string rejected_csv(std::span<const scatter::Rejected> rejected, const std::vector<std::string>& species_names);

struct InstancesGlb {
  std::string bytes;
  std::size_t instances = 0;
};

// scatter/instances.glb: one node per species with instances, named after it,
// holding the species' render mesh once (glTF axes, smooth normals, Draco on a
// 1/4096 m grid; with draco false, plain accessors of the same decoded mesh; a material of its own in Asset::color,
// double-sided for "builtin:grass") and every instance of it in
// EXT_mesh_gpu_instancing (translation, rotation in glTF axes, uniform scale).
// The node itself stays at the origin. species_assets: one per species.
InstancesGlb instances_glb(std::span<const scatter::Instance> instances, const std::vector<std::string>& species_names,
                           const std::vector<scatter::Asset>& species_assets, bool draco, const std::string& generator);

}  // namespace worldsmith::exporters
