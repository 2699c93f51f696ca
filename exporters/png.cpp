#include "exporters/png.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>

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

std::vector<std::uint8_t> encode(int width, int height, int color_type, int depth, const std::uint8_t* rows,
                                 std::size_t row_bytes) {
  std::vector<std::uint8_t> out;
  ErrorState st;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &st, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) throw std::runtime_error("libpng: out of memory");
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error(std::string("libpng: ") + st.message);
  }
  png_set_write_fn(png, &out, append, flush);
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), depth, color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 4);  // files a little larger than level 6, written twice as fast
  png_write_info(png, info);
  if (depth == 16) png_set_swap(png);  // our samples are little-endian, PNG's are big-endian
  for (int y = 0; y < height; ++y) png_write_row(png, rows + std::size_t(y) * row_bytes);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

}  // namespace

std::vector<std::uint8_t> encode_png_gray16(int width, int height, std::span<const std::uint16_t> values) {
  return encode(width, height, PNG_COLOR_TYPE_GRAY, 16, reinterpret_cast<const std::uint8_t*>(values.data()),
                std::size_t(width) * 2);
}
std::vector<std::uint8_t> encode_png_gray8(int width, int height, std::span<const std::uint8_t> values) {
  return encode(width, height, PNG_COLOR_TYPE_GRAY, 8, values.data(), std::size_t(width));
}
std::vector<std::uint8_t> encode_png_rgb8(int width, int height, std::span<const std::uint8_t> rgb) {
  return encode(width, height, PNG_COLOR_TYPE_RGB, 8, rgb.data(), std::size_t(width) * 3);
}

Image read_png(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), std::fclose);
  if (!f) throw InputError(path + ": cannot open for reading (" + std::strerror(errno) + ")");
  std::uint8_t sig[8];
  if (std::fread(sig, 1, 8, f.get()) != 8 || png_sig_cmp(sig, 0, 8))
    throw InputError(path + ": expected a PNG file, got something else");
  ErrorState st;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &st, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) throw std::runtime_error("libpng: out of memory");
  Image img;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(path + ": corrupt PNG (" + st.message + ")");
  }
  png_init_io(png, f.get());
  png_set_sig_bytes(png, 8);
  png_set_user_limits(png, 1 << 16, 1 << 16);
  png_read_info(png, info);
  const int ct = png_get_color_type(png, info);
  int depth = png_get_bit_depth(png, info);
  img.width = int(png_get_image_width(png, info));
  img.height = int(png_get_image_height(png, info));
  img.indexed = ct == PNG_COLOR_TYPE_PALETTE;
  if (ct == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (img.indexed && depth < 8) png_set_packing(png);
  if (depth == 16) png_set_swap(png);
  png_read_update_info(png, info);
  depth = png_get_bit_depth(png, info);
  img.channels = png_get_channels(png, info);
  img.bit_depth = depth;
  const std::size_t row_bytes = png_get_rowbytes(png, info);
  const std::size_t row_values = std::size_t(img.width) * std::size_t(img.channels);
  img.values.resize(row_values * std::size_t(img.height));
  if (depth == 16) {  // rows decode straight into the values (already swapped to little-endian)
    for (int y = 0; y < img.height; ++y) png_read_row(png, reinterpret_cast<png_bytep>(img.values.data() + std::size_t(y) * row_values), nullptr);
  } else {
    std::vector<std::uint8_t> raw(row_bytes);
    for (int y = 0; y < img.height; ++y) {
      png_read_row(png, raw.data(), nullptr);
      for (std::size_t x = 0; x < row_values; ++x) img.values[std::size_t(y) * row_values + x] = raw[x];
    }
  }
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return img;
}

}  // namespace worldsmith::exporters
