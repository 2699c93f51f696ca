#include "exporters/png.h"

#include <fcntl.h>
#include <png.h>
#include <zlib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <memory>
#include <optional>

#include "exporters/input_file.h"
#include "mesh/image.h"
#include "mesh/error.h"

namespace worldsmith::exporters {
namespace {

struct ErrorState {
  char message[256] = "corrupt PNG";
};

void on_error(png_structp png, png_const_charp msg) {
  auto* st = static_cast<ErrorState*>(png_get_error_ptr(png));
  std::snprintf(st->message, sizeof st->message, "%s", msg);
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}

void append(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void flush(png_structp) {}

// A PNG's row filter (libpng's PNG_FILTER_* bits: one fixed, or several for
// its adaptive choice per row) and zlib strategy (none: libpng's, Z_FILTERED
// for filtered rows); level 4 throughout, files a little larger than level
// 6's, written twice as fast.
struct Compression {
  int filters = PNG_ALL_FILTERS;
  std::optional<int> strategy;
};

// Bytes of one row of samples (8-bit or 16-bit gray, or RGB), before its filter byte.
std::size_t row_bytes_of(int width, int color_type, int depth) {
  return std::size_t(width) * (color_type == PNG_COLOR_TYPE_RGB ? 3 : 1) * std::size_t(depth / 8);
}

// row(y): the bytes of image row y (top first), valid until the next call.
template <class Row>
std::vector<std::uint8_t> encode_with(int width, int height, int color_type, int depth, Compression c, Row row) {
  std::vector<std::uint8_t> out;
  ErrorState st;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &st, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) throw std::runtime_error("libpng: out of memory");
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error(std::string("libpng: ") + st.message);
  }
  // Room for the stored size (deflate and the chunks add well under 1 %), so
  // the bytes are never copied to a larger buffer: the pages never written to
  // are never resident.
  const std::size_t raw = (row_bytes_of(width, color_type, depth) + 1) * std::size_t(height);
  out.reserve(raw + raw / 64 + 4096);
  png_set_write_fn(png, &out, append, flush);
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), depth, color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 4);
  if (c.strategy) png_set_compression_strategy(png, *c.strategy);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, c.filters);
  png_write_info(png, info);
  if (depth == 16) png_set_swap(png);  // our samples are little-endian, PNG's are big-endian
  for (int y = 0; y < height; ++y) png_write_row(png, row(y));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

// Of `candidates` (one filter each), the one that packs sample bands of the
// image's rows smallest, the first of equals: bands of 64 rows, each as an
// image of its own (shorter ones favour the filters that need no row above),
// one in the middle of each of two to eight equal slices of the image (one
// per 1024 rows; a small image: all its rows). Decided by the rows alone, so
// the same rows give the same file.
template <class Row>
int best_filter(int width, int height, int color_type, int depth, Row& row, std::initializer_list<int> candidates) {
  constexpr int kBand = 64;
  const std::size_t row_bytes = row_bytes_of(width, color_type, depth);
  const bool whole = height <= 4 * kBand;
  const int band = std::min(height, kBand),
            bands = whole ? (height + band - 1) / band : std::clamp(height / 1024, 2, 8);
  std::vector<std::uint8_t> sample(std::size_t(band) * row_bytes);
  std::vector<std::size_t> size(candidates.size(), 0);
  for (int b = 0; b < bands; ++b) {
    const int first = whole ? b * band : int(std::int64_t(height) * (2 * b + 1) / (2 * bands)) - band / 2;
    const int n = std::min(band, height - first);
    for (int r = 0; r < n; ++r) std::memcpy(sample.data() + std::size_t(r) * row_bytes, row(first + r), row_bytes);
    std::size_t c = 0;
    for (int filter : candidates)
      size[c++] += encode_with(width, n, color_type, depth, {filter, std::nullopt}, [&](int y) {
                     return sample.data() + std::size_t(y) * row_bytes;
                   }).size();
  }
  return candidates.begin()[std::min_element(size.begin(), size.end()) - size.begin()];
}

template <class Row>
std::vector<std::uint8_t> encode(int width, int height, int color_type, int depth, PngContent content, Row row) {
  Compression c;
  switch (content) {
    case PngContent::picture:
      break;
    case PngContent::smooth:  // Up for our worlds' dense heightmaps (3-12 % smaller), Paeth for a 30 m DEM (6 %)
      c.filters = best_filter(width, height, color_type, depth, row, {PNG_FILTER_UP, PNG_FILTER_PAETH});
      break;
    case PngContent::ramps:  // Sub at 1 m and 0.25 m samples, Paeth or Sub at 0.125 m
      c.filters = best_filter(width, height, color_type, depth, row, {PNG_FILTER_SUB, PNG_FILTER_UP, PNG_FILTER_PAETH});
      break;
    case PngContent::levels:
      c.filters = PNG_FILTER_NONE;
      break;
    case PngContent::binary:
      c = {PNG_FILTER_NONE, Z_RLE};
      break;
    case PngContent::noisy:
      c = {PNG_FILTER_PAETH, Z_RLE};
      break;
  }
  return encode_with(width, height, color_type, depth, c, row);
}

// Rows of an array in image order, or turned north row first from grid order.
auto rows_of(const void* data, std::size_t row_bytes) {
  return [=](int y) { return static_cast<const std::uint8_t*>(data) + std::size_t(y) * row_bytes; };
}
auto grid_rows_of(const void* data, std::size_t row_bytes, int height) {
  return [=](int y) {
    return static_cast<const std::uint8_t*>(data) + std::size_t(mesh::grid_row(y, height)) * row_bytes;
  };
}

}  // namespace

std::vector<std::uint8_t> encode_png_gray16(int width, int height, std::span<const std::uint16_t> values,
                                            PngContent content) {
  return encode(width, height, PNG_COLOR_TYPE_GRAY, 16, content, rows_of(values.data(), std::size_t(width) * 2));
}
std::vector<std::uint8_t> encode_png_gray8(int width, int height, std::span<const std::uint8_t> values,
                                           PngContent content) {
  return encode(width, height, PNG_COLOR_TYPE_GRAY, 8, content, rows_of(values.data(), std::size_t(width)));
}
std::vector<std::uint8_t> encode_png_rgb8(int width, int height, std::span<const std::uint8_t> rgb,
                                          PngContent content) {
  return encode(width, height, PNG_COLOR_TYPE_RGB, 8, content, rows_of(rgb.data(), std::size_t(width) * 3));
}
std::vector<std::uint8_t> encode_png_gray16_grid(int width, int height, std::span<const std::uint16_t> grid,
                                                 PngContent content) {
  return encode(width, height, PNG_COLOR_TYPE_GRAY, 16, content,
                grid_rows_of(grid.data(), std::size_t(width) * 2, height));
}
std::vector<std::uint8_t> encode_png_gray8_grid(int width, int height, std::span<const std::uint8_t> grid,
                                                PngContent content) {
  return encode(width, height, PNG_COLOR_TYPE_GRAY, 8, content, grid_rows_of(grid.data(), std::size_t(width), height));
}
std::vector<std::uint8_t> encode_png_rgb8_rows(int width, int height,
                                               const std::function<const std::uint8_t*(int y)>& row,
                                               PngContent content) {
  return encode(width, height, PNG_COLOR_TYPE_RGB, 8, content, row);
}
std::vector<std::uint8_t> encode_png_gray16_rows(int width, int height,
                                                 const std::function<const std::uint16_t*(int y)>& row,
                                                 PngContent content) {
  return encode(width, height, PNG_COLOR_TYPE_GRAY, 16, content,
                [&](int y) { return reinterpret_cast<const std::uint8_t*>(row(y)); });
}

struct PngRowReader::State {
  std::unique_ptr<FILE, int (*)(FILE*)> file{nullptr, std::fclose};
  png_structp png = nullptr;
  png_infop info = nullptr;
  ErrorState error;
  std::string path;
  std::vector<std::uint8_t> raw;    // one decoded row
  std::vector<std::uint8_t> whole;  // an interlaced image, decoded at once
  std::vector<png_bytep> rows;
  int next_row = 0;
  bool interlaced = false;
  ~State() {
    if (png) png_destroy_read_struct(&png, &info, nullptr);
  }
};

namespace {

// Bytes of compressed image data (the IDAT chunks' lengths), found by walking
// the chunk headers; 0 if the chunk structure is broken (libpng says how).
std::uint64_t idat_bytes(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), std::fclose);
  if (!f || std::fseek(f.get(), 8, SEEK_SET) != 0) return 0;
  std::uint64_t total = 0;
  for (unsigned char head[8]; std::fread(head, 1, 8, f.get()) == 8;) {
    const std::uint32_t length =
        std::uint32_t(head[0]) << 24 | std::uint32_t(head[1]) << 16 | std::uint32_t(head[2]) << 8 | head[3];
    if (std::memcmp(head + 4, "IDAT", 4) == 0) total += length;
    if (std::memcmp(head + 4, "IEND", 4) == 0 || length > 0x7fffffffu ||
        std::fseek(f.get(), long(length) + 4, SEEK_CUR) != 0)
      break;
  }
  return total;
}

}  // namespace

PngRowReader::PngRowReader(const std::string& path) : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.path = path;
  // Not blocking on a FIFO: opened without waiting for a writer, then refused unless a regular file.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw InputError(path + ": cannot open for reading (" + std::strerror(errno) + ")");
  if (const std::string kind = irregular_file(fd); !kind.empty()) {
    ::close(fd);
    throw InputError(path + ": expected a regular file, got " + kind);
  }
  s.file.reset(::fdopen(fd, "rb"));
  if (!s.file) {
    ::close(fd);
    throw InputError(path + ": cannot open for reading (" + std::strerror(errno) + ")");
  }
  std::uint8_t sig[8];
  if (std::fread(sig, 1, 8, s.file.get()) != 8 || png_sig_cmp(sig, 0, 8))
    throw InputError(path + ": expected a PNG file, got something else");
  s.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &s.error, on_error, on_warning);
  s.info = s.png ? png_create_info_struct(s.png) : nullptr;
  if (!s.info) throw std::runtime_error("libpng: out of memory");
  if (setjmp(png_jmpbuf(s.png))) throw InputError(path + ": corrupt PNG (" + s.error.message + ")");
  png_init_io(s.png, s.file.get());
  png_set_sig_bytes(s.png, 8);
  png_set_user_limits(s.png, 1 << 16, 1 << 16);
  png_read_info(s.png, s.info);
  const int ct = png_get_color_type(s.png, s.info);
  const int depth = png_get_bit_depth(s.png, s.info);
  const bool interlaced = png_get_interlace_type(s.png, s.info) != PNG_INTERLACE_NONE;
  // A header may claim any size up to the limit above; the rows must be in the file. Deflate packs at most
  // 1032 bytes into one, so a claim its compressed data cannot hold is refused before a row is allocated.
  {
    const std::uint64_t w = png_get_image_width(s.png, s.info), h = png_get_image_height(s.png, s.info);
    const std::uint64_t raw = h * (1 + (w * png_get_channels(s.png, s.info) * std::uint64_t(depth) + 7) / 8);
    const std::uint64_t packed = idat_bytes(path);
    if (raw > 1032 * packed + 1024)
      throw InputError(path + ": corrupt PNG (the header claims " + std::to_string(w) + " x " + std::to_string(h) +
                       " pixels, " + std::to_string(raw) + " bytes of rows, but the file has " +
                       std::to_string(packed) + " bytes of compressed image data, which inflate to at most " +
                       std::to_string(1032 * packed) + ")");
  }
  if (interlaced) png_set_interlace_handling(s.png);
  indexed_ = ct == PNG_COLOR_TYPE_PALETTE;
  if (ct == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(s.png);
  if (indexed_ && depth < 8) png_set_packing(s.png);
  if (depth == 16) png_set_swap(s.png);
  png_read_update_info(s.png, s.info);
  width_ = int(png_get_image_width(s.png, s.info));
  height_ = int(png_get_image_height(s.png, s.info));
  channels_ = png_get_channels(s.png, s.info);
  bit_depth_ = png_get_bit_depth(s.png, s.info);
  const std::size_t row_bytes = png_get_rowbytes(s.png, s.info);
  s.raw.resize(row_bytes);
  s.interlaced = interlaced;
}

PngRowReader::~PngRowReader() = default;

void PngRowReader::read_row(std::uint16_t* out) {
  State& s = *state_;
  if (setjmp(png_jmpbuf(s.png))) throw InputError(s.path + ": corrupt PNG (" + s.error.message + ")");
  const std::size_t n = std::size_t(width_) * std::size_t(channels_);
  if (s.interlaced &&
      s.rows.empty()) {  // rows only exist once every pass is in: decoded at the first row, not with the header
    const std::size_t row_bytes = s.raw.size();
    s.whole.resize(row_bytes * std::size_t(height_));
    s.rows.resize(static_cast<std::size_t>(height_));  // in State: nothing of this frame is skipped by libpng's longjmp
    for (int y = 0; y < height_; ++y) s.rows[std::size_t(y)] = s.whole.data() + std::size_t(y) * row_bytes;
    png_read_image(s.png, s.rows.data());
  }
  if (s.interlaced) {
    const std::uint8_t* row = s.whole.data() + std::size_t(s.next_row++) * s.raw.size();
    if (bit_depth_ == 16)
      std::memcpy(out, row, n * 2);
    else
      for (std::size_t x = 0; x < n; ++x) out[x] = row[x];
  } else if (bit_depth_ == 16) {  // straight into the caller's row, already little-endian
    png_read_row(s.png, reinterpret_cast<png_bytep>(out), nullptr);
  } else {
    png_read_row(s.png, s.raw.data(), nullptr);
    for (std::size_t x = 0; x < n; ++x) out[x] = s.raw[x];
  }
}

Image read_png(const std::string& path) {
  PngRowReader reader(path);
  Image img;
  img.width = reader.width();
  img.height = reader.height();
  img.channels = reader.channels();
  img.bit_depth = reader.bit_depth();
  img.indexed = reader.indexed();
  const std::size_t row = std::size_t(img.width) * std::size_t(img.channels);
  img.values.resize(row * std::size_t(img.height));
  for (int y = 0; y < img.height; ++y) reader.read_row(img.values.data() + std::size_t(y) * row);
  return img;
}

}  // namespace worldsmith::exporters
