#include "render/mesh.hpp"
#include "lfsim/core/angles.hpp"

#include <cmath>

namespace lfsim::sim::render {

void Mesh::vertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n, const Eigen::Vector2d& uv,
                  const Surface& m) {
  Vertex v{};
  for (int i = 0; i < 3; ++i) {
    v.pos[i] = static_cast<float>(p[i]);
    v.normal[i] = static_cast<float>(n[i]);
    v.albedo[i] = static_cast<float>(m.albedo[i]);
  }
  v.uv[0] = static_cast<float>(uv[0]);
  v.uv[1] = static_cast<float>(uv[1]);
  v.pattern = static_cast<float>(static_cast<int>(m.pattern));
  v.period = static_cast<float>(m.period);
  v_.push_back(v);
}

void Mesh::quad(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                const Eigen::Vector3d& p3, const Surface& m) {
  const Eigen::Vector3d e1 = (p1 - p0).normalized();
  const Eigen::Vector3d n = e1.cross(p3 - p0).normalized();
  const Eigen::Vector3d e2 = n.cross(e1);
  auto uv = [&](const Eigen::Vector3d& p) { return Eigen::Vector2d(p.dot(e1), p.dot(e2)); };
  for (const Eigen::Vector3d* p : {&p0, &p1, &p2, &p0, &p2, &p3}) vertex(*p, n, uv(*p), m);
}

void Mesh::quad_grid(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                     const Eigen::Vector3d& p3, int nu, int nv, const Surface& m) {
  auto at = [&](int i, int j) {
    const double a = static_cast<double>(i) / nu, b = static_cast<double>(j) / nv;
    return Eigen::Vector3d((1 - a) * (1 - b) * p0 + a * (1 - b) * p1 + a * b * p2 + (1 - a) * b * p3);
  };
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) quad(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1), m);
  }
}

void Mesh::box(const Eigen::Vector3d& c, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
               const Eigen::Vector3d& h, const Surface& m, bool bottom) {
  auto face = [&](const Eigen::Vector3d& n, const Eigen::Vector3d& s, const Eigen::Vector3d& t) {
    const Eigen::Vector3d o = c + n;
    quad(o - s - t, o + s - t, o + s + t, o - s + t, m);
  };
  face(a, b, h);
  face(-a, h, b);
  face(b, h, a);
  face(-b, a, h);
  face(h, a, b);
  if (bottom) face(-h, b, a);
}

void Mesh::cylinder(const Eigen::Vector3d& base, const Eigen::Vector3d& axis, double radius,
                    double length, int segments, const Surface& m) {
  const Eigen::Vector3d u = axis.unitOrthogonal(), w = axis.cross(u);
  const Eigen::Vector3d top = base + length * axis;
  for (int i = 0; i < segments; ++i) {
    const double a0 = 2.0 * kPi * i / segments, a1 = 2.0 * kPi * (i + 1) / segments;
    const Eigen::Vector3d r0 = radius * (std::cos(a0) * u + std::sin(a0) * w);
    const Eigen::Vector3d r1 = radius * (std::cos(a1) * u + std::sin(a1) * w);
    const Eigen::Vector3d n0 = r0.normalized(), n1 = r1.normalized();
    const double s0 = radius * a0, s1 = radius * a1;
    // Side: smooth normals, uv = (arc length, height).
    vertex(base + r0, n0, {s0, 0.0}, m);
    vertex(base + r1, n1, {s1, 0.0}, m);
    vertex(top + r1, n1, {s1, length}, m);
    vertex(base + r0, n0, {s0, 0.0}, m);
    vertex(top + r1, n1, {s1, length}, m);
    vertex(top + r0, n0, {s0, length}, m);
    // Caps.
    vertex(top, axis, {0.0, 0.0}, m);
    vertex(top + r0, axis, {r0.dot(u), r0.dot(w)}, m);
    vertex(top + r1, axis, {r1.dot(u), r1.dot(w)}, m);
    vertex(base, -axis, {0.0, 0.0}, m);
    vertex(base + r1, -axis, {r1.dot(u), r1.dot(w)}, m);
    vertex(base + r0, -axis, {r0.dot(u), r0.dot(w)}, m);
  }
}

void Mesh::ellipsoid(const Eigen::Vector3d& c, const Eigen::Vector3d& semi, int slices, int stacks,
                     const Surface& m) {
  auto point = [&](int i, int j, Eigen::Vector3d& p, Eigen::Vector3d& n) {
    const double phi = kPi * j / stacks - kPi / 2, lam = 2.0 * kPi * i / slices;
    const Eigen::Vector3d s(std::cos(phi) * std::cos(lam), std::cos(phi) * std::sin(lam), std::sin(phi));
    p = c + semi.cwiseProduct(s);
    n = s.cwiseQuotient(semi).normalized();  // gradient of the implicit surface
  };
  for (int j = 0; j < stacks; ++j) {
    for (int i = 0; i < slices; ++i) {
      Eigen::Vector3d p[4], n[4];
      point(i, j, p[0], n[0]);
      point(i + 1, j, p[1], n[1]);
      point(i + 1, j + 1, p[2], n[2]);
      point(i, j + 1, p[3], n[3]);
      const int order[6] = {0, 1, 2, 0, 2, 3};
      for (int k : order) vertex(p[k], n[k], {p[k].x(), p[k].y()}, m);
    }
  }
}

}  // namespace lfsim::sim::render
