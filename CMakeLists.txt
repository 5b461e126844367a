cmake_minimum_required(VERSION 3.25)
project(pitwall VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every program lands in build/bin, so the launcher finds its siblings.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(box2d REQUIRED)
find_package(CycloneDDS 0.10 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(doctest REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# SHA-256 of replays and records (common/integrity.h).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# Optional: libtorch (Debian libtorch-dev) for the trainer, tools/train/.
# Found here so its imported targets are visible to the tests too. Not in
# sanitizer builds: libtorch is not instrumented (docs/testing.md).
if(NOT PITWALL_SANITIZE AND NOT PITWALL_FUZZ)
  find_package(Torch CONFIG QUIET)
endif()

# Warnings as errors on project code only (generated code is compiled without them).
set(PITWALL_WARNINGS -Wall -Wextra -Werror)
# Floating point exactly as written: no fused multiply-add contraction, so a
# race replays byte for byte whatever instructions the compiler may use.
add_compile_options(-ffp-contract=off)
# Debug sections zlib-compressed in objects and programs (gdb, valgrind and
# the sanitizers' symbolizers read them as they are): a build folder's
# programs are a third of the size (docs/testing.md, Disk), and the tests'
# tournaments copy pitwall-server and pitwall-agent beside their records.
add_compile_options(-gz)
add_link_options(-gz)

# Sanitizers on all project code, e.g. -DPITWALL_SANITIZE=address,undefined or
# thread (tools/test.sh runs the tests once more in such builds). Any report
# stops the program (no recovery), so a test that triggers one fails.
set(PITWALL_SANITIZE "" CACHE STRING "comma-separated -fsanitize= list (empty: none)")
# Sanitizer builds compile at -O1 with line tables only (-g1, enough for the
# reports' stack traces): under ASan + UBSan that takes 27 CPU-s for
# server/race_server.cpp against 67 at the build type's -O2 -g.
if(PITWALL_SANITIZE)
  add_compile_options(-fsanitize=${PITWALL_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -O1 -g1)
  add_link_options(-fsanitize=${PITWALL_SANITIZE})
endif()
# TSan and Debian's uninstrumented libprotobuf agree on the layout of map
# fields only with protobuf's TSan members left out (cmake/tsan-protobuf.h).
if(PITWALL_SANITIZE MATCHES "thread")
  add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-include;${PROJECT_SOURCE_DIR}/cmake/tsan-protobuf.h>")
endif()

# libFuzzer targets (tests/fuzz/, run by tools/fuzz.sh) in a build folder of
# their own: clang, every project source instrumented for the fuzzer and
# under ASan + UBSan (no recovery: the first report is a finding).
option(PITWALL_FUZZ "build the libFuzzer targets fuzz_* (clang only)" OFF)
if(PITWALL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PITWALL_FUZZ needs clang: CXX=clang++ CC=clang cmake ... (tools/fuzz.sh)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

include(CTest)
add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(server)
add_subdirectory(agents)
add_subdirectory(tools)
add_subdirectory(examples)
add_subdirectory(tests/fuzz)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
