#include "pipeline/mesh_command.h"

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "exporters/files.h"
#include "exporters/input_file.h"
#include "exporters/landscape.h"
#include "mesh/error.h"
#include "mesh/image.h"
#include "mesh/terrain_mesh.h"
#include "pipeline/terrain_meshes.h"
#include "worldsmith_version.h"

namespace worldsmith::pipeline {

namespace fs = std::filesystem;

// The grid of metres (4 bytes a sample) and at least as much again while meshing: the least a heightmap
// needs before its meshes' own size (a 4097 x 4097 one meshed to 0.7 triangles a sample peaked at 77 bytes).
constexpr double kMeshBytesPerSample = 8.0;

void run_mesh_command(const MeshCommand& c, Log& log) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!std::isfinite(c.z_min) || !std::isfinite(c.z_max) || !(c.z_max > c.z_min))
    throw InputError("--z-range: expected MIN MAX with MIN < MAX, got " + std::to_string(c.z_min) + " " +
                     std::to_string(c.z_max));
  if (!positive(c.spacing))
    throw InputError("--spacing: expected a positive number of metres, got " + std::to_string(c.spacing));
  if (c.max_error && !positive(*c.max_error))
    throw InputError("--max-error: expected a positive number of metres, got " + std::to_string(*c.max_error));
  for (double e : c.lods)
    if (!positive(e)) throw InputError("--lods: expected positive errors in metres, got " + std::to_string(e));
  if (c.out.empty() || fs::path(c.out).extension() != ".glb")
    throw InputError("-o: expected a .glb file name, got '" + c.out + "'");
  if (fs::is_directory(c.out)) throw InputError("-o: " + c.out + " is a directory");
  if (!fs::path(c.out).parent_path().empty() && !fs::is_directory(fs::path(c.out).parent_path()))
    throw InputError("-o: directory " + fs::path(c.out).parent_path().string() + " does not exist");

  if (const std::string kind = exporters::irregular_file(c.heightmap); !kind.empty())
    throw InputError(c.heightmap + ": expected a regular file, got " + kind);

  exporters::Heightmap16Reader reader(c.heightmap);  // the header only
  const int width = reader.width(), height = reader.height();
  if (width < 2 || height < 2) throw InputError(c.heightmap + ": a heightmap needs at least 2 x 2 samples");
  // The grid is allocated before the first row is read: refuse a size this machine cannot hold.
  const double samples = double(width) * double(height);
  const double phys = double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGESIZE));
  if (samples * kMeshBytesPerSample > 0.8 * phys) {
    char text[200];
    std::snprintf(text, sizeof text, ": %d x %d samples need about %.3g GB to mesh; this machine has %.3g GB", width,
                  height, samples * kMeshBytesPerSample / 1e9, phys / 1e9);
    throw InputError(c.heightmap + text);
  }
  mesh::Heightfield field(width, height, c.spacing, 0.0, 0.0);

  // The image is decoded on its own thread while the first tiles (north
  // first, as the rows arrive) are already being meshed.
  std::mutex mutex;
  std::condition_variable rows_arrived;
  int rows_in = 0;
  std::exception_ptr read_failure;
  std::jthread decoder([&] {
    try {
      std::vector<std::uint16_t> row(static_cast<std::size_t>(width));
      for (int r = 0; r < height; ++r) {
        reader.read_row(row.data());
        auto dst = field.row(mesh::grid_row(r, height));
        for (int i = 0; i < width; ++i)
          dst[std::size_t(i)] = exporters::heightmap_metres(row[std::size_t(i)], c.z_min, c.z_max);
        if (r % 32 == 31 || r == height - 1) {
          std::lock_guard lock(mutex);
          rows_in = r + 1;
          rows_arrived.notify_all();
        }
      }
    } catch (...) {
      std::lock_guard lock(mutex);
      read_failure = std::current_exception();
      rows_arrived.notify_all();
    }
  });
  const mesh::AwaitSamples await = [&](const mesh::Rect& rect) {
    std::unique_lock lock(mutex);
    rows_arrived.wait(lock, [&] { return read_failure || rows_in >= height - rect.y0; });
    if (read_failure)
      throw std::runtime_error("the heightmap could not be read");  // the reader's own error is rethrown below
  };

  const auto tiling = mesh::mesh_tiling(field.width(), field.height(), c.tile > 0 ? c.tile : 512);
  if (c.max_triangles && *c.max_triangles < std::size_t(2 * tiling.nx * tiling.ny))
    throw InputError("--max-triangles " + std::to_string(*c.max_triangles) +
                     " is impossible: the coarsest mesh of these " + std::to_string(tiling.nx * tiling.ny) +
                     " tiles has " + std::to_string(2 * tiling.nx * tiling.ny) + " triangles");
  TerrainMeshOptions options;
  options.lods.push_back({c.max_error, c.max_triangles});
  for (double e : c.lods) options.lods.push_back({e, std::nullopt});
  options.tile_quads = tiling.tile_quads;
  options.skirt_depth = c.skirt;
  options.draco = c.draco;

  log.stage_begin("mesh");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<MeshedLod> lods;
  try {
    lods = build_terrain_meshes(
        field, options, std::string("worldsmith ") + WORLDSMITH_VERSION, [&](double f) { log.progress(f); }, await);
  } catch (...) {
    decoder.join();
    if (read_failure) std::rethrow_exception(read_failure);
    throw;
  }
  decoder.join();
  if (read_failure) std::rethrow_exception(read_failure);
  log.stage_end(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());

  const fs::path out(c.out);
  for (std::size_t k = 0; k < lods.size(); ++k) {
    const fs::path file =
        k == 0 ? out : out.parent_path() / (out.stem().string() + "_lod" + std::to_string(k) + ".glb");
    const std::string& bytes = lods[k].glb.bytes;
    exporters::write_file_atomic(file.string(), bytes);
    std::printf("%s: LOD%zu, %zu triangles, max error %.4f m (bound %.4f m), %zu bytes\n", file.string().c_str(), k,
                lods[k].glb.triangles, lods[k].glb.max_error, lods[k].glb.error_bound, lods[k].glb.bytes.size());
  }
}

}  // namespace worldsmith::pipeline
