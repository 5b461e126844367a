// A folder of this test process alone, for the files a test case writes.
//
// ctest runs each doctest case as its own process, several at once, and a
// second build (the sanitizer pass, another clone) may run the same cases at
// the same time. A fixed path under /tmp shared by two of them is a race: one
// case reads the file the other has just written. The folder's name carries
// the process id, and it is removed when the process ends.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace pitwall::test {

namespace detail {
struct ScratchDirs {
  std::vector<std::filesystem::path> made;
  ~ScratchDirs() {
    std::error_code ignored;
    for (const auto& dir : made) std::filesystem::remove_all(dir, ignored);
  }
};
inline ScratchDirs& scratch_dirs() {
  static ScratchDirs dirs;
  return dirs;
}
}  // namespace detail

// temp/<stem>-<pid>, empty the first time it is asked for in this process.
inline std::filesystem::path scratch_dir(const std::string& stem) {
  const auto dir = std::filesystem::temp_directory_path() / (stem + "-" + std::to_string(::getpid()));
  auto& made = detail::scratch_dirs().made;
  if (std::find(made.begin(), made.end(), dir) == made.end()) {
    std::filesystem::remove_all(dir);
    made.push_back(dir);
  }
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace pitwall::test
