// Motion sources: what drives a robot that is not under a controller. A source maps
// the time and the robot's current state to a commanded twist (v, omega) in the
// robot's frame; the world turns that into wheel speeds and its motors follow them.
#pragma once

#include "lfsim/core/frames.hpp"
#include "lfsim/sim/world_config.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace lfsim::sim {

class MotionSource {
 public:
  virtual ~MotionSource() = default;
  // The command at time `t` (s since the start of the run) for a robot at `pose`
  // (in W) moving with `velocity` (robot frame). Called once per physics step, with
  // non-decreasing t.
  virtual Twist2 command(double t, const Pose2& pose, const Twist2& velocity) = 0;
};

// Builds the source a MotionConfig names. `seed` feeds the random walk (and only it);
// `arena` is the world (the random walk turns back from the walls). Returns nullptr
// for type "none". Throws std::invalid_argument for an unknown type.
std::unique_ptr<MotionSource> make_motion_source(const MotionConfig& config, std::uint64_t seed,
                                                 const WorldConfig& arena);

// Reads an operator recording: a CSV with header `t,v,omega` (s, m/s, rad/s), times
// strictly increasing. Blank lines and lines starting with '#' are skipped. Throws
// std::invalid_argument("FILE:LINE: problem") on any malformed line.
std::vector<OperatorSample> load_operator_csv(const std::string& path);

// Parses CSV text as load_operator_csv() does; `name` stands for the file in messages.
std::vector<OperatorSample> parse_operator_csv(const std::string& text, const std::string& name);

// The figure-eight's period: two full lobes of radius R at speed v, 4 pi R / v.
double figure_eight_period(const MotionConfig& config);

}  // namespace lfsim::sim
