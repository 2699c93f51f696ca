#include "pipeline/tile_jobs.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <zlib.h>

#include "exporters/files.h"
#include "exporters/landscape.h"
#include "mesh/error.h"
#include "pipeline/terrain_meshes.h"
#include "terrain/erosion.h"

namespace worldsmith::pipeline {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

namespace {

const char* scope_name(StageScope s) {
  switch (s) {
    case StageScope::global:
      return "global";
    case StageScope::tile:
      return "tile";
    default:
      return "merge";
  }
}

std::string jobs_path(const std::string& dir, const std::string& relative) { return dir + "/jobs/" + relative; }
std::string tile_name(int n) { return "tiles/tile_" + std::to_string(n); }

// A file read whole, or nullopt when it is not there.
std::optional<std::string> read_if_there(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  return exporters::read_file_bytes(path);
}

ojson parse_record(const std::string& path, const std::string& text, const char* format) {
  ojson j = ojson::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != format)
    throw InputError(path + ": not a " + std::string(format) + " file");
  return j;
}

// The raw arrays the jobs hand on: native little-endian, after a magic and a small header.
class Writer {
 public:
  explicit Writer(const char (&magic)[9]) { bytes_.append(magic, 8); }
  template <class T>
  void put(const T* v, std::size_t n) {
    bytes_.append(reinterpret_cast<const char*>(v), n * sizeof(T));
  }
  void put_int(std::int32_t v) { put(&v, 1); }
  // `raw` deflated (zlib, level 1), after its size and the deflated size.
  void put_deflated(const std::vector<std::uint8_t>& raw) {
    uLongf packed = compressBound(uLong(raw.size()));
    std::vector<std::uint8_t> z(packed);
    if (compress2(z.data(), &packed, raw.data(), uLong(raw.size()), 1) != Z_OK)
      throw std::runtime_error("zlib: cannot deflate a tile's weights");
    const std::uint64_t sizes[2] = {raw.size(), packed};
    put(sizes, 2);
    put(z.data(), std::size_t(packed));
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(std::string path, const std::string& bytes, const char (&magic)[9]) : path_(std::move(path)), bytes_(bytes) {
    if (bytes_.size() < 8 || std::memcmp(bytes_.data(), magic, 8) != 0) throw InputError(path_ + ": not ours");
    at_ = 8;
  }
  template <class T>
  void get(T* v, std::size_t n) {
    if (bytes_.size() - at_ < n * sizeof(T)) throw InputError(path_ + ": truncated");
    std::memcpy(v, bytes_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
  }
  std::int32_t get_int() {
    std::int32_t v;
    get(&v, 1);
    return v;
  }
  // What put_deflated wrote, which must inflate to raw.size() bytes.
  void get_inflated(std::vector<std::uint8_t>& raw) {
    std::uint64_t sizes[2];
    get(sizes, 2);
    if (sizes[0] != raw.size() || sizes[1] > bytes_.size() - at_) throw InputError(path_ + ": not the size it says");
    uLongf n = uLongf(raw.size());
    if (uncompress(raw.data(), &n, reinterpret_cast<const Bytef*>(bytes_.data() + at_), uLong(sizes[1])) != Z_OK ||
        n != raw.size())
      throw InputError(path_ + ": damaged (its weights do not inflate)");
    at_ += std::size_t(sizes[1]);
  }
  void expect_end() const {
    if (at_ != bytes_.size()) throw InputError(path_ + ": longer than its header says");
  }

 private:
  std::string path_;
  const std::string& bytes_;
  std::size_t at_ = 0;
};

constexpr char kCoarseMagic[9] = "WSCOARS2";  // 2: with the restricted heights and drainage
constexpr char kTileMagic[9] = "WSTILE02";    // 2: the weights deflated
constexpr const char* kTileFormat = "worldsmith tile result 2";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A job's stage has ended: its seconds go to the log and to its record.
void end_stage(Log& log, ojson& stages, const char* name, double seconds) {
  stages.push_back({{"name", name}, {"seconds", seconds}});
  log.stage_end(seconds);
}

// A rectangle grown by `by` samples, clipped to the world.
mesh::Rect grown(const mesh::Rect& r, int by, int width, int height) {
  return {std::max(0, r.x0 - by), std::max(0, r.y0 - by), std::min(width, r.x1 + by), std::min(height, r.y1 + by)};
}

// The build's terrain tiles that meet `rect`, clipped to it, to run in parallel.
std::vector<mesh::Rect> pieces_of(const mesh::Rect& rect, int width, int height) {
  std::vector<mesh::Rect> out;
  for (const auto& t : mesh::tile_grid(width, height, 256)) {
    const mesh::Rect c{std::max(rect.x0, t.core.x0), std::max(rect.y0, t.core.y0), std::min(rect.x1, t.core.x1),
                       std::min(rect.y1, t.core.y1)};
    if (!c.empty()) out.push_back(c);
  }
  return out;
}

struct GlobalResult {
  std::string coarse_sha256;  // empty without erosion
  ojson stages;
};

// The global job's record, when it is there and made from this plan.
std::optional<GlobalResult> current_global(const JobPlan& plan) {
  const std::string path = jobs_path(plan.dir, "global.json");
  const auto text = read_if_there(path);
  if (!text) return std::nullopt;
  const ojson j = parse_record(path, *text, "worldsmith global result 1");
  if (j.value("plan_sha256", "") != plan.sha256) return std::nullopt;
  GlobalResult g{j.value("coarse_erosion_sha256", ""), j.value("stages", ojson::array())};
  if (plan.spec.erosion) {
    const auto coarse = read_if_there(jobs_path(plan.dir, "coarse_erosion.bin"));
    if (!coarse || exporters::sha256_hex(*coarse) != g.coarse_sha256) return std::nullopt;
  }
  return g;
}

terrain::CoarseErosion read_coarse(const JobPlan& plan) {
  const std::string path = jobs_path(plan.dir, "coarse_erosion.bin");
  const std::string bytes = exporters::read_file_bytes(path);
  Reader r(path, bytes, kCoarseMagic);
  terrain::CoarseErosion c;
  c.factor = r.get_int(), c.width = r.get_int(), c.height = r.get_int();
  r.get(&c.cell, 1);
  if (c.factor < 1 || c.width < 1 || c.height < 1) throw InputError(path + ": a bad header");
  const std::size_t nodes = std::size_t(c.width) * std::size_t(c.height);
  const int with_area = r.get_int();
  if (with_area != 0 && with_area != 1) throw InputError(path + ": a bad header");
  for (auto* v : {&c.change, &c.blended, &c.log_area})
    if (v != &c.log_area || with_area) v->resize(nodes), r.get(v->data(), v->size());
  r.expect_end();
  return c;
}

GlobalResult require_global(const JobPlan& plan) {
  if (auto g = current_global(plan)) return *g;
  throw InputError(plan.dir + "/jobs/global.json: missing, or made for another plan; run the global job first (" +
                   "worldsmith run " + plan.dir + " --stage global)");
}

std::string describe_tiles(const JobPlan& plan, const std::vector<int>& tiles) {
  std::string s;
  for (std::size_t k = 0; k < tiles.size(); ++k) {
    if (k == 8) return s + " and " + std::to_string(tiles.size() - 8) + " more";
    const auto& c = plan.tiles[std::size_t(tiles[k])].core;
    s += (k ? ", " : "") + std::to_string(tiles[k]) + " (core [" + std::to_string(c[0]) + ", " + std::to_string(c[1]) +
         ", " + std::to_string(c[2]) + ", " + std::to_string(c[3]) + "])";
  }
  return s;
}

// The tiles' records (their .json): each is kept when it names this plan and
// this global result; the rest are missing or stale. The .bin files are not read.
struct TileRecords {
  std::vector<int> missing, stale;
  std::vector<ojson> current;  // per tile; null unless kept
};

TileRecords tile_records(const JobPlan& plan, const std::optional<GlobalResult>& global) {
  TileRecords r;
  r.current.resize(plan.tiles.size());
  for (const auto& t : plan.tiles) {
    const auto text = read_if_there(jobs_path(plan.dir, tile_name(t.index) + ".json"));
    if (!text) {
      r.missing.push_back(t.index);
      continue;
    }
    ojson j = ojson::parse(*text, nullptr, false);
    if (!j.is_discarded() && j.is_object() && j.value("format", "") == kTileFormat &&
        j.value("plan_sha256", "") == plan.sha256 && global &&
        j.value("coarse_erosion_sha256", "") == global->coarse_sha256)
      r.current[std::size_t(t.index)] = std::move(j);
    else
      r.stale.push_back(t.index);
  }
  return r;
}

// Whether a tile's .bin is still the one its record names.
bool bin_matches(const ojson& record, const std::string& bin) {
  return exporters::sha256_hex(bin) == record.value("bin_sha256", "");
}

[[noreturn]] void refuse_merge(const JobPlan& plan, const std::vector<int>& missing, const std::vector<int>& stale) {
  std::string why = plan.dir + "/jobs: cannot merge:";
  if (!missing.empty()) why += " tiles not done: " + describe_tiles(plan, missing) + ";";
  if (!stale.empty())
    why += " tiles made from another plan, spec or global result, or damaged: " + describe_tiles(plan, stale) + ";";
  throw InputError(why + " run those tile jobs again (worldsmith run " + plan.dir + " --tile N)");
}

}  // namespace

std::string tile_plan_json(const WorldSpec& spec, int tile_quads) {
  const auto layout = *exporters::landscape_layout(spec.width, spec.height);
  const int mesh_quads = spec.exports.meshes.tile_quads.value_or(
      default_tile_quads(layout.quads_per_section * layout.sections_per_component));
  if (tile_quads == 0) tile_quads = mesh_quads * std::max(1, 2048 / mesh_quads);
  if (tile_quads <= 0 || tile_quads % mesh_quads != 0)
    throw InputError("--tile-size: expected a positive multiple of the world's mesh tiles (" +
                     std::to_string(mesh_quads) + " quads), got " + std::to_string(tile_quads));
  const int halo = spec.erosion ? terrain::fine_halo(*spec.erosion) : 0;
  const int qx = spec.width - 1, qy = spec.height - 1;  // quads
  const int nx = (qx + tile_quads - 1) / tile_quads, ny = (qy + tile_quads - 1) / tile_quads;
  ojson j;
  j["format"] = "worldsmith tile plan 1";
  j["spec"] = "spec.json";
  j["source"] = spec.source;  // for messages
  // Its relative paths (assets, heightmaps) are relative to this folder.
  j["base_dir"] = fs::absolute(spec.base_dir).lexically_normal().string();
  j["spec_sha256"] = exporters::sha256_hex(spec.normalised_json);
  j["world"] = {{"samples", {spec.width, spec.height}}, {"spacing_m", spec.spacing}};
  j["tile_quads"] = tile_quads;
  j["mesh_tile_quads"] = mesh_quads;
  j["halo_samples"] = halo;
  j["grid"] = {nx, ny};
  ojson stages = ojson::array();
  for (const BuildStage& s : build_stages())
    if (s.runs(spec)) stages.push_back({{"name", s.name}, {"scope", scope_name(s.scope)}});
  j["stages"] = stages;
  // Tiles row by row from the south-west; a core holds its samples [x0, x1] x [y0, y1] (shared borders included).
  ojson tiles = ojson::array();
  for (int ty = 0; ty < ny; ++ty)
    for (int tx = 0; tx < nx; ++tx) {
      const int x0 = tx * tile_quads, y0 = ty * tile_quads;
      const int x1 = std::min(qx, x0 + tile_quads), y1 = std::min(qy, y0 + tile_quads);
      tiles.push_back(
          {{"index", ty * nx + tx},
           {"core", {x0, y0, x1, y1}},
           {"read",
            {std::max(0, x0 - halo), std::max(0, y0 - halo), std::min(qx, x1 + halo), std::min(qy, y1 + halo)}}});
    }
  j["tiles"] = tiles;
  // The jobs: the global one, an array of one job per tile (its index from
  // SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX), then the merge.
  j["jobs"] = {{"global", 1}, {"tile_array", nx * ny}, {"merge", 1}};
  return j.dump(1) + "\n";
}

void write_job_plan(const WorldSpec& spec, const std::string& dir, int tile_quads) {
  const std::string plan = tile_plan_json(spec, tile_quads);  // refused before anything is written
  exporters::OutputDir out(dir + "/jobs", exporters::OutputDir::Build{});
  out.write("spec.json", spec.normalised_json + "\n");
  out.write("plan.json", plan);
  out.remove_stale();
}

JobPlan read_job_plan(const std::string& dir) {
  const std::string path = jobs_path(dir, "plan.json");
  const auto text = read_if_there(path);
  if (!text) throw InputError(dir + ": no tile plan (jobs/plan.json); write one with worldsmith plan SPEC -o " + dir);
  const ojson j = parse_record(path, *text, "worldsmith tile plan 1");
  JobPlan plan;
  plan.dir = dir;
  plan.sha256 = exporters::sha256_hex(*text);
  try {
    const std::string spec_path = jobs_path(dir, j.at("spec").get<std::string>());
    plan.spec = parse_world_spec(exporters::read_file_bytes(spec_path), j.at("source").get<std::string>(),
                                 j.at("base_dir").get<std::string>());
    if (exporters::sha256_hex(plan.spec.normalised_json) != j.at("spec_sha256").get<std::string>())
      throw InputError(spec_path + ": changed since the plan was written");
    const int w = plan.spec.width, h = plan.spec.height;
    std::int64_t owned_samples = 0;
    for (const auto& t : j.at("tiles")) {
      auto& tile = plan.tiles.emplace_back();
      tile.index = t.at("index").get<int>();
      tile.core = t.at("core").get<std::vector<int>>();
      if (tile.index != int(plan.tiles.size()) - 1 || tile.core.size() != 4)
        throw InputError(path + ": /tiles/" + std::to_string(plan.tiles.size() - 1) + ": malformed");
      const auto& c = tile.core;  // a border sample belongs to the tile east or north of it
      if (c[0] < 0 || c[1] < 0 || c[0] >= c[2] || c[1] >= c[3] || c[2] > w - 1 || c[3] > h - 1)
        throw InputError(path + ": /tiles/" + std::to_string(tile.index) + "/core: outside the world");
      tile.owned = {c[0], c[1], c[2] == w - 1 ? w : c[2], c[3] == h - 1 ? h : c[3]};
      owned_samples += std::int64_t(tile.owned.width()) * tile.owned.height();
    }
    if (owned_samples != std::int64_t(w) * h) throw InputError(path + ": its tiles do not cover the world once");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": malformed (" + e.what() + ")");
  }
  return plan;
}

JobStatus job_status(const JobPlan& plan) {
  JobStatus s;
  const auto global = current_global(plan);
  s.global_done = global.has_value();
  TileRecords r = tile_records(plan, global);
  s.missing = std::move(r.missing), s.stale = std::move(r.stale);
  for (const auto& t : plan.tiles)
    if (const ojson& record = r.current[std::size_t(t.index)]; !record.is_null()) {
      const auto bin = read_if_there(jobs_path(plan.dir, tile_name(t.index) + ".bin"));
      if (!bin || !bin_matches(record, *bin)) s.stale.push_back(t.index);
    }
  std::sort(s.stale.begin(), s.stale.end());
  return s;
}

void run_global_job(const std::string& dir, Log& log) {
  const JobPlan plan = read_job_plan(dir);
  const WorldSpec& spec = plan.spec;
  ojson record{{"format", "worldsmith global result 1"}, {"plan_sha256", plan.sha256}};
  ojson stages = ojson::array();
  if (spec.erosion) {
    // The terrain in bands of rows, each restricted onto the coarse grid and
    // dropped; all at once for the Gaussian blend (a whole-world filter).
    const int w = spec.width, h = spec.height;
    const auto params = terrain_params(spec);
    const terrain::ErosionParams ep = erosion_params(spec);
    terrain::TerrainGenerator gen(params);
    terrain::CoarseGrid grid(w, h, spec.spacing, ep);
    const int band = spec.blend.mode == terrain::BlendMode::gaussian ? h : 256;
    double terrain_s = 0;
    auto t0 = std::chrono::steady_clock::now();
    log.stage_begin("terrain");
    for (int j0 = 0; j0 < h; j0 += band) {
      const auto b0 = std::chrono::steady_clock::now();
      const mesh::Rect window{0, j0, w, std::min(h, j0 + band)};
      terrain::Terrain t = gen.allocate(window);
      const auto pieces = pieces_of(window, w, h);
      tbb::parallel_for(std::size_t(0), pieces.size(), [&](std::size_t k) {
        gen.generate_tile(pieces[k], t, {0, j0});
      });
      gen.finish(t);
      terrain_s += seconds_since(b0);
      grid.add_rows(t.heights, t.layers, j0);
      log.progress(double(window.y1) / h);
    }
    end_stage(log, stages, "terrain", terrain_s);
    log.stage_begin("erosion: coarse grid");
    const auto c = grid.erode([&](double f) { log.progress(f); });
    Writer out(kCoarseMagic);
    out.put_int(c.factor), out.put_int(c.width), out.put_int(c.height);
    out.put(&c.cell, 1);
    out.put_int(c.log_area.empty() ? 0 : 1);
    for (const auto* v : {&c.change, &c.blended, &c.log_area}) out.put(v->data(), v->size());
    exporters::write_file_atomic(jobs_path(dir, "coarse_erosion.bin"), out.bytes());
    record["coarse_erosion_sha256"] = exporters::sha256_hex(out.bytes());
    end_stage(log, stages, "erosion: coarse grid", seconds_since(t0) - terrain_s);
  }
  record["stages"] = stages;
  exporters::write_file_atomic(jobs_path(dir, "global.json"), record.dump(1) + "\n");
}

void run_tile_job(const std::string& dir, int tile, Log& log) {
  const JobPlan plan = read_job_plan(dir);
  if (tile < 0 || tile >= int(plan.tiles.size()))
    throw InputError("--tile: " + std::to_string(tile) + " is not a tile of " + dir + "/jobs/plan.json (0 to " +
                     std::to_string(plan.tiles.size() - 1) + ")");
  const GlobalResult global = require_global(plan);
  const WorldSpec& spec = plan.spec;
  const int w = spec.width, h = spec.height;
  const mesh::Rect owned = plan.tiles[std::size_t(tile)].owned;
  const terrain::ErosionParams ep = erosion_params(spec);
  ojson stages = ojson::array();

  // The terrain of the tile and the halo its erosion reads, in arrays of
  // that window alone; all of the world for the Gaussian blend, a
  // whole-world filter.
  auto t0 = std::chrono::steady_clock::now();
  log.stage_begin("terrain");
  const auto params = terrain_params(spec);
  terrain::TerrainGenerator gen(params);
  const bool whole = spec.blend.mode == terrain::BlendMode::gaussian;
  const mesh::Rect window =
      whole ? mesh::Rect{0, 0, w, h} : grown(owned, spec.erosion ? terrain::fine_halo(ep) : 0, w, h);
  const std::array<int, 2> at{window.x0, window.y0};
  terrain::Terrain t = gen.allocate(window);
  const auto pieces = pieces_of(window, w, h);
  tbb::parallel_for(std::size_t(0), pieces.size(), [&](std::size_t k) { gen.generate_tile(pieces[k], t, at); });
  gen.finish(t);
  end_stage(log, stages, "terrain", seconds_since(t0));

  mesh::Heightfield eroded;
  if (spec.erosion) {
    t0 = std::chrono::steady_clock::now();
    log.stage_begin("erosion: full resolution");
    const terrain::CoarseErosion coarse = read_coarse(plan);
    eroded = t.heights;
    const auto parts = pieces_of(owned, w, h);
    tbb::parallel_for(std::size_t(0), parts.size(), [&](std::size_t k) {
      terrain::erode_fine(t.heights, parts[k], t.layers, ep, coarse, eroded, {at, w, h});
    });
    end_stage(log, stages, "erosion: full resolution", seconds_since(t0));
  }

  // The owned samples, row by row: blended heights, eroded heights, then each
  // biotope's weights, deflated (a big world's tiles are a third smaller: the
  // weights are 0 or 255 but in the blend bands, and deflate to about a tenth).
  Writer out(kTileMagic);
  for (int v : {owned.x0, owned.y0, owned.x1, owned.y1, int(t.layers.size()), spec.erosion ? 1 : 0}) out.put_int(v);
  const int ow = owned.width(), x0 = owned.x0 - at[0];
  for (int j = owned.y0; j < owned.y1; ++j) out.put(&t.heights.at(x0, j - at[1]), std::size_t(ow));
  if (spec.erosion)
    for (int j = owned.y0; j < owned.y1; ++j) out.put(&eroded.at(x0, j - at[1]), std::size_t(ow));
  {
    std::vector<std::uint8_t> weights;
    weights.reserve(t.layers.size() * std::size_t(ow) * std::size_t(owned.height()));
    for (const auto& layer : t.layers)
      for (int j = owned.y0; j < owned.y1; ++j) {
        const auto* row = layer.data() + std::size_t(j - at[1]) * std::size_t(window.width()) + std::size_t(x0);
        weights.insert(weights.end(), row, row + ow);
      }
    out.put_deflated(weights);
  }
  std::error_code ec;
  fs::create_directories(jobs_path(dir, "tiles"), ec);
  exporters::write_file_atomic(jobs_path(dir, tile_name(tile) + ".bin"), out.bytes());
  const ojson record{{"format", kTileFormat},
                     {"tile", tile},
                     {"plan_sha256", plan.sha256},
                     {"coarse_erosion_sha256", global.coarse_sha256},
                     {"bin_sha256", exporters::sha256_hex(out.bytes())},
                     {"stages", stages}};
  exporters::write_file_atomic(jobs_path(dir, tile_name(tile) + ".json"), record.dump(1) + "\n");
}

void merge_jobs(const std::string& dir, Log& log) {
  const JobPlan plan = read_job_plan(dir);
  const GlobalResult global = require_global(plan);
  const TileRecords records = tile_records(plan, global);
  if (!records.missing.empty() || !records.stale.empty()) {  // name the damaged ones too
    const JobStatus status = job_status(plan);
    refuse_merge(plan, status.missing, status.stale);
  }
  // Each tile's .bin read once: checked against its record, then into the world's arrays.
  const WorldSpec& spec = plan.spec;
  const int w = spec.width, h = spec.height;
  const std::size_t nb = spec.biotopes.size();
  JobResults r;
  r.terrain.heights = mesh::Heightfield(w, h, spec.spacing, spec.origin[0], spec.origin[1]);
  r.terrain.layers.assign(nb, std::vector<std::uint8_t>(r.terrain.heights.size()));
  if (spec.erosion) {
    r.blended = r.terrain.heights;
    r.coarse_erosion = read_coarse(plan);
  }
  std::vector<char> damaged(plan.tiles.size(), 0);
  tbb::parallel_for(std::size_t(0), plan.tiles.size(), [&](std::size_t k) {
    const auto& t = plan.tiles[k];
    const std::string path = jobs_path(dir, tile_name(t.index) + ".bin");
    const auto bytes = read_if_there(path);
    if (!bytes || !bin_matches(records.current[k], *bytes)) {
      damaged[k] = 1;
      return;
    }
    Reader in(path, *bytes, kTileMagic);
    const mesh::Rect o = t.owned;
    for (int v : {o.x0, o.y0, o.x1, o.y1, int(nb), spec.erosion ? 1 : 0})
      if (in.get_int() != v) throw InputError(path + ": not the tile its plan names");
    mesh::Heightfield& blended = spec.erosion ? r.blended : r.terrain.heights;
    for (int j = o.y0; j < o.y1; ++j) in.get(&blended.at(o.x0, j), std::size_t(o.width()));
    if (spec.erosion)
      for (int j = o.y0; j < o.y1; ++j) in.get(&r.terrain.heights.at(o.x0, j), std::size_t(o.width()));
    std::vector<std::uint8_t> weights(nb * std::size_t(o.width()) * std::size_t(o.height()));
    in.get_inflated(weights);
    const std::uint8_t* from = weights.data();
    for (auto& layer : r.terrain.layers)
      for (int j = o.y0; j < o.y1; ++j, from += o.width())
        std::copy_n(from, o.width(), layer.data() + std::size_t(j) * std::size_t(w) + std::size_t(o.x0));
    in.expect_end();
  });
  std::vector<int> stale;
  for (std::size_t k = 0; k < damaged.size(); ++k)
    if (damaged[k]) stale.push_back(int(k));
  if (!stale.empty()) refuse_merge(plan, {}, stale);

  std::map<std::string, double> seconds;  // per stage, over all jobs
  for (const auto& s : global.stages) seconds[s["name"]] += s["seconds"].get<double>();
  for (const auto& record : records.current)
    for (const auto& s : record.value("stages", ojson::array())) seconds[s["name"]] += s["seconds"].get<double>();
  for (const BuildStage& s : build_stages())
    if (s.runs(spec) && s.scope != StageScope::merge) r.stages.push_back({s.name, seconds[s.name]});
  BuildOptions options;
  options.out_dir = dir;
  build_world(spec, options, log, &r);
}

}  // namespace worldsmith::pipeline
