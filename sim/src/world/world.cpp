// The Box2D world behind lfsim::sim::World (see world.hpp for the robot model).
#include "lfsim/sim/world.hpp"
#include "lfsim/core/angles.hpp"

#include "lfsim/sim/geometry.hpp"

#include <box2d/box2d.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

namespace lfsim::sim {
namespace {

// Sequential-impulse sweeps over the wheel constraints per step. The two wheels couple
// only through the yaw rate, so a few sweeps converge to well below 1e-6 m/s.
constexpr int kWheelIterations = 6;

// Fixture tags in b2FixtureUserData::pointer: category in the high bits, index low.
enum Category : std::uintptr_t { kWall = 1, kObstacle = 2, kRobot = 3 };
std::uintptr_t tag(Category c, std::uintptr_t index) { return (static_cast<std::uintptr_t>(c) << 32) | index; }
Category category_of(std::uintptr_t t) { return static_cast<Category>(t >> 32); }
std::uintptr_t index_of(std::uintptr_t t) { return t & 0xffffffffu; }

b2Vec2 v2(double x, double y) { return {static_cast<float>(x), static_cast<float>(y)}; }

struct Robot {
  RobotConfig cfg;
  b2Body* body = nullptr;
  std::unique_ptr<MotionSource> source;
  WheelSpeeds command;  // clamped to the speed limit
  WheelSpeeds motor;
  double mass = 0.0, inertia = 0.0;
  double traction_limit = 0.0;  // N, mu m g / 2 per wheel
};

WheelSpeeds twist_to_wheels(const RobotConfig& c, const Twist2& tw) {
  const double half = 0.5 * c.wheel_base_m;
  WheelSpeeds w{tw.v - tw.omega * half, tw.v + tw.omega * half};
  const double m = std::max(std::abs(w.left), std::abs(w.right));
  if (m > c.max_wheel_speed) {
    const double s = c.max_wheel_speed / m;
    w.left *= s;
    w.right *= s;
  }
  return w;
}

double clamp_speed(const RobotConfig& c, double s) {
  if (!std::isfinite(s)) throw std::invalid_argument("wheel speed command is not finite");
  return std::clamp(s, -c.max_wheel_speed, c.max_wheel_speed);
}

double motor_update(const RobotConfig& c, double speed, double target, double dt) {
  const double alpha = c.motor_tau_s > 0.0 ? 1.0 - std::exp(-dt / c.motor_tau_s) : 1.0;
  const double max_change = c.max_wheel_accel * dt;
  return speed + std::clamp((target - speed) * alpha, -max_change, max_change);
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace

const char* to_string(CollisionKind k) {
  switch (k) {
    case CollisionKind::robot_wall: return "robot-wall";
    case CollisionKind::robot_obstacle: return "robot-obstacle";
    case CollisionKind::robot_robot: return "robot-robot";
  }
  return "?";
}

Eigen::Isometry3d camera_in_follower(const CameraMount& m) {
  const double yaw = radians(m.yaw_deg), tilt = radians(m.tilt_deg);
  // F: X right, Y forward, Z up. Yaw turns the viewing direction to the left.
  const Eigen::Vector3d heading(-std::sin(yaw), std::cos(yaw), 0.0);
  const Eigen::Vector3d right(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d z_c = std::cos(tilt) * heading - std::sin(tilt) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d x_c = right;
  const Eigen::Vector3d y_c = z_c.cross(x_c);  // down, so that x × y = z
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x_c;
  T.linear().col(1) = y_c;
  T.linear().col(2) = z_c;
  T.translation() = Eigen::Vector3d(m.lateral_m, m.forward_m, m.height_m);
  return T;
}

struct World::Impl final : public b2ContactListener {
  Scene scene;
  b2World world{b2Vec2(0.0f, 0.0f)};
  std::array<Robot, 2> robots;
  std::uint64_t steps = 0;
  double dt = 1.0 / 240.0;
  double t_step_end = 0.0;
  std::vector<CollisionEvent> events;
  CollisionCounts counts;
  // Active touching fixture pairs per (kind, robot, obstacle): an event is recorded
  // when the first one begins, so a robot sliding over two wall boxes counts once.
  std::map<std::tuple<int, int, int>, int> active;

  explicit Impl(const Scene& s) : scene(s), dt(s.world.physics_dt) {
    world.SetAllowSleeping(false);
    world.SetContactListener(this);
    build_arena();
    robots[0].cfg = s.leader;
    robots[1].cfg = s.follower;
    for (std::size_t i = 0; i < 2; ++i) build_robot(robots[i], i);
    robots[0].source = make_motion_source(s.leader_motion, s.seed, s.world);
    if (s.controller.type == "script")
      robots[1].source = make_motion_source(s.controller.script, s.seed + 1, s.world);
  }
  ~Impl() override { world.SetContactListener(nullptr); }

  void build_arena() {
    const WorldConfig& w = scene.world;
    if (w.walls) {
      b2BodyDef bd;
      b2Body* b = world.CreateBody(&bd);
      const double hx = 0.5 * w.size[0], hy = 0.5 * w.size[1], th = w.wall_thickness;
      // Inner faces on the arena boundary; the boxes overlap at the corners.
      const std::array<std::array<double, 4>, 4> boxes{{{hx + th, 0.5 * th, 0.0, hy + 0.5 * th},
                                                        {hx + th, 0.5 * th, 0.0, -hy - 0.5 * th},
                                                        {0.5 * th, hy + th, hx + 0.5 * th, 0.0},
                                                        {0.5 * th, hy + th, -hx - 0.5 * th, 0.0}}};
      for (const auto& bx : boxes) {
        b2PolygonShape shape;
        shape.SetAsBox(static_cast<float>(bx[0]), static_cast<float>(bx[1]), v2(bx[2], bx[3]), 0.0f);
        b2FixtureDef fd;
        fd.shape = &shape;
        fd.friction = 0.3f;
        fd.userData.pointer = tag(kWall, 0);
        b->CreateFixture(&fd);
      }
    }
    for (std::size_t i = 0; i < w.obstacles.size(); ++i) {
      const Obstacle& o = w.obstacles[i];
      b2BodyDef bd;
      bd.position = v2(o.pose.x, o.pose.y);
      bd.angle = static_cast<float>(o.pose.theta);
      b2Body* b = world.CreateBody(&bd);
      b2FixtureDef fd;
      fd.friction = 0.3f;
      fd.userData.pointer = tag(kObstacle, i);
      if (o.shape == "box") {
        b2PolygonShape shape;
        shape.SetAsBox(static_cast<float>(0.5 * o.size[0]), static_cast<float>(0.5 * o.size[1]));
        fd.shape = &shape;
        b->CreateFixture(&fd);
      } else if (o.shape == "circle") {
        b2CircleShape shape;
        shape.m_radius = static_cast<float>(o.radius);
        fd.shape = &shape;
        b->CreateFixture(&fd);
      } else {
        // Two-sided edges (a 2.4 chain is one-sided), so a polyline blocks from both sides.
        for (std::size_t k = 1; k < o.points.size(); ++k) {
          b2EdgeShape shape;
          shape.SetTwoSided(v2(o.points[k - 1][0], o.points[k - 1][1]), v2(o.points[k][0], o.points[k][1]));
          fd.shape = &shape;
          b->CreateFixture(&fd);
        }
      }
    }
  }

  void build_robot(Robot& r, std::size_t index) {
    const RobotConfig& c = r.cfg;
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.position = v2(c.start.x, c.start.y);
    bd.angle = static_cast<float>(c.start.theta);
    bd.allowSleep = false;
    bd.bullet = true;  // continuous collision against the other robot too
    r.body = world.CreateBody(&bd);
    b2PolygonShape shape;
    shape.SetAsBox(static_cast<float>(0.5 * c.footprint[0]), static_cast<float>(0.5 * c.footprint[1]));
    b2FixtureDef fd;
    fd.shape = &shape;
    fd.density = static_cast<float>(c.mass_kg / (c.footprint[0] * c.footprint[1]));
    fd.friction = 0.3f;
    fd.restitution = 0.0f;
    fd.userData.pointer = tag(kRobot, index);
    r.body->CreateFixture(&fd);
    r.mass = r.body->GetMass();
    r.inertia = r.body->GetInertia();
    r.traction_limit = c.friction * r.mass * scene.world.gravity / 2.0;
  }

  Pose2 pose(const Robot& r) const {
    const b2Vec2 p = r.body->GetPosition();
    return {p.x, p.y, wrap_angle(r.body->GetAngle())};
  }
  Twist2 twist(const Robot& r) const {
    const b2Vec2 v = r.body->GetLinearVelocity();
    const double th = r.body->GetAngle();
    return {std::cos(th) * v.x + std::sin(th) * v.y, r.body->GetAngularVelocity()};
  }

  // Wheel-floor traction as velocity constraints, solved by sequential impulses with
  // accumulated-impulse clamping to the friction circle |P| <= mu N dt (Catto,
  // "Iterative Dynamics with Temporal Coherence", GDC 2005).
  void apply_traction(Robot& r) {
    const double th = r.body->GetAngle();
    const Eigen::Vector2d f(std::cos(th), std::sin(th)), l(-f.y(), f.x());
    const b2Vec2 bv = r.body->GetLinearVelocity();
    Eigen::Vector2d v(bv.x, bv.y);
    double w = r.body->GetAngularVelocity();
    const double half = 0.5 * r.cfg.wheel_base_m;
    const std::array<Eigen::Vector2d, 2> arm{half * l, -half * l};  // left, right wheel
    const std::array<double, 2> rim{r.motor.left, r.motor.right};
    const double im = 1.0 / r.mass, ii = 1.0 / r.inertia;
    const double limit = r.traction_limit * dt;
    std::array<Eigen::Vector2d, 2> acc{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
    for (int it = 0; it < kWheelIterations; ++it) {
      for (std::size_t k = 0; k < 2; ++k) {
        const Eigen::Vector2d& a = arm[k];
        const Eigen::Vector2d vp = v + w * Eigen::Vector2d(-a.y(), a.x());
        const double kf = 1.0 / (im + std::pow(cross(a, f), 2) * ii);
        const double kl = 1.0 / (im + std::pow(cross(a, l), 2) * ii);
        Eigen::Vector2d next = acc[k] + Eigen::Vector2d(-kf * (f.dot(vp) - rim[k]), -kl * l.dot(vp));
        const double n = next.norm();
        if (n > limit) next *= limit / n;
        const Eigen::Vector2d d = next - acc[k];
        acc[k] = next;
        const Eigen::Vector2d P = d.x() * f + d.y() * l;
        v += im * P;
        w += ii * cross(a, P);
      }
    }
    r.body->SetLinearVelocity(v2(v.x(), v.y()));
    r.body->SetAngularVelocity(static_cast<float>(w));
  }

  void step() {
    const double t = static_cast<double>(steps) * dt;
    for (Robot& r : robots) {
      if (r.source) {
        const Twist2 cmd = r.source->command(t, pose(r), twist(r));
        r.command = twist_to_wheels(r.cfg, cmd);
      }
      r.motor.left = motor_update(r.cfg, r.motor.left, r.command.left, dt);
      r.motor.right = motor_update(r.cfg, r.motor.right, r.command.right, dt);
      apply_traction(r);
    }
    ++steps;
    t_step_end = static_cast<double>(steps) * dt;
    world.Step(static_cast<float>(dt), scene.world.velocity_iterations, scene.world.position_iterations);
  }

  // Classifies a fixture pair; false when no robot is involved.
  static bool classify(b2Contact* c, std::tuple<int, int, int>& key) {
    std::uintptr_t a = c->GetFixtureA()->GetUserData().pointer, b = c->GetFixtureB()->GetUserData().pointer;
    if (category_of(a) != kRobot) std::swap(a, b);
    if (category_of(a) != kRobot) return false;
    const int robot = static_cast<int>(index_of(a));
    switch (category_of(b)) {
      case kWall: key = {static_cast<int>(CollisionKind::robot_wall), robot, -1}; return true;
      case kObstacle:
        key = {static_cast<int>(CollisionKind::robot_obstacle), robot, static_cast<int>(index_of(b))};
        return true;
      case kRobot: key = {static_cast<int>(CollisionKind::robot_robot), 0, -1}; return true;
    }
    return false;
  }

  void BeginContact(b2Contact* c) override {
    std::tuple<int, int, int> key;
    if (!classify(c, key)) return;
    if (active[key]++ > 0) return;
    CollisionEvent e;
    e.t = t_step_end;
    e.kind = static_cast<CollisionKind>(std::get<0>(key));
    e.robot = static_cast<RobotId>(std::get<1>(key));
    e.obstacle = std::get<2>(key);
    events.push_back(e);
    switch (e.kind) {
      case CollisionKind::robot_wall: ++counts.robot_wall; break;
      case CollisionKind::robot_obstacle: ++counts.robot_obstacle; break;
      case CollisionKind::robot_robot: ++counts.robot_robot; break;
    }
  }
  void EndContact(b2Contact* c) override {
    std::tuple<int, int, int> key;
    if (!classify(c, key)) return;
    auto it = active.find(key);
    if (it != active.end() && it->second > 0) --it->second;
  }
};

World::World(const Scene& scene) : impl_(std::make_unique<Impl>(scene)) {}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::step() { impl_->step(); }
void World::advance_to(double t) {
  while (time() < t - 0.5 * impl_->dt) impl_->step();
}
double World::time() const { return static_cast<double>(impl_->steps) * impl_->dt; }
std::uint64_t World::steps() const { return impl_->steps; }
double World::dt() const { return impl_->dt; }

void World::set_command(RobotId id, const Twist2& cmd) {
  if (!std::isfinite(cmd.v) || !std::isfinite(cmd.omega)) throw std::invalid_argument("twist command is not finite");
  Robot& r = impl_->robots[static_cast<std::size_t>(id)];
  r.source.reset();
  r.command = twist_to_wheels(r.cfg, cmd);
}

void World::set_wheel_speeds(RobotId id, const WheelSpeeds& s) {
  Robot& r = impl_->robots[static_cast<std::size_t>(id)];
  r.source.reset();
  r.command = {clamp_speed(r.cfg, s.left), clamp_speed(r.cfg, s.right)};
}

void World::set_motion_source(RobotId id, std::unique_ptr<MotionSource> source) {
  impl_->robots[static_cast<std::size_t>(id)].source = std::move(source);
}

void World::teleport(RobotId id, const Pose2& p) {
  Robot& r = impl_->robots[static_cast<std::size_t>(id)];
  r.body->SetTransform(v2(p.x, p.y), static_cast<float>(p.theta));
  r.body->SetLinearVelocity(b2Vec2(0.0f, 0.0f));
  r.body->SetAngularVelocity(0.0f);
  r.motor = {};
  r.command = {};
}

Pose2 World::pose(RobotId id) const { return impl_->pose(impl_->robots[static_cast<std::size_t>(id)]); }
Twist2 World::twist(RobotId id) const { return impl_->twist(impl_->robots[static_cast<std::size_t>(id)]); }
WheelSpeeds World::motor_speeds(RobotId id) const { return impl_->robots[static_cast<std::size_t>(id)].motor; }
WheelSpeeds World::commanded_speeds(RobotId id) const {
  return impl_->robots[static_cast<std::size_t>(id)].command;
}

// The geometry of the mounts is written once, in lfsim/sim/geometry.hpp, and shared
// with the renderer so that ground truth and image agree by construction.
Eigen::Vector3d World::identifier_world() const {
  return identifier_centre_world(pose(RobotId::leader), impl_->robots[0].cfg);
}

Eigen::Vector3d World::identifier_follower() const {
  const Robot& f = impl_->robots[1];
  const Eigen::Vector3d pw = identifier_world();
  const Eigen::Vector2d pf = world_to_follower(impl_->pose(f), 0.5 * f.cfg.footprint[0], pw.head<2>());
  return {pf.x(), pf.y(), pw.z()};
}

Eigen::Isometry3d World::T_world_identifier() const {
  const Pose2 p = pose(RobotId::leader);
  const Eigen::Vector3d fwd(std::cos(p.theta), std::sin(p.theta), 0.0);
  const Eigen::Vector3d right(fwd.y(), -fwd.x(), 0.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = right;
  T.linear().col(1) = Eigen::Vector3d::UnitZ();
  T.linear().col(2) = -fwd;
  T.translation() = identifier_world();
  return T;
}

Eigen::Isometry3d World::T_follower_camera() const { return camera_in_follower(impl_->robots[1].cfg.camera); }

Eigen::Isometry3d World::T_world_camera() const {
  return camera_pose_world(pose(RobotId::follower), impl_->robots[1].cfg);
}

GroundTruth World::truth() const {
  GroundTruth g;
  g.t = time();
  g.leader = pose(RobotId::leader);
  g.follower = pose(RobotId::follower);
  g.leader_twist = twist(RobotId::leader);
  g.follower_twist = twist(RobotId::follower);
  const b2Vec2 lv = impl_->robots[0].body->GetLinearVelocity(), fv = impl_->robots[1].body->GetLinearVelocity();
  g.leader_velocity_world = {lv.x, lv.y};
  g.follower_velocity_world = {fv.x, fv.y};
  g.identifier_world = identifier_world();
  g.identifier_follower = identifier_follower();
  return g;
}

const std::vector<CollisionEvent>& World::collisions() const { return impl_->events; }
CollisionCounts World::collision_counts() const { return impl_->counts; }
const Scene& World::scene() const { return impl_->scene; }

}  // namespace lfsim::sim
