// What a controller is: an optional high-level Planner (slow, on its own
// thread, waypoints out) and a low-level Tracker (fast, every state message,
// kart controls out), built from named parts (agents/parts/params.h: each
// part declares its parameters). Controllers are registered by name with the
// parts they are built from and built by name from the Registry, which
// checks the kart's params against the parts' tables.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agents/parts/params.h"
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
  int kart_index;        // index of the kart in config.karts() and in WorldState.karts
  const Params& params;  // the keys the controller's parts declare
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
  // A reflex (agents/controllers/recovery.h) took the wheel from this
  // tracker: whatever it holds between calls (a decision, a command) is stale.
  virtual void interrupted() {}
};

struct Controller {
  std::unique_ptr<Planner> planner;  // null for single-level controllers
  std::unique_ptr<Tracker> tracker;
};

using ControllerFactory = std::function<Controller(ControllerContext&)>;

struct ControllerSpec {
  std::string name;
  std::string doc;
  std::vector<const PartSpec*> parts;  // whose parameters the controller accepts
};

class Registry {
 public:
  static Registry& instance();
  void add(ControllerSpec spec, ControllerFactory factory);
  // Throws ConfigError naming the known controllers when `name` is unknown,
  // or naming the keys of `params` no part of the controller declares.
  Controller make(const std::string& name, const Track& track, const proto::RaceConfig& config, int kart_index) const;
  bool contains(const std::string& name) const { return entries_.count(name) != 0; }
  const ControllerSpec& spec(const std::string& name) const;
  std::vector<std::pair<std::string, std::string>> list() const;  // name, doc
  // Every controller with its parts and their parameter tables.
  std::string describe() const;

 private:
  struct Entry {
    ControllerSpec spec;
    ControllerFactory factory;
  };
  std::map<std::string, Entry> entries_;
};

// Registers a controller from a static initialiser:
//   static const RegisterController reg({"lane-follower", "…", {&kLaneFollowerPart}},
//                                       [](ControllerContext& c) {…});
struct RegisterController {
  RegisterController(ControllerSpec spec, ControllerFactory factory) {
    Registry::instance().add(std::move(spec), std::move(factory));
  }
};

// Builds the controller of kart `kart_index` of the config, checking params.
Controller make_controller(const Track& track, const proto::RaceConfig& config, int kart_index);

}  // namespace pitwall
