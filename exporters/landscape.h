// UE5 Landscape: the size rule, the height encoding and the import settings that
// reproduce our metres, and the heightmap / paint-layer writers.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "exporters/files.h"
#include "exporters/png.h"
#include "mesh/heightfield.h"
#include "mesh/image.h"

namespace worldsmith::exporters {

// How UE cuts a landscape of a given size into components and sections.
struct LandscapeLayout {
  int quads_per_section = 63;
  int sections_per_component = 2;  // per side: 1 or 2 (2x2)
  int components_x = 0, components_y = 0;
};

// The layout UE's importer would use for a width x height sample landscape, or
// nothing when the size is not valid ((N - 1) divisible by quads x sections).
// Prefers Epic's recommended table (63 quads, 2x2 sections, <= 32 components).
std::optional<LandscapeLayout> landscape_layout(int width, int height);

// The nearest valid sizes below and above n (each side), for error messages.
std::vector<int> nearest_landscape_sizes(int n);

// The linear map between metres and 16-bit values: 0 -> min_m, 65535 -> max_m.
struct HeightEncoding {
  double min_m = 0.0, max_m = 1.0;
  double step_m() const { return (max_m - min_m) / 65535.0; }
  std::uint16_t encode(float h) const;
  double decode(std::uint16_t v) const { return min_m + double(v) * step_m(); }
};

// A range covering the heightfield (widened to 1 m when flat).
HeightEncoding height_encoding_for(const mesh::Heightfield& heights);

// What to type into UE's Landscape import so that image sample (column i, row j)
// lands at location_cm + (i * scale.x, j * scale.y, ...) and its height is reproduced.
// Image rows run north to south; UE is left-handed, so UE Y = -(world Y).
struct LandscapeImport {
  LandscapeLayout layout;
  std::array<double, 3> location_cm{};
  std::array<double, 3> scale{};
};
LandscapeImport landscape_import(const mesh::Heightfield& heights, const LandscapeLayout& layout,
                                 const HeightEncoding& encoding);

// The heights as 16-bit values in image order (row 0 = north).
std::vector<std::uint16_t> encode_heightmap(const mesh::Heightfield& heights, const HeightEncoding& encoding);

// The Landscape as UE draws it from our heightmap and import settings: each
// sample's height by UE's own decoding (location.z + (v - 32768) * scale.z / 128
// cm), each quad cut along the diagonal from its (X, Y) to its (X + 1, Y + 1)
// corner in UE's landscape axes (X = image column, Y = image row, i.e. north-
// west to south-east in ours), as UE's render index buffers
// (FLandscapeSharedBuffers::CreateIndexBuffers) and its collision triangles
// (GetCollisionTriangles) cut it. What the UE instance tables stand on.
class LandscapeSurface {
 public:
  LandscapeSurface(const mesh::Heightfield& heights, const HeightEncoding& encoding, const LandscapeImport& import);
  // World metres (X east, Y north, Z up) at world (x, y); clamped to the landscape's edge.
  double z(double x, double y) const;

 private:
  LandscapeImport import_;
  int width_ = 0, height_ = 0;
  std::vector<std::uint16_t> values_;  // image order
};

// A 16-bit heightmap file as UE's Landscape importer reads it: a 16-bit grayscale
// PNG, or a square little-endian .r16/.raw. Rows top (north) to bottom. Throws
// InputError naming the file.
mesh::Image16 read_heightmap16(const std::string& path);

// Metres for a heightmap value, 0 being z_min and 65535 z_max: how `worldsmith
// mesh` and `worldsmith qa --heightmap` read a heightmap, in the same bits.
inline float heightmap_metres(std::uint16_t value, double z_min, double z_max) {
  return float(z_min + (z_max - z_min) / 65535.0 * value);
}

// The same, row by row (top first), for callers that start before the last row is in.
class Heightmap16Reader {
 public:
  explicit Heightmap16Reader(const std::string& path);  // reads the header
  ~Heightmap16Reader();
  int width() const { return width_; }
  int height() const { return height_; }
  void read_row(std::uint16_t* out);  // width values

 private:
  std::string path_;
  std::unique_ptr<PngRowReader> png_;
  std::unique_ptr<std::ifstream> raw_;
  int width_ = 0, height_ = 0;
};

// Writes landscape/heightmap.png, landscape/heightmap.r16, optional World Partition
// tiles (tiles = [nx, ny]) and landscape/layers/<name>.png. Layers are 8-bit weights in
// sample order (row 0 = south), summing to 255 at every sample.
struct LandscapeTiling {
  int nx = 1, ny = 1, tile_width = 0, tile_height = 0;
};
// Tiles of equal size whose union is a valid landscape size, or an InputError naming `field`.
LandscapeTiling landscape_tiling(int width, int height, std::array<int, 2> tiles, const std::string& field);

void write_landscape(OutputDir& out, const mesh::Heightfield& heights, const HeightEncoding& encoding,
                     const std::vector<std::string>& layer_names, const std::vector<std::vector<std::uint8_t>>& layers,
                     const std::optional<LandscapeTiling>& tiling, const std::function<void(double)>& progress = {});

}  // namespace worldsmith::exporters
