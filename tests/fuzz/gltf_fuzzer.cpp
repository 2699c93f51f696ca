// libFuzzer target for the glTF reader (and the mesh checks on what it reads):
// any bytes either read or are refused with InputError; nothing else may happen.
// Built with -DWORLDSMITH_FUZZ=ON and clang (see tests/fuzz/README.md).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "exporters/gltf.h"
#include "mesh/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto prims = worldsmith::exporters::read_gltf(std::string_view(reinterpret_cast<const char*>(data), size),
                                                        "fuzz.glb", "/nonexistent");
    std::size_t n = 0;
    for (const auto& p : prims) n += p.data.indices.size();
    (void)n;
  } catch (const worldsmith::InputError&) {
  }
  return 0;
}
