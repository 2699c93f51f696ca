// Every input the fuzzer kept (tests/fuzz/corpus/gltf) reads or is refused
// with InputError, and QA of what reads completes: regression tests for what
// fuzzing once found.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "exporters/gltf.h"
#include "mesh/error.h"
#include "qa/qa.h"
#include "test_util.h"

using namespace worldsmith;

TEST(Fuzz, CorpusFilesReadOrAreRefused) {
  std::size_t files = 0, readable = 0;
  for (const auto& e : std::filesystem::directory_iterator(WORLDSMITH_SOURCE_DIR "/tests/fuzz/corpus/gltf")) {
    const std::string bytes = wstest::read_file(e.path());
    ++files;
    try {
      exporters::read_gltf(bytes, e.path().filename().string(), "/nonexistent");
      qa::check_file(bytes, e.path().filename().string(), "/nonexistent", qa::profile("default").base);
      ++readable;
    } catch (const InputError& error) {
      EXPECT_EQ(std::string(error.what()).rfind(e.path().filename().string() + ": ", 0), 0u) << error.what();
    }
  }
  EXPECT_GE(files, 3u);
  EXPECT_GE(readable, 3u);  // the seeds at least
}

// Mutants of the third-party sample models (bytes overwritten, files cut
// short, numbers in the JSON changed): each is read and checked, or refused
// with a message that names the file; never another exception, a crash or a hang.
TEST(Fuzz, MutatedSampleModelsReadOrAreRefusedByName) {
  std::uint64_t state = 0x5eed;
  auto next = [&] {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  const auto rules = qa::profile("strict").base;
  std::size_t mutants = 0, read = 0, refused = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(WORLDSMITH_SOURCE_DIR "/tests/data/gltf-corpus/valid")) {
    const auto ext = e.path().extension();
    if (ext != ".glb" && ext != ".gltf") continue;
    const std::string original = wstest::read_file(e.path()), name = e.path().filename().string(), dir = e.path().parent_path().string();
    for (int k = 0; k < 60; ++k) {
      std::string bytes = original;
      const auto kind = next() % 3;
      if (kind == 0) {
        for (std::uint64_t n = 1 + next() % 8; n > 0; --n) bytes[next() % bytes.size()] = char(next());
      } else if (kind == 1) {
        bytes.resize(next() % bytes.size());
      } else {
        // A number in the JSON becomes another: an index, a count, an offset, a component type.
        std::uint32_t json_length = std::uint32_t(bytes.size());
        if (ext == ".glb") std::memcpy(&json_length, bytes.data() + 12, 4);
        const std::size_t json_end = ext == ".glb" ? 20 + std::size_t(json_length) : bytes.size();
        std::vector<std::size_t> digits;
        for (std::size_t i = 0; i < std::min(json_end, bytes.size()); ++i)
          if (bytes[i] >= '0' && bytes[i] <= '9') digits.push_back(i);
        if (digits.empty()) continue;
        static const char* replacements[] = {"0", "1", "9", "-1", "65535", "4294967295", "1e9"};
        const std::string r = replacements[next() % 7];
        const std::size_t at = digits[next() % digits.size()];
        bytes.replace(at, 1, r);
        if (ext == ".glb" && r.size() != 1) bytes = original;  // a GLB's chunk lengths would no longer hold: overwrite instead
        if (ext == ".glb") bytes[at] = r[0];
      }
      ++mutants;
      try {
        const auto report = qa::check_file(bytes, name, dir, rules);
        (void)qa::qa_json({report});
        ++read;
      } catch (const InputError& error) {
        ++refused;
        const std::string what = error.what();
        EXPECT_EQ(what.rfind(name + ": ", 0), 0u) << what;
        EXPECT_GT(what.size(), name.size() + 10) << what;
      }
    }
  }
  EXPECT_GT(mutants, 1200u);
  EXPECT_GT(read, 100u);
  EXPECT_GT(refused, 100u);
}
