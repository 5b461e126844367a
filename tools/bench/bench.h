// pitwall-bench: benchmarks that print figures (never pass/fail on time).
// Each tools/bench/bench_*.cpp registers its benchmarks by name:
//   static const pitwall::bench::Register reg("sim", "physics+referee steps/s", [](const Args& a) { ...; return 0; });
#pragma once

#include <functional>
#include <map>
#include <string>

namespace pitwall::bench {

struct Args {
  bool quick = false;      // fewer repetitions (CI smoke run)
  std::string bin_dir;     // folder of the pitwall programs
  std::string source_dir;  // repository root (tracks, configs)
  std::string work_dir;    // scratch folder for outputs
};

using Fn = std::function<int(const Args&)>;

struct Entry {
  std::string description;
  Fn run;
};

std::map<std::string, Entry>& registry();

struct Register {
  Register(const std::string& name, const std::string& description, Fn fn) {
    registry()[name] = Entry{description, std::move(fn)};
  }
};

}  // namespace pitwall::bench
