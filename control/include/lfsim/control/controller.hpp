// The controller interface the closed loop drives, and the shipped follower controller
// (docs/control.md: control law, limits, lost-leader state machine).
#pragma once

#include "lfsim/control/controller_config.hpp"
#include "lfsim/control/measurement.hpp"
#include "lfsim/control/tracker.hpp"
#include "lfsim/core/frames.hpp"

#include <optional>
#include <string>

namespace lfsim::control {

// What any controller can tell about itself after a step; the closed loop records it in
// every frame record (frames.csv: controller_state, est_x, est_y).
struct ControllerStatus {
  std::string state;                         // e.g. tracking | coasting | searching; empty
                                             //   for a controller without states
  std::optional<Eigen::Vector2d> estimate;   // m, its estimate of the identifier centre
                                             //   in F, if it keeps one
};

// Called at the control rate. `measurement` is the newest measurement not yet given to
// the controller (none when the source found nothing or no frame arrived since the last
// step); `odometry` is the twist the follower drove since the previous step.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual Twist2 step(double t, const std::optional<RelativeMeasurement>& measurement,
                      const Twist2& odometry) = 0;
  virtual void reset() = 0;
  virtual std::string name() const = 0;
  // The state after the last step (nothing known by default).
  virtual ControllerStatus status() const { return {}; }
  // The camera's horizontal half field of view as a bearing (rad, > 0), for controllers
  // that reason about where the leader can be seen. The loop calls it before a run when
  // the camera looks straight ahead; ignored by default.
  virtual void set_field_of_view(double /*half_fov_rad*/) {}
  // The value set_field_of_view last stored (0 = unknown or not used).
  virtual double field_of_view() const { return 0.0; }
};

enum class FollowState {
  kWaiting,    // the leader was never seen: stand still
  kTracking,   // measurements arrive (gaps up to miss_tolerance_s)
  kCoasting,   // no measurement for longer: drive on the filter's prediction, up to coast_s
  kSearching,  // lost for longer than coast_s: stop and turn toward the side last seen
};

const char* to_string(FollowState state);

struct FollowStatus {
  FollowState state = FollowState::kWaiting;
  double time_lost_s = 0.0;      // s, since the last accepted measurement (0 while waiting)
  double max_time_lost_s = 0.0;  // s, longest such gap so far
  bool leader_lost = false;      // time_lost_s > lost_after_s
  int reacquisitions = 0;        // returns to tracking from coasting or searching
  int search_direction = 0;      // +1 turn left, -1 turn right: the side the leader was
                                 //   last seen leaving toward (docs/control.md)
  double range_m = 0.0;          // m, estimated range (filter position norm), 0 while waiting
  double bearing_rad = 0.0;      // rad, estimated bearing, positive to the left
  Twist2 command;           // the last command
};

// Keeps the leader's identifier at desired_range_m and desired_bearing_deg in F.
class FollowerController final : public Controller {
 public:
  // `pivot_to_front_m`: from the follower's pivot (the midpoint of its driven wheels,
  // which is its body centre) to F's origin, i.e. half the footprint length.
  FollowerController(const ControllerConfig& config, double pivot_to_front_m);

  Twist2 step(double t, const std::optional<RelativeMeasurement>& measurement,
              const Twist2& odometry) override;
  void reset() override;
  std::string name() const override { return "follow"; }
  // The state's name and the filter's position.
  ControllerStatus status() const override;

  // Known (rad, > 0; 0 = unknown, the default), the field of view tells a leader that
  // left the view at its edge from one whose identifier turned away inside it, which
  // decides the side to search (docs/control.md). harness::Simulation sets it from the
  // scene's camera.
  void set_field_of_view(double half_fov_rad) override;
  double field_of_view() const override { return half_fov_rad_; }

  const FollowStatus& follow_status() const { return status_; }
  const RelativeTracker& tracker() const { return tracker_; }
  const ControllerConfig& config() const { return config_; }

  // The unsaturated control law on an estimate (position p in F, leader ground velocity
  // V in F's axes): the (v, omega) that make range and bearing errors decay as
  // exp(-k_range t) and exp(-k_bearing t). Exposed for tests.
  Twist2 control_law(const Eigen::Vector2d& p, const Eigen::Vector2d& V) const;

 private:
  Twist2 limit(Twist2 target, double dt, bool allow_reverse) const;
  int search_side() const;

  ControllerConfig config_;
  double pivot_to_front_m_;
  RelativeTracker tracker_;
  FollowStatus status_;
  bool started_ = false;
  double t_prev_ = 0.0;
  double half_fov_rad_ = 0.0;
  double last_seen_bearing_ = 0.0;  // rad, of the last-seen position extrapolated over coast_s
  double last_seen_swing_ = 0.0;    // rad/s, the bearing's rate of change when last seen
  Eigen::Vector2d last_seen_p_ = Eigen::Vector2d::Zero();  // m, filter position at the last update
  Eigen::Vector2d last_seen_v_ = Eigen::Vector2d::Zero();  // m/s, filter velocity then
  double search_turned_ = 0.0;      // rad, heading change (odometry) since the search began
  bool search_reversed_ = false;    // the search turned back after its first sweep
  Eigen::Vector2d last_seen_static_ = Eigen::Vector2d::Zero();  // m, in F
};

// The filter settings a ControllerConfig implies.
TrackerConfig tracker_config(const ControllerConfig& config, double pivot_to_front_m);

// Throws std::invalid_argument naming the first `controller.` key out of range.
void validate(const ControllerConfig& config);

}  // namespace lfsim::control
