#include "exporters/landscape.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>

#include <tbb/task_group.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "exporters/input_file.h"
#include "exporters/png.h"
#include "mesh/error.h"

namespace worldsmith::exporters {
namespace {

constexpr int kQuadsPreferred[] = {63, 127, 31, 255, 15, 7};

// The cw x ch window at (x0, y0) of a row-major image of width w; with
// `height`, of the grid (row 0 south) of that many rows, as an image.
template <typename T>
std::vector<T> crop(const std::vector<T>& image, int w, int x0, int y0, int cw, int ch, int height = 0) {
  std::vector<T> out(std::size_t(cw) * std::size_t(ch));
  for (int r = 0; r < ch; ++r) {
    const int row = height ? mesh::grid_row(y0 + r, height) : y0 + r;
    std::copy_n(image.data() + std::size_t(row) * std::size_t(w) + std::size_t(x0), cw,
                out.data() + std::size_t(r) * std::size_t(cw));
  }
  return out;
}

std::optional<LandscapeLayout> try_layout(int width, int height, int q, int s) {
  const int per = q * s;
  if (width < 2 || height < 2 || (width - 1) % per || (height - 1) % per) return std::nullopt;
  return LandscapeLayout{q, s, (width - 1) / per, (height - 1) / per};
}

}  // namespace

std::optional<LandscapeLayout> landscape_layout(int width, int height) {
  // Epic's table first: 2x2 sections, 63 quads, at most 32 x 32 components.
  for (int s : {2, 1})
    for (int q : kQuadsPreferred)
      if (auto l = try_layout(width, height, q, s); l && l->components_x <= 32 && l->components_y <= 32) return l;
  // Larger landscapes: the fewest components.
  std::optional<LandscapeLayout> best;
  for (int s : {2, 1})
    for (int q : kQuadsPreferred)
      if (auto l = try_layout(width, height, q, s);
          l && (!best || std::int64_t(l->components_x) * l->components_y <
                             std::int64_t(best->components_x) * best->components_y))
        best = l;
  return best;
}

std::vector<int> nearest_landscape_sizes(int n) {
  std::vector<int> out;
  for (int m = n - 1; m >= 2; --m)
    if (landscape_layout(m, m)) {
      out.push_back(m);
      break;
    }
  for (int m = n + 1; m < n + 100000; ++m)
    if (landscape_layout(m, m)) {
      out.push_back(m);
      break;
    }
  return out;
}

std::uint16_t HeightEncoding::encode(float h) const {
  const double v = std::round((double(h) - min_m) / (max_m - min_m) * 65535.0);
  return std::uint16_t(std::clamp(v, 0.0, 65535.0));
}

HeightEncoding height_encoding_for(const mesh::Heightfield& heights) {
  auto [lo, hi] = heights.range();
  HeightEncoding e{double(lo), double(hi)};
  if (!(e.max_m - e.min_m > 1e-6)) e.max_m = e.min_m + 1.0;
  return e;
}

LandscapeImport landscape_import(const mesh::Heightfield& heights, const LandscapeLayout& layout,
                                 const HeightEncoding& enc) {
  // UE: z_cm = location_z + (v - 32768) * scale_z / 128. We want z_cm = 100 * (min + v * step).
  LandscapeImport imp;
  imp.layout = layout;
  const double step_cm = 100.0 * enc.step_m();
  imp.scale = {100.0 * heights.spacing(), 100.0 * heights.spacing(), 128.0 * step_cm};
  const double north_y = heights.origin_y() + double(heights.height() - 1) * heights.spacing();
  imp.location_cm = {100.0 * heights.origin_x(), -100.0 * north_y, 100.0 * enc.min_m + 32768.0 * step_cm};
  return imp;
}

std::vector<std::uint16_t> encode_heightmap(const mesh::Heightfield& heights, const HeightEncoding& enc) {
  const int w = heights.width(), h = heights.height();
  std::vector<std::uint16_t> v(std::size_t(w) * std::size_t(h));
  for (int r = 0; r < h; ++r) {
    auto src = heights.row(mesh::grid_row(r, h));
    for (int c = 0; c < w; ++c) v[std::size_t(r) * std::size_t(w) + std::size_t(c)] = enc.encode(src[std::size_t(c)]);
  }
  return v;
}

LandscapeSurface::LandscapeSurface(const mesh::Heightfield& heights, const HeightEncoding& encoding,
                                   const LandscapeImport& import)
    : import_(import),
      width_(heights.width()),
      height_(heights.height()),
      values_(encode_heightmap(heights, encoding)) {}

double LandscapeSurface::z(double x, double y) const {
  // In UE's frame: centimetres, Y south, then landscape samples.
  const double fx = std::clamp((100.0 * x - import_.location_cm[0]) / import_.scale[0], 0.0, double(width_ - 1));
  const double fy = std::clamp((-100.0 * y - import_.location_cm[1]) / import_.scale[1], 0.0, double(height_ - 1));
  const int X = std::min(int(fx), width_ - 2), Y = std::min(int(fy), height_ - 2);
  const double u = fx - X, v = fy - Y;
  auto cm = [&](int i, int j) {
    return import_.location_cm[2] + (double(values_[std::size_t(j) * std::size_t(width_) + std::size_t(i)]) - 32768.0) *
                                        import_.scale[2] / 128.0;
  };
  const double z00 = cm(X, Y), z10 = cm(X + 1, Y), z01 = cm(X, Y + 1), z11 = cm(X + 1, Y + 1);
  // Triangles (00, 11, 10) where u >= v and (00, 01, 11) where v >= u.
  const double z_cm = u >= v ? z00 + u * (z10 - z00) + v * (z11 - z10) : z00 + v * (z01 - z00) + u * (z11 - z01);
  return z_cm / 100.0;
}

LandscapeTiling landscape_tiling(int width, int height, std::array<int, 2> tiles, const std::string& field) {
  auto union_ok = [&](int nx, int ny) {
    const int tw = width / nx, th = height / ny;
    return tw >= 2 && th >= 2 && landscape_layout(nx * tw, ny * th).has_value();
  };
  LandscapeTiling t{tiles[0], tiles[1], width / tiles[0], height / tiles[1]};
  if (union_ok(tiles[0], tiles[1])) return t;
  std::string ok;
  for (int n = 1; n <= 64; ++n)
    if (union_ok(n, n)) ok += (ok.empty() ? "" : ", ") + std::to_string(n);
  throw InputError(field + ": expected tile counts whose equal tiles cover a valid UE landscape size, got [" +
                   std::to_string(tiles[0]) + ", " + std::to_string(tiles[1]) + "] (tiles of " +
                   std::to_string(t.tile_width) + " x " + std::to_string(t.tile_height) + " cover " +
                   std::to_string(t.tile_width * tiles[0]) + " x " + std::to_string(t.tile_height * tiles[1]) +
                   "); square counts that work here: " + ok);
}

void write_landscape(OutputDir& out, const mesh::Heightfield& heights, const HeightEncoding& enc,
                     const std::vector<std::string>& layer_names, const std::vector<std::vector<std::uint8_t>>& layers,
                     const std::optional<LandscapeTiling>& tiling, const std::function<void(double)>& progress) {
  const int w = heights.width(), h = heights.height();
  const std::vector<std::uint16_t> values = encode_heightmap(heights, enc);
  // Every file is independent: encode them concurrently (the bytes never depend
  // on it). The layers are read north row first where they lie, not copied.
  const std::size_t per_tile = 1 + layers.size();
  const std::size_t total = 2 + layers.size() + (tiling ? std::size_t(tiling->nx * tiling->ny) * per_tile : 0);
  std::atomic<std::size_t> done{0};
  auto finished = [&] {
    const std::size_t d = ++done;
    if (progress) progress(double(d) / double(total));
  };
  tbb::task_group files;
  files.run([&] {
    out.write("landscape/heightmap.png", encode_png_gray16(w, h, values, PngContent::smooth));
    finished();
  });
  files.run([&] {  // little-endian 16-bit: the values' own bytes on a little-endian machine
    if constexpr (std::endian::native == std::endian::little) {
      out.write("landscape/heightmap.r16",
                std::span(reinterpret_cast<const std::uint8_t*>(values.data()), values.size() * 2));
    } else {
      std::vector<std::uint8_t> r16(values.size() * 2);
      for (std::size_t i = 0; i < values.size(); ++i)
        r16[2 * i] = std::uint8_t(values[i]), r16[2 * i + 1] = std::uint8_t(values[i] >> 8);
      out.write("landscape/heightmap.r16", r16);
    }
    finished();
  });
  for (std::size_t b = 0; b < layers.size(); ++b)
    files.run([&, b] {
      out.write("landscape/layers/" + layer_names[b] + ".png",
                encode_png_gray8_grid(w, h, layers[b], PngContent::ramps));
      finished();
    });

  if (tiling) {
    const int tw = tiling->tile_width, th = tiling->tile_height;
    for (int ty = 0; ty < tiling->ny; ++ty)
      for (int tx = 0; tx < tiling->nx; ++tx)
        files.run([&, tx, ty, tw, th] {  // tw, th by value: the tasks outlive this scope
          const std::string suffix = "_x" + std::to_string(tx) + "_y" + std::to_string(ty) + ".png";
          out.write("landscape/tiles/heightmap" + suffix,
                    encode_png_gray16(tw, th, crop(values, w, tx * tw, ty * th, tw, th), PngContent::smooth));
          finished();
          for (std::size_t b = 0; b < layers.size(); ++b) {
            out.write("landscape/tiles/" + layer_names[b] + suffix,
                      encode_png_gray8(tw, th, crop(layers[b], w, tx * tw, ty * th, tw, th, h), PngContent::ramps));
            finished();
          }
        });
  }
  files.wait();
}

Heightmap16Reader::Heightmap16Reader(const std::string& path) : path_(path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".r16" || ext == ".R16" || ext == ".raw" || ext == ".RAW") {
    // Before opening: a FIFO would block the open itself.
    if (const std::string odd = irregular_file(path); !odd.empty())
      throw InputError(path + ": expected a regular file, got " + odd);
    raw_ = std::make_unique<std::ifstream>(path, std::ios::binary | std::ios::ate);
    if (!*raw_) throw InputError(path + ": cannot open for reading");
    const auto bytes = std::uint64_t(raw_->tellg());
    raw_->seekg(0);
    const std::uint64_t n = bytes / 2;
    const auto side = std::uint64_t(std::llround(std::sqrt(double(n))));
    if (bytes % 2 || side * side != n || side < 2)
      throw InputError(path + ": expected a square 16-bit little-endian .r16 heightmap, got " + std::to_string(bytes) +
                       " bytes");
    width_ = height_ = int(side);
    return;
  }
  png_ = std::make_unique<PngRowReader>(path);
  if (png_->channels() != 1 || png_->bit_depth() != 16 || png_->indexed())
    throw InputError(path + ": expected a 16-bit grayscale PNG, got " + std::to_string(png_->bit_depth()) +
                     "-bit with " + std::to_string(png_->channels()) + " channel(s)");
  width_ = png_->width();
  height_ = png_->height();
}

Heightmap16Reader::~Heightmap16Reader() = default;

void Heightmap16Reader::read_row(std::uint16_t* out) {
  if (png_) return png_->read_row(out);
  std::vector<unsigned char> bytes(2 * std::size_t(width_));
  if (!raw_->read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size())))
    throw InputError(path_ + ": could not read the whole .r16 file");
  for (int i = 0; i < width_; ++i)
    out[i] = std::uint16_t(bytes[2 * std::size_t(i)] | (bytes[2 * std::size_t(i) + 1] << 8));
}

mesh::Image16 read_heightmap16(const std::string& path) {
  Heightmap16Reader reader(path);
  mesh::Image16 r;
  r.width = reader.width();
  r.height = reader.height();
  r.values.resize(std::size_t(r.width) * std::size_t(r.height));
  for (int y = 0; y < r.height; ++y) reader.read_row(r.values.data() + std::size_t(y) * std::size_t(r.width));
  return r;
}

}  // namespace worldsmith::exporters
