// A world built as jobs (plan, run, merge) gives the one-machine build's
// bytes, in any order of tiles, and refuses what is missing or stale by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "pipeline/spec.h"
#include "test_util.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Every file the manifest in `a` lists is in `b` with the same bytes, and the lists match.
void expect_same_pack(const fs::path& a, const fs::path& b) {
  const json ma = json::parse(wstest::read_file(a / "manifest.json"));
  const json mb = json::parse(wstest::read_file(b / "manifest.json"));
  ASSERT_EQ(ma["files"], mb["files"]);
  for (const auto& f : ma["files"])
    EXPECT_EQ(wstest::read_file(a / f["path"].get<std::string>()), wstest::read_file(b / f["path"].get<std::string>()))
        << f["path"];
}

std::string tile_core(int tile, int x0, int y0, int x1, int y1) {
  return std::to_string(tile) + " (core [" + std::to_string(x0) + ", " + std::to_string(y0) + ", " +
         std::to_string(x1) + ", " + std::to_string(y1) + "])";
}

}  // namespace

// worldsmith plan: the default world in 504-quad tile jobs: the cores cover
// every quad once, each read rectangle is its core grown by the fine erosion's
// halo, and every stage the build runs has the job that runs it; a tile size
// off the mesh tiles is refused with nothing written.
TEST(TileJobs, PlanCutsTheWorldIntoTileJobsOnTheMeshTiles) {
  const auto dir = wstest::scratch("plan");
  const auto r = wstest::run("plan -o " + (dir / "p").string() + " --tile-size 504");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("wrote "), std::string::npos) << r.output;
  const auto quiet = wstest::run("plan -o " + (dir / "q").string() + " --tile-size 504 -q");  // as the other commands
  EXPECT_EQ(quiet.status, 0) << quiet.output;
  EXPECT_EQ(quiet.output, "");
  const json plan = json::parse(wstest::read_file(dir / "p/jobs/plan.json"));
  EXPECT_EQ(wstest::read_file(dir / "p/jobs/spec.json"),
            worldsmith::pipeline::default_world_spec().normalised_json + "\n");
  EXPECT_EQ(plan["grid"], json({4, 4}));
  EXPECT_EQ(plan["jobs"]["tile_array"], 16);
  const int halo = plan["halo_samples"];
  EXPECT_GT(halo, 0);
  std::vector<int> covered(2016 * 2016, 0);
  for (const auto& t : plan["tiles"]) {
    const auto c = t["core"], rd = t["read"];
    for (int y = c[1]; y < int(c[3]); ++y)
      for (int x = c[0]; x < int(c[2]); ++x) ++covered[std::size_t(y) * 2016 + std::size_t(x)];
    EXPECT_EQ(rd, json({std::max(0, int(c[0]) - halo), std::max(0, int(c[1]) - halo), std::min(2016, int(c[2]) + halo),
                        std::min(2016, int(c[3]) + halo)}));
  }
  EXPECT_EQ(std::count(covered.begin(), covered.end(), 1), std::ptrdiff_t(covered.size()));
  std::vector<std::string> names, scopes;
  for (const auto& s : plan["stages"]) names.push_back(s["name"]), scopes.push_back(s["scope"]);
  EXPECT_EQ(names.size(), 12u);  // every stage of the default world
  EXPECT_EQ(names.front(), "terrain");
  EXPECT_EQ(scopes, std::vector<std::string>({"tile", "global", "tile", "merge", "merge", "merge", "merge", "merge",
                                              "merge", "merge", "merge", "merge"}));
  const auto bad = wstest::run("plan -o " + (dir / "bad").string() + " --tile-size 500");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.output.find("--tile-size: expected a positive multiple of the world's mesh tiles (504 quads), got 500"),
            std::string::npos)
      << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad"));
  fs::remove_all(dir);
}

// The pond world with erosion, water and a bridged road in four tile jobs:
// each job refuses what it cannot run yet, the merge refuses missing,
// damaged and stale tiles by index and core and writes nothing, and once
// every tile is done (in reverse order, one twice, indices from the
// environment too) the pack is the one-machine build's, byte for byte.
TEST(TileJobs, RunAndMergeGiveTheBuildsBytesAndRefuseWhatIsMissing) {
  const auto dir = wstest::scratch("tile-jobs");
  json world = json::parse(wstest::pond_world());
  world["water"] = json::object();
  world["erosion"] = {{"steps", 5}};
  world["roads"] = json::parse(R"([{"name": "causeway", "planner": "manual", "points": [[30, 33], [222, 37]]}])");
  world["export"] = {{"meshes", {{"tile_quads", 126}}}};
  wstest::write_file(dir / "w.json", world.dump());
  const std::string spec = (dir / "w.json").string(), jobs = (dir / "pack").string();

  auto no_plan = wstest::run("run " + jobs + " --tile 0 -q");
  EXPECT_EQ(no_plan.status, 2);
  EXPECT_NE(no_plan.output.find(jobs + ": no tile plan (jobs/plan.json)"), std::string::npos) << no_plan.output;
  ASSERT_EQ(wstest::run("plan " + spec + " -o " + jobs + " --tile-size 126").status, 0);
  auto early = wstest::run("run " + jobs + " --tile 0 -q");
  EXPECT_EQ(early.status, 2);
  EXPECT_NE(early.output.find("/jobs/global.json: missing, or made for another plan; run the global job first"),
            std::string::npos)
      << early.output;
  ASSERT_EQ(wstest::run("run " + jobs + " --stage global -q").status, 0);
  auto beyond = wstest::run("run " + jobs + " --tile 4 -q");
  EXPECT_EQ(beyond.status, 2);
  EXPECT_NE(beyond.output.find("--tile: 4 is not a tile of " + jobs + "/jobs/plan.json (0 to 3)"), std::string::npos)
      << beyond.output;
  auto no_index = wstest::shell("env -u SLURM_ARRAY_TASK_ID -u JOB_COMPLETION_INDEX " WORLDSMITH_BINARY " run " + jobs +
                                " --stage tile -q");
  EXPECT_EQ(no_index.status, 2);
  EXPECT_NE(no_index.output.find("--tile: needed (or SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX)"), std::string::npos)
      << no_index.output;
  ASSERT_EQ(wstest::run("run " + jobs + " --tile 3 -q").status, 0);
  ASSERT_EQ(wstest::run("run " + jobs + " --tile 1 -q --threads 1").status, 0);
  ASSERT_EQ(wstest::shell("SLURM_ARRAY_TASK_ID=2 " WORLDSMITH_BINARY " run " + jobs + " --stage tile -q").status, 0);

  const auto missing = wstest::run("merge " + jobs + " -q");
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.output.find("cannot merge: tiles not done: " + tile_core(0, 0, 0, 126, 126) + ";"),
            std::string::npos)
      << missing.output;
  EXPECT_FALSE(fs::exists(dir / "pack/manifest.json"));
  EXPECT_FALSE(fs::exists(dir / "pack/meshes"));

  ASSERT_EQ(wstest::shell("JOB_COMPLETION_INDEX=0 " WORLDSMITH_BINARY " run " + jobs + " --stage tile -q").status, 0);
  {  // one byte of tile 1's heights changed on the way
    const fs::path bin = dir / "pack/jobs/tiles/tile_1.bin";
    std::string bytes = wstest::read_file(bin);
    ASSERT_GT(bytes.size(), 1000u);
    bytes[bytes.size() / 2] ^= 1;
    wstest::write_file(bin, bytes);
  }
  const auto damaged = wstest::run("merge " + jobs + " -q");
  EXPECT_EQ(damaged.status, 2);
  EXPECT_NE(damaged.output.find("tiles made from another plan, spec or global result, or damaged: " +
                                tile_core(1, 126, 0, 252, 126) + ";"),
            std::string::npos)
      << damaged.output;
  EXPECT_FALSE(fs::exists(dir / "pack/manifest.json"));
  ASSERT_EQ(wstest::run("run " + jobs + " --tile 1 -q").status, 0);
  ASSERT_EQ(wstest::run("run " + jobs + " --tile 1 -q").status, 0);  // run again: the same result
  {  // a tile in an older format (weights not deflated) is stale, not misread
    const fs::path record = dir / "pack/jobs/tiles/tile_1.json";
    json r = json::parse(wstest::read_file(record));
    r["format"] = "worldsmith tile result 1";
    wstest::write_file(record, r.dump());
    const auto old = wstest::run("merge " + jobs + " -q");
    EXPECT_EQ(old.status, 2);
    EXPECT_NE(old.output.find("damaged: " + tile_core(1, 126, 0, 252, 126) + ";"), std::string::npos) << old.output;
    ASSERT_EQ(wstest::run("run " + jobs + " --tile 1 -q").status, 0);
  }
  const auto merged = wstest::run("merge " + jobs + " -q");
  ASSERT_EQ(merged.status, 0) << merged.output;

  ASSERT_EQ(wstest::run("build " + spec + " -q --threads 1 --tile-size 64 -o " + (dir / "one").string()).status, 0);
  expect_same_pack(dir / "one", dir / "pack");
  const json m = json::parse(wstest::read_file(dir / "pack/manifest.json"));
  ASSERT_EQ(m["bridges"].size(), 1u);
  std::vector<std::string> stages;
  for (const auto& s : m["stages"]) stages.push_back(s["name"]);
  EXPECT_EQ(stages.size(), 11u);  // all but the scatter
  EXPECT_EQ(stages[2], "erosion: full resolution");

  // A new plan (other tiles) makes the old tiles stale; the global result too.
  ASSERT_EQ(wstest::run("plan " + spec + " -o " + jobs + " --tile-size 252").status, 0);
  const auto stale = wstest::run("merge " + jobs + " -q");
  EXPECT_EQ(stale.status, 2);
  EXPECT_NE(stale.output.find("/jobs/global.json: missing, or made for another plan"), std::string::npos)
      << stale.output;
  ASSERT_EQ(wstest::run("run " + jobs + " --stage global -q").status, 0);
  const auto stale_tile = wstest::run("merge " + jobs + " -q");
  EXPECT_EQ(stale_tile.status, 2);
  EXPECT_NE(stale_tile.output.find("damaged: " + tile_core(0, 0, 0, 252, 252) + ";"), std::string::npos)
      << stale_tile.output;
  // A plan edited by hand to reach outside the world is refused, not followed.
  json plan = json::parse(wstest::read_file(dir / "pack/jobs/plan.json"));
  plan["tiles"][0]["core"] = {0, 0, 400, 252};
  wstest::write_file(dir / "pack/jobs/plan.json", plan.dump());
  const auto edited = wstest::run("run " + jobs + " --tile 0 -q");
  EXPECT_EQ(edited.status, 2);
  EXPECT_NE(edited.output.find("/jobs/plan.json: /tiles/0/core: outside the world"), std::string::npos)
      << edited.output;
  fs::remove_all(dir);
}

// The thesis's Gaussian blend is a whole-world filter: each tile job blends
// the whole world and keeps its tile. No erosion: the tiles hand on the
// blended heights alone.
TEST(TileJobs, AGaussianBlendWithoutErosionMergesToTheBuildsBytes) {
  const auto dir = wstest::scratch("tile-jobs-gaussian");
  json world = json::parse(wstest::plains_beside_mountains(
      R"({"mode": "gaussian", "kernel": 3, "sigma": 1.0, "range": 30, "passes": 20})", 253));
  world["export"] = {{"meshes", {{"tile_quads", 126}}}};
  wstest::write_file(dir / "w.json", world.dump());
  const std::string spec = (dir / "w.json").string(), jobs = (dir / "pack").string();
  ASSERT_EQ(wstest::run("plan " + spec + " -o " + jobs + " --tile-size 126").status, 0);
  ASSERT_EQ(wstest::run("run " + jobs + " --stage global -q").status, 0);
  EXPECT_FALSE(fs::exists(dir / "pack/jobs/coarse_erosion.bin"));
  for (int t : {2, 0, 3, 1}) ASSERT_EQ(wstest::run("run " + jobs + " --tile " + std::to_string(t) + " -q").status, 0);
  ASSERT_EQ(wstest::run("merge " + jobs + " -q").status, 0);
  ASSERT_EQ(wstest::run("build " + spec + " -q -o " + (dir / "one").string()).status, 0);
  expect_same_pack(dir / "one", dir / "pack");
  fs::remove_all(dir);
}

// A real DEM as the base heightmap, named by a path relative to the spec,
// with water: the jobs run from another working directory (the plan keeps
// the spec's folder) and merge to the build's bytes.
TEST(TileJobs, ARealDemByARelativePathMergesToTheBuildsBytesFromAnyFolder) {
  const auto dir = wstest::scratch("tile-jobs-dem");
  fs::copy_file(WORLDSMITH_SOURCE_DIR "/tests/data/dem/jacksboro_fault_dem.png", dir / "dem.png");
  json world = json::parse(R"({"size": 253, "spacing": 10,
    "base_heightmap": {"path": "dem.png", "range_m": [236, 65771]},
    "biotopes": [{"name": "ground", "noise": {"octaves": 3, "amplitude": 2, "frequency": 0.01}}],
    "erosion": {"steps": 10}, "water": {}, "export": {"meshes": {"tile_quads": 126}}})");
  wstest::write_file(dir / "w.json", world.dump());
  const std::string jobs = (dir / "pack").string(), bin = WORLDSMITH_BINARY;
  ASSERT_EQ(wstest::shell("cd " + dir.string() + " && " + bin + " plan w.json -o pack --tile-size 126").status, 0);
  const std::string elsewhere = "cd / && " + bin + " ";
  ASSERT_EQ(wstest::shell(elsewhere + "run " + jobs + " --stage global -q").status, 0);
  for (int t : {1, 3, 0, 2})
    ASSERT_EQ(wstest::shell(elsewhere + "run " + jobs + " --tile " + std::to_string(t) + " -q").status, 0);
  const auto merged = wstest::shell(elsewhere + "merge " + jobs + " -q");
  ASSERT_EQ(merged.status, 0) << merged.output;
  ASSERT_EQ(wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "one").string()).status, 0);
  expect_same_pack(dir / "one", dir / "pack");
  fs::remove_all(dir);
}
