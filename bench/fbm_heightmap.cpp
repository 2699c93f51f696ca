// Writes the benchmark heightmap (bench/fbm.h) as a SIZE x SIZE 16-bit PNG;
// mesh it with --z-range 0 1000 for 1000 m of relief.
#include <cstdio>
#include <string>

#include "bench/fbm.h"
#include "exporters/files.h"
#include "exporters/png.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s SIZE OUT.png\n", argv[0]);
    return 2;
  }
  const int size = std::stoi(argv[1]);
  const auto png = worldsmith::exporters::encode_png_gray16(size, size, worldsmith::bench::fbm_heightmap16(size));
  worldsmith::exporters::write_file_atomic(argv[2], png);
  return 0;
}
