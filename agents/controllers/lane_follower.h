// The lane follower (lane_follower.cpp) as a part: the controller
// lane-follower's tracker, the recovery reflex's rejoin step
// (agents/controllers/recovery.h) and the training environment's scripted
// traffic (tools/train/racing_env.h) are all this one tracker.
#pragma once

#include <memory>
#include <string>

#include "agents/controller.h"

namespace pitwall {

extern const PartSpec kLaneFollowerPart;

std::unique_ptr<Tracker> make_lane_follower(ControllerContext& ctx);
// The same for kart `kart_index` of `config` with these params (keys of
// kLaneFollowerPart), for code that drives karts outside a controller.
std::unique_ptr<Tracker> make_lane_follower(const Track& track, const proto::RaceConfig& config, int kart_index,
                                            const google::protobuf::Map<std::string, std::string>& params,
                                            const std::string& owner);

}  // namespace pitwall
