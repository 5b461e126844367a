// The MARL observation of one kart (the paper's appendix, counts from the
// authors' set-up), shared by the training environment and the agents:
//
//   own kart (8):        speed / v_max, throttle flag, lane / (lanes - 1),
//                        lane changes / L, active, progress (0..1), on straight, wear
//   every other kart (12 each; teammates first, then opponents, in config
//   order): the same 8, distance / range, position in the ego frame
//                        (x / range, y / range), heading relative to the ego / pi;
//                        zeros when absent or farther than kart_range
//   next k targets (5 each): the target point in the ego frame (x / range,
//                        y / range), its distance / range, target speed / v_max,
//                        whether its checkpoint is on a straight
//   rays (9, at 0, +-30, +-45, +-60, +-90 degrees, range 20 m): the hit distance
//                        / range, positive for a wall, negative for a kart,
//                        1 for nothing within range
//
// 2v2 with 5 targets: 8 + 3 x 12 + 5 x 5 + 9 = 78 values a frame.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "agents/parts/targets.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/world.pb.h"

namespace pitwall {

struct ObservationSpec {
  int targets = 5;
  int karts = 0;        // kart slots in a frame; absent karts read as zeros (0: as many as the state has)
  double range = 20.0;  // rays and relative positions, metres
  // Other karts farther than this read as absent (zeros): a sensing range.
  // 0: every kart is seen wherever it is (the first policies: far karts on a
  // larger track than the training ovals put them out of distribution).
  double kart_range = 0.0;
  std::array<double, 9> ray_angles_deg{0, 30, -30, 45, -45, 60, -60, 90, -90};
};

// Values in one frame for a race of `karts` karts (spec.karts, when set, wins).
int frame_size(const ObservationSpec& spec, int karts);

// Distance along a ray from `origin` in direction `heading` to the first wall
// or other kart (not `ego`) within `range`; `hit_kart` says which it was.
// Returns range when nothing is hit.
double cast_ray(const Track& track, const proto::WorldState& state, int ego, const Eigen::Vector2d& origin,
                double heading, double range, double kart_length, double kart_width, bool& hit_kart);

// Writes one frame for kart `ego` into out (frame_size values). `targets`
// holds one Target per coming checkpoint (checkpoint + 1, + 2, ...); missing
// ones default to the centre line at top speed.
void observe(const Track& track, const proto::RaceConfig& config, const proto::WorldState& state, int ego,
             const std::vector<Target>& targets, const ObservationSpec& spec, float* out);

// The last `frames` frames, newest first, as one input vector.
class FrameStack {
 public:
  FrameStack(int frame_size, int frames)
      : size_(frame_size), stacked_(Eigen::VectorXf::Zero(static_cast<Eigen::Index>(frame_size) * frames)) {}
  // Copies a frame in; before the stack has filled, older slots repeat the first frame.
  void push(const float* frame);
  const Eigen::VectorXf& stacked() const { return stacked_; }
  void reset() { filled_ = 0; }

 private:
  int size_;
  int filled_ = 0;
  Eigen::VectorXf stacked_;
};

}  // namespace pitwall
