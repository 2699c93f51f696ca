// The output directory across builds: a rebuild retires the old manifest
// before its first file and removes what only the old spec made (and nothing
// of a user's), one build at a time, and bad output paths refused before any
// work.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <csignal>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "exporters/files.h"
#include "test_util.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Roads, scatter with its rejected files, two biotopes and three LODs.
std::string rich(int size) {
  return R"({"size": )" + std::to_string(size) + R"(,
    "biotopes": [{"name": "downs", "noise": {"octaves": 4, "amplitude": 6, "frequency": 0.012}},
                 {"name": "rough", "base_height": 4, "noise": {"octaves": 5, "amplitude": 14, "frequency": 0.02, "seed": 4}}],
    "layout": {"type": "manual_voronoi", "sites": [{"x": 60, "y": 126, "biotope": "downs"}, {"x": 200, "y": 126, "biotope": "rough"}]},
    "export": {"meshes": {"tile_quads": 63, "lods": [0.2, 0.8, 2.0]}},
    "roads": [{"name": "lane", "points": [[10, 40], [120, 90], [240, 60]], "width": 5, "max_grade": 0.2}],
    "scatter": {"write_rejected": true, "species": [
      {"name": "rock", "asset": "builtin:rock", "biotopes": ["rough"], "density": 100, "spacing": 2, "seed": 1}]}})";
}

// None of that: one other biotope, one LOD.
const char* kPlain = R"({"size": 253, "biotopes": [{"name": "meadow", "noise": {"amplitude": 3}}],
    "export": {"meshes": {"lods": [0.5]}}})";

struct World {
  fs::path dir, out;
  explicit World(const std::string& name) : dir(wstest::scratch(name)), out(dir / "out") {
    wstest::write_file(dir / "rich.json", rich(253));
    wstest::write_file(dir / "slow.json", rich(505));  // about two seconds
    wstest::write_file(dir / "plain.json", kPlain);
  }
  ~World() { fs::remove_all(dir); }
  std::string build(const std::string& spec, const std::string& more = "") const {
    return "build " + (dir / spec).string() + " -o " + out.string() + " -q" + more;
  }
};

std::set<std::string> files_under(const fs::path& root) {
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (!fs::is_directory(e.symlink_status())) files.insert(e.path().lexically_relative(root).string());
  return files;
}

// Every file the manifest lists, as listed; returns the listed paths and
// viewer/pack.js, the one file it cannot list (it holds the manifest).
std::set<std::string> expect_manifest_holds(const fs::path& out) {
  std::set<std::string> listed{"viewer/pack.js"};
  const json m = json::parse(wstest::read_file(out / "manifest.json"));
  for (const auto& f : m["files"]) {
    const std::string path = f["path"];
    listed.insert(path);
    if (!fs::is_regular_file(out / path)) {
      ADD_FAILURE() << path << " is listed but missing";
      continue;
    }
    EXPECT_EQ(worldsmith::exporters::file_sha256_hex((out / path).string()), f["sha256"].get<std::string>()) << path;
  }
  return listed;
}

}  // namespace

TEST(OutputDir, RebuildThatFailsLeavesNoOldManifestAndTheNextCleansUp) {
  const World w("outdir-failed");
  auto r = wstest::run(w.build("rich.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::exists(w.out / "roads/roads.json"));
  // A file of the user's where the meshes go: the rebuild fails after the landscape files.
  fs::remove_all(w.out / "meshes");
  wstest::write_file(w.out / "meshes", "not a folder");
  r = wstest::run(w.build("plain.json"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("meshes"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(w.out / "landscape/layers/meadow.png"));
  EXPECT_FALSE(fs::exists(w.out / "manifest.json"));  // it described the rich world's heightmap, now replaced

  // With no manifest left, the journal still knows the rich world's files.
  fs::remove(w.out / "meshes");
  r = wstest::run(w.build("plain.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto listed = expect_manifest_holds(w.out);
  for (const auto& f : files_under(w.out)) EXPECT_TRUE(f == "manifest.json" || listed.count(f)) << f << " is stale";
  EXPECT_FALSE(fs::exists(w.out / "roads"));
  EXPECT_FALSE(fs::exists(w.out / "scatter"));
}

TEST(OutputDir, KilledRebuildLeavesNoOldManifestAndNoHalfFile) {
  const World w("outdir-killed");
  auto r = wstest::run(w.build("rich.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string old_heightmap = wstest::read_file(w.out / "landscape/heightmap.png");
  const pid_t child = ::fork();
  if (child == 0) {
    ::freopen("/dev/null", "w", stderr);
    ::execl(WORLDSMITH_BINARY, WORLDSMITH_BINARY, "build", (w.dir / "plain.json").c_str(), "-o", w.out.c_str(), "-q",
            nullptr);
    ::_exit(127);
  }
  // Killed as soon as its first file is in place.
  for (int k = 0; k < 20000 && wstest::read_file(w.out / "landscape/heightmap.png") == old_heightmap; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the build ended before it was killed";
  EXPECT_FALSE(fs::exists(w.out / "manifest.json"));

  r = wstest::run(w.build("plain.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto listed = expect_manifest_holds(w.out);
  for (const auto& f : files_under(w.out)) EXPECT_TRUE(f == "manifest.json" || listed.count(f)) << f << " is stale";
}

TEST(OutputDir, CompletedRebuildRemovesOnlyOurStaleFiles) {
  const World w("outdir-stale");
  auto r = wstest::run(w.build("rich.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rich = expect_manifest_holds(w.out);
  for (const char* f :
       {"meshes/roads.glb", "meshes/terrain_lod2.glb", "roads/roads.json", "scatter/instances.csv",
        "scatter/rejected.csv", "preview/rejected.png", "landscape/layers/road_mask.png", "landscape/layers/rough.png"})
    ASSERT_TRUE(rich.count(f)) << f;

  // The user's: files beside ours and in our folders, one of ours since edited, temporaries not beside ours.
  const std::vector<std::string> users{"notes.txt", "meshes/my_prop.glb", "scatter/keep.csv", "notes.txt.tmp-12",
                                       "meshes/roads.glb.tmp-x"};
  for (const auto& f : users) wstest::write_file(w.out / f, "the user's " + f);
  wstest::write_file(w.out / "preview/rejected.png", "edited");
  // Temporaries of a killed build beside files of ours.
  wstest::write_file(w.out / "meshes/roads.glb.tmp-999999", "half");
  wstest::write_file(w.out / "landscape/heightmap.png.tmp-4242", "half");
  // A manifest may be edited too: paths out of the directory, or through a link out of it, are never followed.
  wstest::write_file(w.dir / "victim.txt", "outside");
  wstest::write_file(w.dir / "elsewhere/f.txt", "linked");
  fs::create_directory_symlink(w.dir / "elsewhere", w.out / "linked");
  json m = json::parse(wstest::read_file(w.out / "manifest.json"));
  const auto outside = worldsmith::exporters::file_sha256_hex((w.dir / "victim.txt").string());
  const auto linked = worldsmith::exporters::file_sha256_hex((w.dir / "elsewhere/f.txt").string());
  for (const auto& [path, sha] :
       std::vector<std::pair<std::string, std::string>>{{"../victim.txt", outside},
                                                        {(w.dir / "victim.txt").string(), outside},
                                                        {"meshes/../../victim.txt", outside},
                                                        {"linked/f.txt", linked}})
    m["files"].push_back({{"path", path}, {"bytes", 1}, {"sha256", sha}});
  wstest::write_file(w.out / "manifest.json", m.dump(2));

  r = wstest::run(w.build("plain.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto plain = expect_manifest_holds(w.out);
  std::set<std::string> expected = plain;
  expected.insert("manifest.json");
  expected.insert("preview/rejected.png");
  expected.insert("linked");
  expected.insert(users.begin(), users.end());
  EXPECT_EQ(files_under(w.out), expected);    // no lock, no journal, nothing of the rich world's
  EXPECT_FALSE(fs::exists(w.out / "roads"));  // a folder of ours left empty
  EXPECT_EQ(wstest::read_file(w.out / "preview/rejected.png"), "edited");
  EXPECT_EQ(wstest::read_file(w.dir / "victim.txt"), "outside");
  EXPECT_EQ(wstest::read_file(w.dir / "elsewhere/f.txt"), "linked");
  for (const auto& f : plain) EXPECT_EQ(f.find(".worldsmith"), std::string::npos) << f;
}

TEST(OutputDir, ABuildIntoADirectoryAnotherBuildHoldsIsRefused) {
  const World w("outdir-locked");
  auto r = wstest::run(w.build("plain.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string manifest = wstest::read_file(w.out / "manifest.json");
  {  // held the way a build holds it
    const fs::path lock = w.out / ".worldsmith.lock";
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    const std::string pid = std::to_string(::getpid()) + "\n";
    ASSERT_EQ(::write(fd, pid.data(), pid.size()), ssize_t(pid.size()));
    r = wstest::run(w.build("rich.json", " --log-format json"));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(w.out.string() + ": another worldsmith build (pid " + std::to_string(::getpid()) + ")"),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find(lock.string()), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("stage_begin"), std::string::npos) << r.output;
    EXPECT_EQ(wstest::read_file(w.out / "manifest.json"), manifest);  // the holder's output untouched
    EXPECT_FALSE(fs::exists(w.out / "roads"));
    ::close(fd);
  }
  // Two at once: one builds, the other is refused at once.
  fs::remove_all(w.out);
  const std::string a = std::string(WORLDSMITH_BINARY) + " " + w.build("slow.json");
  const std::string d = w.dir.string();
  r = wstest::shell("(" + a + " >" + d + "/a.log 2>&1; echo $? >" + d + "/a.rc) & (" + a + " >" + d +
                    "/b.log 2>&1; echo $? >" + d + "/b.rc) & wait");
  const std::string rc = wstest::read_file(w.dir / "a.rc") + wstest::read_file(w.dir / "b.rc");
  const std::string log = wstest::read_file(w.dir / "a.log") + wstest::read_file(w.dir / "b.log");
  EXPECT_TRUE(rc == "0\n2\n" || rc == "2\n0\n") << rc << log;
  EXPECT_NE(log.find(w.out.string() + ": another worldsmith build (pid "), std::string::npos) << log;
  EXPECT_NE(log.find(".worldsmith.lock"), std::string::npos) << log;
  const auto listed = expect_manifest_holds(w.out);
  for (const auto& f : files_under(w.out)) EXPECT_TRUE(f == "manifest.json" || listed.count(f)) << f;
}

TEST(OutputDir, PathThroughAFileIsRefusedBeforeAnyWork) {
  const auto dir = wstest::scratch("outdir-file");
  wstest::write_file(dir / "file", "x");
  // The default world: minutes of work if anything started.
  for (const std::string out : {"file", "file/out", "file/a/b"}) {
    const auto r = wstest::run("build -o " + (dir / out).string() + " --log-format json");
    EXPECT_EQ(r.status, 2) << out << "\n" << r.output;
    EXPECT_NE(r.output.find((dir / "file").string() + ": "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("not a directory"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("stage_begin"), std::string::npos) << r.output;
  }
  EXPECT_EQ(wstest::read_file(dir / "file"), "x");
  EXPECT_EQ(files_under(dir), std::set<std::string>{"file"});
  fs::remove_all(dir);
}

TEST(OutputDir, UnwritableDirectoryIsPermissionDeniedBeforeAnyWork) {
  const World w("outdir-denied");
  // Root writes anywhere: run the build as nobody instead, where it can.
  std::string as = std::string(WORLDSMITH_BINARY) + " ";
  if (::geteuid() == 0) {
    as = "setpriv --reuid=65534 --regid=65534 --clear-groups " + as;
    if (wstest::shell(as + "--version").status != 0)
      GTEST_SKIP() << "running as root and the binary cannot be run as nobody";
  }
  fs::create_directories(w.dir / "ro");
  fs::permissions(w.dir / "ro", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                                    fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  for (const std::string out : {"ro", "ro/new"}) {
    const auto r = wstest::shell(as + "build " + (w.dir / "plain.json").string() + " -o " + (w.dir / out).string() +
                                 " --log-format json");
    EXPECT_EQ(r.status, 2) << out << "\n" << r.output;
    EXPECT_NE(r.output.find((w.dir / "ro").string() + ": permission denied"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("stage_begin"), std::string::npos) << r.output;
  }
  EXPECT_TRUE(fs::is_empty(w.dir / "ro"));
}
