// pitwall-bench: benchmarks that print figures (never pass/fail on time).
// Each tools/bench/bench_*.cpp registers its benchmarks by name:
//   static const pitwall::bench::Register reg("sim", "physics+referee steps/s", [](const Args& a) { ...; return 0; });
#pragma once

#include <functional>
#include <map>
#include <string>

#include "common/cli.h"
#include "tools/lib/launch.h"

namespace pitwall::bench {

struct Args {
  bool quick = false;            // fewer repetitions (CI smoke run)
  std::string bin_dir;           // folder of the pitwall programs
  std::string source_dir;        // repository root (tracks, configs)
  std::string work_dir;          // scratch folder for outputs
  cli::ControllerParams params;  // --param: controller parameters (the benchmarks that race controllers)
};

using Fn = std::function<int(const Args&)>;

struct Entry {
  std::string description;
  Fn run;
};

std::map<std::string, Entry>& registry();

// How a benchmark launches a race: the programs of a.bin_dir on DDS domain
// `domain` (one per benchmark, so they never meet), warnings only.
inline LaunchOptions race_options(const Args& a, const std::string& config_path, const std::string& out_dir,
                                  int domain) {
  LaunchOptions opt;
  opt.config_path = config_path;
  opt.out_dir = out_dir;
  opt.domain = domain;
  opt.bin_dir = a.bin_dir;
  opt.log_level = "warn";
  return opt;
}

struct Register {
  Register(const std::string& name, const std::string& description, Fn fn) {
    registry()[name] = Entry{description, std::move(fn)};
  }
};

}  // namespace pitwall::bench
