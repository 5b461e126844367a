// pitwall-bench [NAME ...]: runs the registered benchmarks (all by default)
// and prints their figures. See docs/performance.md for recorded results.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>

#include "common/cli.h"
#include "common/log.h"
#include "tools/bench/bench.h"
#include "tools/lib/process.h"

namespace pitwall::bench {
std::map<std::string, Entry>& registry() {
  static std::map<std::string, Entry> r;
  return r;
}
}  // namespace pitwall::bench

int main(int argc, char** argv) try {
  CLI::App app{"pitwall benchmarks: print figures"};
  std::vector<std::string> names;
  pitwall::bench::Args args;
  bool list = false;
  args.source_dir = PITWALL_SOURCE_DIR;
  args.work_dir = "out/bench";
  app.add_option("names", names, "benchmarks to run (default: all)");
  app.add_flag("--quick", args.quick, "short runs");
  app.add_flag("--list", list, "list the benchmarks");
  app.add_option("--source-dir", args.source_dir, "repository root");
  app.add_option("--work-dir", args.work_dir, "scratch folder");
  pitwall::cli::add_controller_params(app, args.params,
                                      "CONTROLLER:key=value, a raced controller's parameter (plan-time; repeatable)");
  CLI11_PARSE(app, argc, argv);
  pitwall::init_logging("bench", "warn");
  args.bin_dir = pitwall::executable_dir();
  std::filesystem::create_directories(args.work_dir);
  auto& reg = pitwall::bench::registry();
  if (list) {
    for (const auto& [n, e] : reg) std::printf("%-16s %s\n", n.c_str(), e.description.c_str());
    return 0;
  }
  if (names.empty())
    for (const auto& [n, e] : reg) names.push_back(n);
  int rc = 0;
  for (const auto& n : names) {
    auto it = reg.find(n);
    if (it == reg.end()) {
      spdlog::error("unknown benchmark '{}' (--list shows them)", n);
      return 2;
    }
    std::printf("== %s: %s\n", n.c_str(), it->second.description.c_str());
    std::fflush(stdout);
    try {
      rc |= it->second.run(args);
    } catch (const std::exception& e) {
      spdlog::error("{}: {}", n, e.what());
      rc = 1;
    }
  }
  return rc;
} catch (const std::exception& e) {  // the options' set-up
  spdlog::error("{}", e.what());
  return 1;
}
