// One libFuzzer executable per target: PITWALL_FUZZ_TARGET names the
// function of tests/fuzz/targets.h (tests/fuzz/CMakeLists.txt).
#include <google/protobuf/stubs/logging.h>
#include <spdlog/spdlog.h>

#include <cstddef>
#include <cstdint>

#include "tests/fuzz/targets.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Refusals are logged (and protobuf logs strings that are not UTF-8):
  // millions of lines help no one.
  spdlog::set_level(spdlog::level::off);
  google::protobuf::SetLogHandler([](google::protobuf::LogLevel, const char*, int, const std::string&) {});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  pitwall::fuzz::run(&pitwall::fuzz::PITWALL_FUZZ_TARGET, {reinterpret_cast<const char*>(data), size});
  return 0;
}
