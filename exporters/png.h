// PNG encoding and decoding (libpng), in memory, deterministic bytes.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "mesh/huge_pages.h"

namespace worldsmith::exporters {

// A decoded image: `values` holds width * height * channels samples, rows top to
// bottom, 8-bit or 16-bit samples widened to uint16. Palette images are returned
// as their indices (channels 1, bit_depth 8).
struct Image {
  int width = 0, height = 0, channels = 0, bit_depth = 0;
  bool indexed = false;
  mesh::BigVector<std::uint16_t> values;
};

// Throws InputError naming `path` for a missing, unreadable or corrupt file.
Image read_png(const std::string& path);

// Row by row decoding, for callers that start work before the whole image is
// in: the constructor reads the header, read_row the next row (top first) of
// width * channels values. Both throw InputError naming the file.
class PngRowReader {
 public:
  explicit PngRowReader(const std::string& path);
  ~PngRowReader();
  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  int bit_depth() const { return bit_depth_; }
  bool indexed() const { return indexed_; }
  void read_row(std::uint16_t* out);

 private:
  struct State;
  std::unique_ptr<State> state_;
  int width_ = 0, height_ = 0, channels_ = 0, bit_depth_ = 0;
  bool indexed_ = false;
};

// What an image holds, which decides how its rows are filtered and deflated
// (zlib level 4 throughout): one filter for all rows, or the best of a few on
// sample rows of the image, rather than libpng's trial of all five on every
// row. Each is within 3 % of the smallest file of those tried on our worlds'
// images and a real DEM, and faster (docs/PERFORMANCE.md, "PNG filters by
// content"). Any PNG decoder reads every one of them: the five filters and
// deflate's run-length-only blocks are all baseline PNG.
enum class PngContent {
  picture,  // previews: libpng's adaptive choice per row
  smooth,   // heightmaps, erosion and deposition depths: Up or Paeth, whichever packs sample rows smaller
  ramps,    // 8-bit paint layers, long runs and gentle ramps: Sub, Up or Paeth, whichever packs sample rows smallest
  levels,   // few distinct values in long runs, the drainage's flow and water's flow (None)
  binary,   // 0 or 255 masks: no filter and run-length matches only
  noisy,    // 16-bit slope and curvature, whose low bytes are noise: Paeth and run-length matches only
};

std::vector<std::uint8_t> encode_png_gray16(int width, int height, std::span<const std::uint16_t> values,
                                            PngContent content = PngContent::picture);
std::vector<std::uint8_t> encode_png_gray8(int width, int height, std::span<const std::uint8_t> values,
                                           PngContent content = PngContent::picture);
std::vector<std::uint8_t> encode_png_rgb8(int width, int height, std::span<const std::uint8_t> rgb,
                                          PngContent content = PngContent::picture);
// The same from a grid-order array (row 0 south), written north row first as
// images are, with no turned copy: a big world's is gigabytes.
std::vector<std::uint8_t> encode_png_gray16_grid(int width, int height, std::span<const std::uint16_t> grid,
                                                 PngContent content = PngContent::picture);
std::vector<std::uint8_t> encode_png_gray8_grid(int width, int height, std::span<const std::uint8_t> grid,
                                                PngContent content = PngContent::picture);
// Rows made as they are written: row(y), top first, valid until the next call.
std::vector<std::uint8_t> encode_png_rgb8_rows(int width, int height,
                                               const std::function<const std::uint8_t*(int y)>& row,
                                               PngContent content = PngContent::picture);
std::vector<std::uint8_t> encode_png_gray16_rows(int width, int height,
                                                 const std::function<const std::uint16_t*(int y)>& row,
                                                 PngContent content = PngContent::picture);

}  // namespace worldsmith::exporters
