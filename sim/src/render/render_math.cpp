// Intrinsics, distortion, colour temperature, lighting schedule and label JSON:
// the renderer's maths that needs no GL context.
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/core/angles.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lfsim::sim {

Eigen::Matrix3d Intrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

bool Intrinsics::distorted() const {
  return std::any_of(dist.begin(), dist.end(), [](double d) { return d != 0.0; });
}

Intrinsics resolve_intrinsics(const CameraOptics& optics) {
  Intrinsics in;
  in.width = optics.width;
  in.height = optics.height;
  if (optics.fx > 0.0) {
    in.fx = optics.fx;
    in.fy = optics.fy > 0.0 ? optics.fy : optics.fx;
  } else {
    // The horizontal field of view spans the outer edges of the outer pixels: width px.
    in.fx = 0.5 * optics.width / std::tan(0.5 * optics.hfov_deg * kPi / 180.0);
    in.fy = optics.fy > 0.0 ? optics.fy : in.fx;
  }
  in.cx = optics.cx >= 0.0 ? optics.cx : 0.5 * (optics.width - 1);
  in.cy = optics.cy >= 0.0 ? optics.cy : 0.5 * (optics.height - 1);
  in.dist = optics.dist;
  return in;
}

Eigen::Vector2d distort_normalised(const std::array<double, 5>& d, const Eigen::Vector2d& p) {
  // OpenCV's model (calib3d, "Detailed description"): radial 1 + k1 r^2 + k2 r^4 + k3 r^6,
  // tangential 2 p1 x y + p2 (r^2 + 2 x^2), p1 (r^2 + 2 y^2) + 2 p2 x y.
  const double x = p.x(), y = p.y(), r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  return {x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x),
          y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y};
}

std::optional<Eigen::Vector2d> undistort_normalised(const std::array<double, 5>& d,
                                                    const Eigen::Vector2d& target) {
  Eigen::Vector2d p = target;
  for (int it = 0; it < 50; ++it) {
    const double x = p.x(), y = p.y(), r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double dradial = d[0] + r2 * (2.0 * d[1] + 3.0 * r2 * d[4]);  // d radial / d r2
    const Eigen::Vector2d f = distort_normalised(d, p) - target;
    if (f.norm() < 1e-12) return p;
    Eigen::Matrix2d J;
    J(0, 0) = radial + 2.0 * x * x * dradial + 2.0 * d[2] * y + 6.0 * d[3] * x;
    J(0, 1) = 2.0 * x * y * dradial + 2.0 * d[2] * x + 2.0 * d[3] * y;
    J(1, 0) = 2.0 * x * y * dradial + 2.0 * d[2] * x + 2.0 * d[3] * y;
    J(1, 1) = radial + 2.0 * y * y * dradial + 6.0 * d[2] * y + 2.0 * d[3] * x;
    if (std::abs(J.determinant()) < 1e-9) return std::nullopt;
    p -= J.inverse() * f;
    if (!p.allFinite() || p.norm() > 1e3) return std::nullopt;
  }
  if ((distort_normalised(d, p) - target).norm() < 1e-10) return p;
  return std::nullopt;
}

std::optional<Eigen::Vector2d> project_camera_point(const Intrinsics& in, const Eigen::Vector3d& pc) {
  if (!(pc.z() > 0.0)) return std::nullopt;
  const Eigen::Vector2d xd = distort_normalised(in.dist, {pc.x() / pc.z(), pc.y() / pc.z()});
  return Eigen::Vector2d(in.fx * xd.x() + in.cx, in.fy * xd.y() + in.cy);
}

namespace {

// Planckian locus chromaticity, cubic-spline fit of Kim et al. (2002), valid 1667-25000 K.
Eigen::Vector3d planck_rgb_raw(double T) {
  T = std::clamp(T, 1667.0, 25000.0);
  const double t1 = 1e3 / T, t2 = t1 * t1, t3 = t2 * t1;  // in units of 1000 K^-1
  const double x = T <= 4000.0 ? -0.2661239 * t3 - 0.2343589 * t2 + 0.8776956 * t1 + 0.179910
                               : -3.0258469 * t3 + 2.1070379 * t2 + 0.2226347 * t1 + 0.240390;
  const double x2 = x * x, x3 = x2 * x;
  const double y = T <= 2222.0   ? -1.1063814 * x3 - 1.34811020 * x2 + 2.18555832 * x - 0.20219683
                   : T <= 4000.0 ? -0.9549476 * x3 - 1.37418593 * x2 + 2.09137015 * x - 0.16748867
                                 : 3.0817580 * x3 - 5.87338670 * x2 + 3.75112997 * x - 0.37001483;
  const Eigen::Vector3d XYZ(x / y, 1.0, (1.0 - x - y) / y);
  Eigen::Matrix3d M;  // XYZ -> linear sRGB (Rec. 709 primaries, D65)
  M << 3.2404542, -1.5371385, -0.4985314, -0.9692660, 1.8760108, 0.0415560, 0.0556434,
      -0.2040259, 1.0572252;
  return (M * XYZ).cwiseMax(0.0);
}

Eigen::Vector3d light_rgb(const Light& l, double scale, double temperature_override) {
  const double T = temperature_override > 0.0 ? temperature_override : l.colour_temperature_k;
  return l.intensity * scale * colour_temperature_rgb(T);
}

}  // namespace

Eigen::Vector3d colour_temperature_rgb(double kelvin) {
  static const Eigen::Vector3d white = planck_rgb_raw(6500.0);
  const Eigen::Vector3d c = planck_rgb_raw(kelvin).cwiseQuotient(white);
  const double luminance = 0.2126 * c.x() + 0.7152 * c.y() + 0.0722 * c.z();
  return c / luminance;
}

std::vector<LightState> lights_at(const LightingConfig& lighting, double t) {
  std::vector<LightingEvent> events = lighting.schedule;
  std::stable_sort(events.begin(), events.end(),
                   [](const LightingEvent& a, const LightingEvent& b) { return a.t < b.t; });
  const std::size_t n = lighting.lights.size();
  // The current ramp: value(time) = from + (to - from) * clamp((time - t0) / ramp, 0, 1).
  std::vector<Eigen::Vector3d> from(n), to(n);
  for (std::size_t i = 0; i < n; ++i) from[i] = to[i] = light_rgb(lighting.lights[i], 1.0, 0.0);
  double t0 = 0.0, ramp = 0.0, temperature = 0.0;
  auto value = [&](std::size_t i, double time) {
    const double a = ramp > 0.0 ? std::clamp((time - t0) / ramp, 0.0, 1.0) : (time >= t0 ? 1.0 : 0.0);
    return Eigen::Vector3d(from[i] + a * (to[i] - from[i]));
  };
  for (const LightingEvent& e : events) {
    if (e.t > t) break;
    if (e.colour_temperature_k > 0.0) temperature = e.colour_temperature_k;
    for (std::size_t i = 0; i < n; ++i) {
      from[i] = value(i, e.t);
      to[i] = light_rgb(lighting.lights[i], e.scale, temperature);
    }
    t0 = e.t;
    ramp = e.ramp_s;
  }
  std::vector<LightState> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Light& l = lighting.lights[i];
    LightState s;
    s.type = l.type;
    s.direction = Eigen::Vector3d(l.direction[0], l.direction[1], l.direction[2]);
    if (l.type == "directional") {
      if (s.direction.norm() < 1e-12) {
        throw std::invalid_argument("lighting.lights[" + std::to_string(i) +
                                    "].direction: must not be the zero vector");
      }
      s.direction.normalize();
    }
    s.position = Eigen::Vector3d(l.position[0], l.position[1], l.position[2]);
    s.rgb = value(i, t);
    out.push_back(s);
  }
  return out;
}

namespace {
nlohmann::json vec(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }
nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
nlohmann::json pose(const Pose2& p) { return {{"x", p.x}, {"y", p.y}, {"theta", p.theta}}; }
}  // namespace

nlohmann::json FrameLabels::to_json() const {
  using nlohmann::json;
  json j;
  j["t"] = t;
  j["frame"] = frame;
  const Eigen::Matrix3d k = intrinsics.K();
  json K = json::array(), T = json::array();
  for (int r = 0; r < 3; ++r) K.push_back({k(r, 0), k(r, 1), k(r, 2)});
  for (int r = 0; r < 4; ++r)
    T.push_back({T_camera_world(r, 0), T_camera_world(r, 1), T_camera_world(r, 2), T_camera_world(r, 3)});
  j["camera"] = {{"K", K},
                 {"dist", intrinsics.dist},
                 {"T_camera_world", T},
                 {"width", intrinsics.width},
                 {"height", intrinsics.height},
                 {"effects", camera_effects}};
  j["robots"] = {{"leader", pose(leader)}, {"follower", pose(follower)}};
  json id;
  id["centre_world"] = vec(identifier_centre_world);
  id["centre_px"] = centre_px ? vec(*centre_px) : json(nullptr);
  if (grid_px) {
    json g = json::array();
    for (const Eigen::Vector2d& p : *grid_px) g.push_back(vec(p));
    id["grid_px"] = g;
  } else {
    id["grid_px"] = nullptr;
  }
  id["visible"] = visible;
  id["occluded_fraction"] = occluded_fraction;
  if (grid_occluded) id["grid_occluded"] = *grid_occluded;
  id["block_px"] = block_px;
  if (tag) {
    json corners = nullptr;
    if (tag->corners_px) {
      corners = json::array();
      for (const Eigen::Vector2d& p : *tag->corners_px) corners.push_back(vec(p));
    }
    id["tag"] = {{"kind", tag->kind}, {"family", tag->family}, {"id", tag->id}, {"corners_px", corners}};
    if (tag->corners_occluded) id["tag"]["corners_occluded"] = *tag->corners_occluded;
  }
  j["identifier"] = id;
  j["relative"] = {{"x", relative.x()}, {"y", relative.y()}};
  const IdentifierConfig& look = identifier_look;
  j["appearance"] = {{"leader_colour", leader_colour},
                     {"identifier",
                      {{"frame_colour", look.frame_colour},
                       {"border_m", look.border_m},
                       {"inks", look.inks},
                       {"block_size_m", look.block_size_m},
                       {"block_aspect", look.block_aspect},
                       {"material", look.material},
                       {"specular", look.specular},
                       {"shininess", look.shininess}}}};
  if (tag) {
    j["appearance"]["identifier"]["kind"] = look.kind;
    j["appearance"]["identifier"]["tag_size_m"] = look.tag_size_m;
  }
  if (!render_backend.empty()) j["render"] = {{"backend", render_backend}};
  if (!render_platform.empty()) j["render"]["platform"] = render_platform;
  return j;
}

}  // namespace lfsim::sim
