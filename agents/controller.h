// What a controller is: an optional high-level Planner (slow, on its own
// thread, waypoints out) and a low-level Tracker (fast, every state message,
// kart controls out). Controllers are built by name from the Registry.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/controls.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"

namespace pitwall {

// Everything a controller may know when it is built.
struct ControllerContext {
  const Track& track;
  const proto::RaceConfig& config;
  const proto::KartConfig& kart;
  int kart_index;  // index of the kart in config.karts() and in WorldState.karts
  Params& params;  // read what you need; unknown keys are an error afterwards
};

class Planner {
 public:
  virtual ~Planner() = default;
  // Plans from the state of one tick. Must be deterministic given the state
  // (budgets in iterations when config.mode is lockstep).
  virtual proto::Plan plan(const proto::WorldState& state) = 0;
};

class Tracker {
 public:
  virtual ~Tracker() = default;
  // Called on every state message; `plan` is the plan in force (may be null).
  virtual Controls control(const proto::WorldState& state, const proto::Plan* plan) = 0;
};

struct Controller {
  std::unique_ptr<Planner> planner;  // null for single-level controllers
  std::unique_ptr<Tracker> tracker;
};

using ControllerFactory = std::function<Controller(ControllerContext&)>;

class Registry {
 public:
  static Registry& instance();
  void add(const std::string& name, const std::string& description, ControllerFactory factory);
  // Throws ConfigError naming the known controllers when `name` is unknown.
  Controller make(const std::string& name, ControllerContext& ctx) const;
  bool contains(const std::string& name) const { return entries_.count(name) != 0; }
  std::vector<std::pair<std::string, std::string>> list() const;  // name, description

 private:
  struct Entry {
    std::string description;
    ControllerFactory factory;
  };
  std::map<std::string, Entry> entries_;
};

// Registers a controller from a static initialiser:
//   static const RegisterController reg("lane-follower", "…", [](ControllerContext& c) {…});
struct RegisterController {
  RegisterController(const std::string& name, const std::string& description, ControllerFactory factory) {
    Registry::instance().add(name, description, std::move(factory));
  }
};

// Builds the controller of kart `kart_index` of the config, checking params.
Controller make_controller(const Track& track, const proto::RaceConfig& config, int kart_index);

}  // namespace pitwall
