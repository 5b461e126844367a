// The committed fuzz inputs in the normal build: every seed of
// tests/fuzz/corpus/<target>/ and every input that once crashed a target,
// tests/fuzz/regressions/<target>/ (the finding's fix keeps it answered),
// through the same target functions the libFuzzer executables call.
#include <doctest/doctest.h>

#include <filesystem>

#include "common/textproto.h"
#include "tests/fuzz/targets.h"

using namespace pitwall;
namespace fs = std::filesystem;

namespace {

// Runs every file of `dir` through the target; returns how many.
int run_all(const fuzz::Target& t, const fs::path& dir) {
  int n = 0;
  if (!fs::exists(dir)) return 0;
  for (const auto& f : fs::directory_iterator(dir)) {
    INFO(t.name << ": " << f.path().string());
    CHECK_NOTHROW(fuzz::run(t.fn, read_file(f.path().string(), kMaxDataFileBytes)));
    ++n;
  }
  return n;
}

}  // namespace

TEST_CASE("every fuzz target answers its seed corpus and its regression inputs") {
  const fs::path root = fs::path(PITWALL_SOURCE_DIR) / "tests" / "fuzz";
  REQUIRE(fuzz::targets().size() == 8);
  for (const auto& t : fuzz::targets()) {
    INFO(t.name);
    CHECK(run_all(t, root / "corpus" / t.name) >= 2);  // every target has seeds
    run_all(t, root / "regressions" / t.name);
  }
}
