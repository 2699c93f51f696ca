// Every input the fuzzer kept (tests/fuzz/corpus/gltf) reads or is refused
// with InputError, and QA of what reads completes: regression tests for what
// fuzzing once found.
#include <gtest/gtest.h>

#include <filesystem>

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
    } catch (const InputError&) {
    }
  }
  EXPECT_GE(files, 3u);
  EXPECT_GE(readable, 3u);  // the seeds at least
}
