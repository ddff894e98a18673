#include "lfsim/vision/calibration.hpp"

#include <Eigen/Dense>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace lfsim::vision {
namespace {

[[noreturn]] void refuse(const std::string& what) { throw std::invalid_argument(what); }

// Hartley's normalisation: translate the centroid to the origin and scale so that the
// mean distance from it is sqrt(2). Returns T with p_normalised = T p (homogeneous).
Eigen::Matrix3d normalising_transform(const std::vector<Eigen::Vector2d>& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& q : p) c += q;
  c /= static_cast<double>(p.size());
  double mean_dist = 0.0;
  for (const auto& q : p) mean_dist += (q - c).norm();
  mean_dist /= static_cast<double>(p.size());
  const double s = std::sqrt(2.0) / mean_dist;
  Eigen::Matrix3d T;
  T << s, 0.0, -s * c.x(), 0.0, s, -s * c.y(), 0.0, 0.0, 1.0;
  return T;
}

// Indices of the points that have no kept point within `tol` before them in the order
// of increasing x (then index). Kept points are hashed into square cells of side `tol`:
// kept points lie more than `tol` apart, so a cell holds at most a few of them and a point
// meets only its 3 x 3 cells. O(n log n) whatever the input, also for thousands of
// repeats of a few points or thousands of points on one vertical line.
std::vector<std::size_t> distinct_points(const std::vector<Eigen::Vector2d>& p, double tol) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return p[a].x() < p[b].x() || (p[a].x() == p[b].x() && a < b);
  });
  const double cell = tol > 0.0 ? tol : 1.0;
  // Far-out coordinates clamp into the outermost cells: still correct (the distance is
  // always checked), only slower for inputs no calibration has.
  constexpr double kMaxCell = 1e15;
  const auto cell_of = [&](double x) {
    const double c = std::floor(x / cell);
    return std::isnan(c) ? std::int64_t{0} : static_cast<std::int64_t>(std::clamp(c, -kMaxCell, kMaxCell));
  };
  std::map<std::pair<std::int64_t, std::int64_t>, std::vector<std::size_t>> kept_in_cell;
  std::vector<bool> duplicate(p.size(), false);
  for (const std::size_t i : order) {
    const std::int64_t cx = cell_of(p[i].x()), cy = cell_of(p[i].y());
    for (std::int64_t dx = -1; dx <= 1 && !duplicate[i]; ++dx) {
      for (std::int64_t dy = -1; dy <= 1 && !duplicate[i]; ++dy) {
        const auto it = kept_in_cell.find({cx + dx, cy + dy});
        if (it == kept_in_cell.end()) continue;
        for (const std::size_t o : it->second) {
          if ((p[i] - p[o]).norm() <= tol) {
            duplicate[i] = true;
            break;
          }
        }
      }
    }
    if (!duplicate[i]) kept_in_cell[{cx, cy}].push_back(i);
  }
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!duplicate[i]) keep.push_back(i);
  return keep;
}

// Ratio of the smaller to the larger principal spread of a point set (0: on one line).
double spread_ratio(const std::vector<Eigen::Vector2d>& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& q : p) c += q;
  c /= static_cast<double>(p.size());
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (const auto& q : p) S += (q - c) * (q - c).transpose();
  const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(S).eigenvalues();
  if (!(ev(1) > 0.0)) return 0.0;
  return std::sqrt(std::max(ev(0), 0.0) / ev(1));
}

// Height of triangle (a, b, c) over its longest side, relative to that side.
double triangle_flatness(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  if (longest == 0.0) return 0.0;
  const Eigen::Vector2d e1 = b - a, e2 = c - a;
  const double twice_area = std::abs(e1.x() * e2.y() - e1.y() * e2.x());
  return twice_area / (longest * longest);
}

void check_side(const std::vector<Eigen::Vector2d>& p, double dup_tol, const char* dup_unit,
                const char* where, const CalibrationOptions& opts) {
  const std::vector<std::size_t> keep = distinct_points(p, dup_tol);
  if (keep.size() < 4) {
    std::ostringstream os;
    os << "only " << keep.size() << " distinct " << where << " points among " << p.size()
       << " (points closer than " << dup_tol << ' ' << dup_unit
       << " count as one); a homography needs at least 4";
    refuse(os.str());
  }
  std::vector<Eigen::Vector2d> q;
  q.reserve(keep.size());
  for (std::size_t i : keep) q.push_back(p[i]);
  if (spread_ratio(q) < opts.collinearity_tolerance) {
    std::ostringstream os;
    os << "all " << p.size() << " points lie on one line in the " << where
       << "; a homography needs 4 points with no 3 on a line";
    refuse(os.str());
  }
  if (keep.size() == 4) {
    for (std::size_t a = 0; a < 4; ++a)
      for (std::size_t b = a + 1; b < 4; ++b)
        for (std::size_t c = b + 1; c < 4; ++c) {
          if (triangle_flatness(q[a], q[b], q[c]) < opts.collinearity_tolerance) {
            std::ostringstream os;
            os << "points " << keep[a] + 1 << ", " << keep[b] + 1 << " and " << keep[c] + 1
               << " lie on one line in the " << where
               << "; with 4 distinct points, no 3 may be collinear";
            refuse(os.str());
          }
        }
  }
}

using Vec8 = Eigen::Matrix<double, 8, 1>;
using Mat8 = Eigen::Matrix<double, 8, 8>;

// The Gauss-Newton system of F: H = J^T J and g = J^T r (eq. (11)), accumulated point
// by point so that LM never stores the 2n x 8 Jacobian.
struct NormalEquations {
  Mat8 H = Mat8::Zero();
  Vec8 g = Vec8::Zero();
};

// One point's plane residual (X_m - x, Y_m - y) of eq. (9) and its two Jacobian rows
// d/dm from eq. (11). False if the pixel has no position (w = 0, not finite, or behind
// the camera).
bool plane_point(const std::array<double, 8>& m, int depth_sign, const Correspondence& c, Eigen::Vector2d& r,
                 Vec8* row_x, Vec8* row_y) {
  const Eq10Partials p = eq10_partials(m, c.u, c.v);
  const double d = m[6] * p.X + m[7] * p.Y + 1.0;
  if (p.w == 0.0 || !std::isfinite(p.X) || !std::isfinite(p.Y) || !(d * depth_sign > 0.0)) return false;
  r(0) = p.X - c.x;
  r(1) = p.Y - c.y;
  if (!row_x) return true;
  // Eq. (11) applied per residual: da1/dm1 = 1, db1/dm2 = 1, dc1/dm3 = -1, da2/dm4 = 1,
  // db2/dm5 = 1, dc2/dm6 = -1, d(a1, a2)/dm7 = (-u, -v), d(b1, b2)/dm8 = (-u, -v).
  for (int k = 0; k < 2; ++k) {
    const auto d10 = p.d.row(k);  // a1 b1 c1 a2 b2 c2
    Vec8& row = k == 0 ? *row_x : *row_y;
    row << d10(0), d10(1), -d10(2), d10(3), d10(4), -d10(5), -(c.u * d10(0) + c.v * d10(3)),
        -(c.u * d10(1) + c.v * d10(4));
  }
  return true;
}

// One plane point's reprojection residual (u_hat - u, v_hat - v) of eq. (3) and its
// derivatives: du_hat/dm = (x, y, 1, 0, 0, 0, -u_hat x, -u_hat y) / D and dv_hat/dm =
// (0, 0, 0, x, y, 1, -v_hat x, -v_hat y) / D with D = m7 x + m8 y + 1; if `dp` is given,
// also d(u_hat, v_hat)/d(x, y) = [m1 - u_hat m7, m2 - u_hat m8; m4 - v_hat m7,
// m5 - v_hat m8] / D. False for a plane point behind the camera.
bool image_point(const std::array<double, 8>& m, int depth_sign, double x, double y, double u, double v,
                 Eigen::Vector2d& r, Vec8* ru, Vec8* rv, Eigen::Matrix2d* dp = nullptr) {
  const double D = m[6] * x + m[7] * y + 1.0;
  if (!(D * depth_sign > 0.0)) return false;
  const double iD = 1.0 / D;
  const double uh = (m[0] * x + m[1] * y + m[2]) * iD, vh = (m[3] * x + m[4] * y + m[5]) * iD;
  r(0) = uh - u;
  r(1) = vh - v;
  if (ru) {
    *ru << x * iD, y * iD, iD, 0.0, 0.0, 0.0, -uh * x * iD, -uh * y * iD;
    *rv << 0.0, 0.0, 0.0, x * iD, y * iD, iD, -vh * x * iD, -vh * y * iD;
  }
  if (dp) *dp << (m[0] - uh * m[6]) * iD, (m[1] - uh * m[7]) * iD, (m[3] - vh * m[6]) * iD, (m[4] - vh * m[7]) * iD;
  return true;
}

// Residuals and, optionally, the Jacobian of eqs. (9)-(11) and/or the normal equations.
// Returns the index of the first point without a position (w = 0, not finite, or
// behind the camera), or -1.
long evaluate(const std::array<double, 8>& m, int depth_sign, const std::vector<Correspondence>& pts,
              Eigen::VectorXd& r, Eigen::MatrixXd* J, NormalEquations* ne = nullptr) {
  const long n = static_cast<long>(pts.size());
  r.resize(2 * n);
  if (J) J->resize(2 * n, 8);
  if (ne) *ne = NormalEquations{};
  const bool rows = J || ne;
  Eigen::Vector2d ri;
  Vec8 row[2];
  for (long i = 0; i < n; ++i) {
    if (!plane_point(m, depth_sign, pts[static_cast<std::size_t>(i)], ri, rows ? &row[0] : nullptr, &row[1]))
      return i;
    r.segment<2>(2 * i) = ri;
    if (!rows) continue;
    for (int k = 0; k < 2; ++k) {
      if (J) J->row(2 * i + k) = row[k].transpose();
      if (ne) {
        ne->H.noalias() += row[k] * row[k].transpose();
        ne->g += r(2 * i + k) * row[k];
      }
    }
  }
  return -1;
}

// Reprojection residuals of every point (image_point()), for
// RefineObjective::kReprojectionError. Fails for a plane point behind the camera.
long evaluate_image(const std::array<double, 8>& m, int depth_sign, const std::vector<Correspondence>& pts,
                    Eigen::VectorXd& r, Eigen::MatrixXd* J, NormalEquations* ne = nullptr) {
  const long n = static_cast<long>(pts.size());
  r.resize(2 * n);
  if (J) J->resize(2 * n, 8);
  if (ne) *ne = NormalEquations{};
  const bool rows = J || ne;
  Eigen::Vector2d ri;
  Vec8 ru, rv;
  for (long i = 0; i < n; ++i) {
    const Correspondence& c = pts[static_cast<std::size_t>(i)];
    if (!image_point(m, depth_sign, c.x, c.y, c.u, c.v, ri, rows ? &ru : nullptr, &rv)) return i;
    r.segment<2>(2 * i) = ri;
    if (!rows) continue;
    if (J) {
      J->row(2 * i) = ru.transpose();
      J->row(2 * i + 1) = rv.transpose();
    }
    if (ne) {
      ne->H.noalias() += ru * ru.transpose() + rv * rv.transpose();
      ne->g += r(2 * i) * ru + r(2 * i + 1) * rv;
    }
  }
  return -1;
}

std::string point_text(const std::vector<Correspondence>& pts, long i) {
  const Correspondence& c = pts[static_cast<std::size_t>(i)];
  std::ostringstream os;
  os << "point " << i + 1 << " (x " << c.x << " m, y " << c.y << " m, u " << c.u << " px, v " << c.v
     << " px)";
  return os.str();
}

// --- RefineObjective::kJoint: errors in both the pixels and the positions ---
//
// The unknowns are m and, for every point with both sigmas > 0, its true position p_i
// (a "free" point). A point with sigma_m = 0 has p_i = (x_i, y_i) exactly and keeps only
// its image residual; a point with sigma_px = 0 has p_i fixed by its exact pixel through
// eq. (8) and keeps only its plane residual. Each free point couples with m alone, so the
// Gauss-Newton system is an arrow matrix [U W; W^T V] with 2x2 blocks V_i, which LM
// solves by the Schur complement on m (Hartley and Zisserman, sec. A6.3): O(n) per step.
enum class PointKind : unsigned char { kFree, kExactPosition, kExactPixel };

struct JointSystem {
  Mat8 U = Mat8::Zero();  // sum A_i^T A_i over every residual's m-derivatives
  Vec8 g = Vec8::Zero();  // d F / d m
  std::vector<Eigen::Matrix2d> V;                 // per free point: B_i^T B_i
  std::vector<Eigen::Matrix<double, 8, 2>> W;     // per free point: A_i^T B_i
  std::vector<Eigen::Vector2d> gp;                // per free point: d F / d p_i
};

struct JointProblem {
  const std::vector<Correspondence>& pts;
  std::vector<PointKind> kind;
  std::vector<double> w_px, w_m;  // 1 / sigma (0 where the sigma is 0)
};

// F = 1/2 sum of squared weighted residuals at (m, p), and optionally its system.
// Points of kind kExactPixel get p_i written (their position through eq. (8)). Returns
// the index of the first point without a valid position, or -1.
long evaluate_joint(const std::array<double, 8>& m, int depth_sign, const JointProblem& jp,
                    std::vector<Eigen::Vector2d>& p, double& F, JointSystem* sys) {
  const std::size_t n = jp.pts.size();
  F = 0.0;
  if (sys) {
    sys->U.setZero();
    sys->g.setZero();
    sys->V.assign(n, Eigen::Matrix2d::Zero());
    sys->W.assign(n, Eigen::Matrix<double, 8, 2>::Zero());
    sys->gp.assign(n, Eigen::Vector2d::Zero());
  }
  Eigen::Vector2d r;
  Vec8 a[2];
  Eigen::Matrix2d B;
  for (std::size_t i = 0; i < n; ++i) {
    const Correspondence& c = jp.pts[i];
    if (jp.kind[i] == PointKind::kExactPixel) {
      if (!plane_point(m, depth_sign, c, r, sys ? &a[0] : nullptr, &a[1])) return static_cast<long>(i);
      p[i] = Eigen::Vector2d(c.x, c.y) + r;
      r *= jp.w_m[i];
      F += 0.5 * r.squaredNorm();
      if (!sys) continue;
      for (int k = 0; k < 2; ++k) {
        a[k] *= jp.w_m[i];
        sys->U.noalias() += a[k] * a[k].transpose();
        sys->g += r(k) * a[k];
      }
      continue;
    }
    const bool free = jp.kind[i] == PointKind::kFree;
    if (!image_point(m, depth_sign, p[i].x(), p[i].y(), c.u, c.v, r, sys ? &a[0] : nullptr, &a[1],
                     sys && free ? &B : nullptr))
      return static_cast<long>(i);
    r *= jp.w_px[i];
    F += 0.5 * r.squaredNorm();
    if (free) {
      const Eigen::Vector2d rp = jp.w_m[i] * (p[i] - Eigen::Vector2d(c.x, c.y));
      F += 0.5 * rp.squaredNorm();
      if (sys) {
        B *= jp.w_px[i];
        const double wm2 = jp.w_m[i] * jp.w_m[i];
        sys->V[i] = B.transpose() * B + wm2 * Eigen::Matrix2d::Identity();
        sys->gp[i] = B.transpose() * r + jp.w_m[i] * rp;
      }
    }
    if (!sys) continue;
    for (int k = 0; k < 2; ++k) {
      a[k] *= jp.w_px[i];
      sys->U.noalias() += a[k] * a[k].transpose();
      sys->g += r(k) * a[k];
      if (free) sys->W[i].noalias() += a[k] * B.row(k);
    }
  }
  return -1;
}

// The resolved sigmas of every point; refuses bad ones.
JointProblem joint_problem(const std::vector<Correspondence>& pts, const CalibrationOptions& opts) {
  JointProblem jp{pts, {}, {}, {}};
  if (!opts.point_sigmas.empty() && opts.point_sigmas.size() != pts.size()) {
    std::ostringstream os;
    os << "calibration options: " << opts.point_sigmas.size() << " point sigmas for " << pts.size()
       << " correspondences";
    refuse(os.str());
  }
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const PointSigma& s = opts.point_sigmas.empty() ? opts.sigma : opts.point_sigmas[i];
    if (!(std::isfinite(s.px) && s.px >= 0.0 && std::isfinite(s.m) && s.m >= 0.0) || (s.px == 0.0 && s.m == 0.0)) {
      std::ostringstream os;
      os << "point " << i + 1 << ": sigma_px " << s.px << " px and sigma_m " << s.m
         << " m: each must be finite and >= 0, and not both 0";
      refuse(os.str());
    }
    jp.kind.push_back(s.m == 0.0 ? PointKind::kExactPosition : s.px == 0.0 ? PointKind::kExactPixel : PointKind::kFree);
    jp.w_px.push_back(s.px > 0.0 ? 1.0 / s.px : 0.0);
    jp.w_m.push_back(s.m > 0.0 ? 1.0 / s.m : 0.0);
  }
  return jp;
}

// Levenberg-Marquardt on the joint objective from m (the LS fit) and p = the measured
// positions; the same damping, scaling and stopping rules as the 8-parameter loop in
// calibrate(). Fills res.lm, objective_ls/lm, f_history, iterations, accepted_steps,
// stop_reason and latent_positions.
void refine_joint(const std::vector<Correspondence>& pts, const CalibrationOptions& opts, CalibrationResult& res) {
  const JointProblem jp = joint_problem(pts, opts);
  const int ds = res.ls.depth_sign;
  const std::size_t n = pts.size();
  std::array<double, 8> m = res.ls.m;
  std::vector<Eigen::Vector2d> p(n), p_new(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = Eigen::Vector2d(pts[i].x, pts[i].y);
  double F = 0.0, F_new = 0.0;
  JointSystem sys, sys_new;
  if (const long bad = evaluate_joint(m, ds, jp, p, F, &sys); bad >= 0) {
    refuse("inconsistent correspondences: under the least-squares fit " + point_text(pts, bad) +
           " has no position on the plane (its pixel is at or beyond the horizon)");
  }
  res.objective_ls = F;
  res.f_history.push_back(F);
  const auto diag_or_one = [](double d) { return d > 0.0 ? d : 1.0; };
  double lambda = opts.initial_lambda;
  res.stop_reason = opts.refine ? "iteration limit" : "refinement off";
  while (opts.refine && res.iterations < opts.max_iterations) {
    if (F == 0.0) {
      res.stop_reason = "zero error";
      break;
    }
    // Marquardt's scaling: every unknown in units of its own curvature.
    Vec8 scale;
    for (int k = 0; k < 8; ++k) scale(k) = 1.0 / std::sqrt(diag_or_one(sys.U(k, k)));
    double grad = scale.cwiseProduct(sys.g).lpNorm<Eigen::Infinity>();
    for (std::size_t i = 0; i < n; ++i) {
      if (jp.kind[i] != PointKind::kFree) continue;
      for (int k = 0; k < 2; ++k) grad = std::max(grad, std::abs(sys.gp[i](k)) / std::sqrt(diag_or_one(sys.V[i](k, k))));
    }
    if (grad <= opts.gradient_tolerance) {
      res.stop_reason = "small gradient";
      break;
    }
    ++res.iterations;
    // Damped system, reduced to m: S dm = b with S = U* - sum W_i V_i*^-1 W_i^T and
    // b = -g + sum W_i V_i*^-1 g_i; then dp_i = V_i*^-1 (-g_i - W_i^T dm).
    Mat8 S = sys.U;
    S.diagonal() += lambda * sys.U.diagonal().unaryExpr(diag_or_one);
    Vec8 b = -sys.g;
    std::vector<Eigen::Matrix2d> Vinv(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (jp.kind[i] != PointKind::kFree) continue;
      Eigen::Matrix2d Vd = sys.V[i];
      Vd.diagonal() += lambda * sys.V[i].diagonal().unaryExpr(diag_or_one);
      Vinv[i] = Vd.inverse();
      const Eigen::Matrix<double, 8, 2> WV = sys.W[i] * Vinv[i];
      S.noalias() -= WV * sys.W[i].transpose();
      b.noalias() += WV * sys.gp[i];
    }
    const Mat8 Ss = scale.asDiagonal() * S * scale.asDiagonal();
    const Vec8 dm = scale.cwiseProduct(Ss.ldlt().solve(scale.cwiseProduct(b)));
    double step_norm2 = (dm.cwiseQuotient(scale)).squaredNorm(), param_norm2 = 0.0;
    for (int k = 0; k < 8; ++k) param_norm2 += std::pow(m[static_cast<std::size_t>(k)] / scale(k), 2);
    // The decrease the Gauss-Newton model predicts: -(g . d) - 1/2 d^T H d.
    double predicted = -sys.g.dot(dm) - 0.5 * dm.dot(sys.U * dm);
    bool finite = dm.allFinite();
    for (std::size_t i = 0; i < n; ++i) {
      p_new[i] = p[i];
      if (jp.kind[i] != PointKind::kFree) continue;
      const Eigen::Vector2d dp = Vinv[i] * (-sys.gp[i] - sys.W[i].transpose() * dm);
      finite = finite && dp.allFinite();
      p_new[i] += dp;
      const Eigen::Vector2d curv = sys.V[i].diagonal().unaryExpr(diag_or_one).cwiseSqrt();
      step_norm2 += dp.cwiseProduct(curv).squaredNorm();
      param_norm2 += p[i].cwiseProduct(curv).squaredNorm();
      predicted -= sys.gp[i].dot(dp) + dm.dot(sys.W[i] * dp) + 0.5 * dp.dot(sys.V[i] * dp);
    }
    const bool small_step =
        !finite || std::sqrt(step_norm2) <= opts.step_tolerance * (std::sqrt(param_norm2) + opts.step_tolerance);
    const bool small_prediction = predicted <= opts.f_tolerance * F;

    std::array<double, 8> m_new = m;
    for (int k = 0; k < 8; ++k) m_new[static_cast<std::size_t>(k)] += dm(k);
    const bool valid = finite && evaluate_joint(m_new, ds, jp, p_new, F_new, &sys_new) < 0;
    if (valid && F_new < F) {
      const double decrease = F - F_new;
      m = m_new;
      p.swap(p_new);
      std::swap(sys, sys_new);
      F = F_new;
      ++res.accepted_steps;
      res.f_history.push_back(F);
      lambda = std::max(lambda * opts.lambda_down, 1e-300);
      if (decrease <= opts.f_tolerance * (F + decrease) || small_prediction) {
        res.stop_reason = "small change in F";
        break;
      }
      if (small_step) {
        res.stop_reason = "small step";
        break;
      }
    } else {
      if (small_step) {
        res.stop_reason = "small step";
        break;
      }
      if (small_prediction) {
        res.stop_reason = "small change in F";
        break;
      }
      lambda *= opts.lambda_up;
      if (lambda > opts.max_lambda) {
        res.stop_reason = "damping limit";
        break;
      }
    }
  }
  res.lm.m = m;
  res.lm.depth_sign = ds;
  res.objective_lm = F;
  res.latent_positions = p;
}

}  // namespace

void check_correspondences(const std::vector<Correspondence>& points, const CalibrationOptions& opts) {
  if (points.size() < 4) {
    std::ostringstream os;
    os << "need at least 4 correspondences, got " << points.size();
    refuse(os.str());
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Correspondence& c = points[i];
    const double vals[4] = {c.x, c.y, c.u, c.v};
    const char* names[4] = {"x", "y", "u", "v"};
    for (int k = 0; k < 4; ++k) {
      if (!std::isfinite(vals[k])) {
        std::ostringstream os;
        os << "point " << i + 1 << ": " << names[k] << " = " << vals[k] << " is not a finite number";
        refuse(os.str());
      }
    }
  }
  std::vector<Eigen::Vector2d> plane, image;
  plane.reserve(points.size());
  image.reserve(points.size());
  for (const Correspondence& c : points) {
    plane.emplace_back(c.x, c.y);
    image.emplace_back(c.u, c.v);
  }
  check_side(plane, opts.duplicate_distance_m, "m", "plane", opts);
  check_side(image, opts.duplicate_distance_px, "px", "image", opts);
}

PlaneHomography fit_linear(const std::vector<Correspondence>& points, const CalibrationOptions& opts,
                           double* condition_number) {
  check_correspondences(points, opts);
  const long n = static_cast<long>(points.size());
  std::vector<Eigen::Vector2d> plane, image;
  for (const Correspondence& c : points) {
    plane.emplace_back(c.x, c.y);
    image.emplace_back(c.u, c.v);
  }
  // Why normalise: the rows of eq. (3) mix entries of order 1 (x, y in metres, the 1)
  // with entries of order 1e2-1e3 (u, v, x u, y v in pixels), so A^T A of eq. (5) has a
  // condition number near 1e10 or worse and its solution loses most of its digits.
  // With both sides normalised (Hartley 1997) every entry is of order 1, and the SVD of
  // the design matrix itself (not A^T A) keeps the conditioning at that of the data.
  const Eigen::Matrix3d Tp = normalising_transform(plane);
  const Eigen::Matrix3d Ti = normalising_transform(image);
  Eigen::MatrixXd A(2 * n, 9);
  for (long i = 0; i < n; ++i) {
    const Eigen::Vector3d p = Tp * plane[static_cast<std::size_t>(i)].homogeneous();
    const Eigen::Vector3d q = Ti * image[static_cast<std::size_t>(i)].homogeneous();
    const double x = p.x(), y = p.y(), u = q.x(), v = q.y();
    A.row(2 * i) << x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, -u;
    A.row(2 * i + 1) << 0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, -v;
  }
  // The homogeneous solution is the right singular vector of the smallest singular
  // value; sigma_8 (the next one) measures how far the set is from a second, spurious
  // null direction (all points on a line, all but one on a line, ...). A = Q R with R
  // 9x9 upper triangular has the singular values and right singular vectors of A, so
  // the SVD runs on R: one Householder pass over the 2n rows, never A^T A.
  const Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(A);  // in place: A is not used again
  // With 4 points A has only 8 rows; the missing row of R is zero.
  const long k = std::min<long>(2 * n, 9);
  Eigen::Matrix<double, 9, 9> R = Eigen::Matrix<double, 9, 9>::Zero();
  R.topRows(k) = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>();
  const Eigen::JacobiSVD<Eigen::Matrix<double, 9, 9>> svd(R, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 9, 1> s = svd.singularValues();
  const double cond = s(7) > 0.0 ? s(0) / s(7) : std::numeric_limits<double>::infinity();
  if (condition_number) *condition_number = cond;
  if (!(cond <= opts.max_condition_number)) {
    std::ostringstream os;
    os << "the correspondences are (nearly) degenerate: the normalised design matrix has "
          "condition number "
       << cond << " > " << opts.max_condition_number
       << " (are all but one of the points on a line, or the points nearly collinear?)";
    refuse(os.str());
  }

  Eigen::Matrix3d H;
  if (opts.linear_method == LinearMethod::kNormalizedSvd) {
    const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
    Eigen::Matrix3d Hn;
    Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
    H = Ti.inverse() * Hn * Tp;
  } else {
    // Eq. (5) as printed, on raw coordinates.
    Eigen::MatrixXd A8(2 * n, 8);
    Eigen::VectorXd B(2 * n);
    for (long i = 0; i < n; ++i) {
      const Correspondence& c = points[static_cast<std::size_t>(i)];
      A8.row(2 * i) << c.x, c.y, 1.0, 0.0, 0.0, 0.0, -c.x * c.u, -c.y * c.u;
      A8.row(2 * i + 1) << 0.0, 0.0, 0.0, c.x, c.y, 1.0, -c.x * c.v, -c.y * c.v;
      B(2 * i) = c.u;
      B(2 * i + 1) = c.v;
    }
    const Eigen::Matrix<double, 8, 8> AtA = A8.transpose() * A8;
    const Eigen::Matrix<double, 8, 1> m = AtA.inverse() * (A8.transpose() * B);
    H << m(0), m(1), m(2), m(3), m(4), m(5), m(6), m(7), 1.0;
  }

  // All calibration points lie in front of the camera, so the third row of H gives
  // their depths one sign: that sign is the depth sign. Mixed signs mean the fit puts
  // some points behind the camera, i.e. the correspondences contradict each other.
  long pos = 0, neg = 0;
  double max_depth = 0.0;
  for (const auto& p : plane) {
    const double d = H.row(2).dot(p.homogeneous());
    (d > 0.0 ? pos : neg) += 1;
    max_depth = std::max(max_depth, std::abs(d));
  }
  const int sign_H = pos >= neg ? +1 : -1;
  if (pos != 0 && neg != 0) {
    for (long i = 0; i < n; ++i) {
      const double d = H.row(2).dot(plane[static_cast<std::size_t>(i)].homogeneous());
      if ((d > 0.0 ? +1 : -1) != sign_H) {
        refuse("inconsistent correspondences: the least-squares fit puts " + point_text(points, i) +
               " on the other side of the camera from the rest");
      }
    }
  }
  if (!(std::abs(H(2, 2)) >= opts.min_origin_depth_ratio * max_depth)) {
    std::ostringstream os;
    os << "the plane origin (0, 0) lies on or near the camera's focal plane (depth ratio "
       << std::abs(H(2, 2)) / max_depth << " < " << opts.min_origin_depth_ratio
       << "); the paper's 8-parameter form with m9 = 1 cannot represent this camera: put the "
          "origin of x, y where the camera sees it in front";
    refuse(os.str());
  }
  return PlaneHomography::from_matrix(H, sign_H);
}

PlaneResiduals plane_residuals(const std::array<double, 8>& m, int depth_sign,
                               const std::vector<Correspondence>& points) {
  PlaneResiduals out;
  out.ok = evaluate(m, depth_sign, points, out.r, &out.J) < 0;
  return out;
}

PlaneResiduals image_residuals(const std::array<double, 8>& m, int depth_sign,
                               const std::vector<Correspondence>& points) {
  PlaneResiduals out;
  out.ok = evaluate_image(m, depth_sign, points, out.r, &out.J) < 0;
  return out;
}

PlaneResiduals joint_residuals(const std::array<double, 8>& m, int depth_sign,
                               const std::vector<Eigen::Vector2d>& latent,
                               const std::vector<Correspondence>& points,
                               const std::vector<PointSigma>& sigmas) {
  if (latent.size() != points.size() || sigmas.size() != points.size())
    refuse("joint_residuals: need one latent position and one sigma per point");
  const long n = static_cast<long>(points.size());
  PlaneResiduals out;
  out.r.resize(4 * n);
  out.J = Eigen::MatrixXd::Zero(4 * n, 8 + 2 * n);
  Eigen::Vector2d r;
  Vec8 ru, rv;
  Eigen::Matrix2d B;
  for (long i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Correspondence& c = points[k];
    if (!(sigmas[k].px > 0.0 && sigmas[k].m > 0.0)) refuse("joint_residuals: every sigma must be > 0");
    if (!image_point(m, depth_sign, latent[k].x(), latent[k].y(), c.u, c.v, r, &ru, &rv, &B)) return out;
    const double wp = 1.0 / sigmas[k].px, wm = 1.0 / sigmas[k].m;
    out.r.segment<2>(4 * i) = wp * r;
    out.r.segment<2>(4 * i + 2) = wm * (latent[k] - Eigen::Vector2d(c.x, c.y));
    out.J.block<1, 8>(4 * i, 0) = wp * ru.transpose();
    out.J.block<1, 8>(4 * i + 1, 0) = wp * rv.transpose();
    out.J.block<2, 2>(4 * i, 8 + 2 * i) = wp * B;
    out.J.block<2, 2>(4 * i + 2, 8 + 2 * i) = wm * Eigen::Matrix2d::Identity();
  }
  out.ok = true;
  return out;
}

double plane_error(const std::array<double, 8>& m, int depth_sign, const std::vector<Correspondence>& points) {
  Eigen::VectorXd r;
  if (evaluate(m, depth_sign, points, r, nullptr) >= 0) return std::numeric_limits<double>::infinity();
  return 0.5 * r.squaredNorm();
}

Eigen::Matrix<double, 8, 1> plane_error_gradient(const std::array<double, 8>& m, int depth_sign,
                                                 const std::vector<Correspondence>& points) {
  const PlaneResiduals pr = plane_residuals(m, depth_sign, points);
  if (!pr.ok) return Eigen::Matrix<double, 8, 1>::Constant(std::numeric_limits<double>::quiet_NaN());
  return pr.J.transpose() * pr.r;
}

namespace {

// A fit that a calibration file may not hold (docs/vision-calibration.md) is refused here,
// so that `lfsim calibrate --out` never writes a file that `lfsim measure` refuses.
void check_usable(const PlaneHomography& h) {
  for (std::size_t k = 0; k < 8; ++k) {
    if (!(std::abs(h.m[k]) <= kMaxHomographyEntry)) {
      std::ostringstream os;
      os << "the fitted homography has |m" << k + 1 << "| = " << std::abs(h.m[k]) << " > " << kMaxHomographyEntry
         << ": the plane origin (0, 0) is (nearly) on the camera's focal plane or the points contradict each "
            "other; put the origin of x, y where the camera sees it in front";
      refuse(os.str());
    }
  }
  const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(h.matrix()).singularValues();
  if (!(s(2) > 0.0 && s(0) / s(2) <= kMaxHomographyCondition)) {
    std::ostringstream os;
    os << "the fitted homography is not invertible in double precision (condition number "
       << (s(2) > 0.0 ? s(0) / s(2) : std::numeric_limits<double>::infinity()) << " > " << kMaxHomographyCondition << ")";
    refuse(os.str());
  }
}

// The plane error of the refined m and every point's residuals, whatever the objective.
void finish(const std::vector<Correspondence>& points, CalibrationResult& res) {
  check_usable(res.lm);
  Eigen::VectorXd r;
  if (evaluate(res.lm.m, res.lm.depth_sign, points, r, nullptr) >= 0) {
    refuse("inconsistent correspondences: after refinement some pixel has no position on the plane");
  }
  const double n = static_cast<double>(points.size());
  res.f_lm = 0.5 * r.squaredNorm();
  res.rms_world_ls_m = std::sqrt(2.0 * res.f_ls / n);
  res.rms_world_lm_m = std::sqrt(2.0 * res.f_lm / n);
  double sum_px2 = 0.0;
  res.residuals.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Correspondence& c = points[i];
    PointResidual pr;
    pr.dx_m = r(2 * static_cast<long>(i));
    pr.dy_m = r(2 * static_cast<long>(i) + 1);
    pr.world_m = std::hypot(pr.dx_m, pr.dy_m);
    const Eigen::Vector2d uv = res.lm.project(c.x, c.y);
    pr.du_px = uv.x() - c.u;
    pr.dv_px = uv.y() - c.v;
    pr.pixel_px = std::hypot(pr.du_px, pr.dv_px);
    sum_px2 += pr.pixel_px * pr.pixel_px;
    res.residuals.push_back(pr);
  }
  res.rms_px = std::sqrt(sum_px2 / n);
}

}  // namespace

CalibrationResult calibrate(const std::vector<Correspondence>& points, const CalibrationOptions& opts) {
  if (opts.max_iterations < 0 || !(opts.initial_lambda > 0.0) || !(opts.lambda_up > 1.0) ||
      !(opts.lambda_down > 0.0 && opts.lambda_down < 1.0) || !(opts.max_lambda > 0.0)) {
    refuse("calibration options: need max_iterations >= 0, initial_lambda > 0, lambda_up > 1, "
           "0 < lambda_down < 1, max_lambda > 0");
  }
  CalibrationResult res;
  res.ls = fit_linear(points, opts, &res.condition_number);
  const int ds = res.ls.depth_sign;

  Eigen::VectorXd r;
  NormalEquations ne;
  if (const long bad = evaluate(res.ls.m, ds, points, r, nullptr, &ne); bad >= 0) {
    refuse("inconsistent correspondences: under the least-squares fit " + point_text(points, bad) +
           " has no position on the plane (its pixel is at or beyond the horizon)");
  }
  res.f_ls = 0.5 * r.squaredNorm();
  if (opts.objective == RefineObjective::kJoint) {
    refine_joint(points, opts, res);
    finish(points, res);
    return res;
  }
  const bool image_objective = opts.objective == RefineObjective::kReprojectionError;
  const auto eval = image_objective ? &evaluate_image : &evaluate;
  if (image_objective) eval(res.ls.m, ds, points, r, nullptr, &ne);  // cannot fail: LS kept depth signs
  double F = 0.5 * r.squaredNorm();  // the objective being minimised
  res.objective_ls = F;
  res.f_history.push_back(F);
  std::array<double, 8> m = res.ls.m;

  // Levenberg-Marquardt on F of eq. (9). Eq. (12) as printed adds
  // (H + lambda I)^{-1} grad F; a descent step subtracts it. With H = J^T J (Gauss-Newton)
  // and Marquardt's scaling (damping lambda diag(H) instead of lambda I, since m1..m8
  // range from about 1e-1 to 1e3 in their own units) the step solves
  //   (H + lambda diag(H)) delta = -grad F,  grad F = J^T r  (eq. (11)).
  // A step is kept only if F falls, so the result is never worse than the LS solution.
  // With RefineObjective::kReprojectionError the same loop minimises the image error
  // instead (evaluate_image).
  Eigen::VectorXd r_new(r.size());
  NormalEquations ne_new;
  double lambda = opts.initial_lambda;
  res.stop_reason = opts.refine ? "iteration limit" : "refinement off";
  while (opts.refine && res.iterations < opts.max_iterations) {
    if (F == 0.0) {
      res.stop_reason = "zero error";
      break;
    }
    const Mat8& H = ne.H;
    const Vec8& g = ne.g;
    Eigen::Matrix<double, 8, 1> scale;
    for (int k = 0; k < 8; ++k) {
      const double dk = H(k, k) > 0.0 ? H(k, k) : 1.0;
      scale(k) = 1.0 / std::sqrt(dk);
    }
    const Eigen::Matrix<double, 8, 8> Hs = scale.asDiagonal() * H * scale.asDiagonal();
    const Eigen::Matrix<double, 8, 1> gs = scale.cwiseProduct(g);
    if (gs.lpNorm<Eigen::Infinity>() <= opts.gradient_tolerance) {
      res.stop_reason = "small gradient";
      break;
    }
    ++res.iterations;
    const Eigen::Matrix<double, 8, 8> damped = Hs + lambda * Eigen::Matrix<double, 8, 8>::Identity();
    const Eigen::Matrix<double, 8, 1> step_s = damped.ldlt().solve(-gs);
    const Eigen::Matrix<double, 8, 1> step = scale.cwiseProduct(step_s);
    Eigen::Matrix<double, 8, 1> m_s;
    for (int k = 0; k < 8; ++k) m_s(k) = m[static_cast<std::size_t>(k)] / scale(k);
    const bool small_step =
        !step.allFinite() || step_s.norm() <= opts.step_tolerance * (m_s.norm() + opts.step_tolerance);
    // The decrease the Gauss-Newton model predicts for this step; when even that is
    // below the F tolerance, no damping will find a worthwhile step: stop after it.
    const double predicted = -(g.dot(step) + 0.5 * step.dot(H * step));
    const bool small_prediction = predicted <= opts.f_tolerance * F;

    std::array<double, 8> m_new = m;
    for (int k = 0; k < 8; ++k) m_new[static_cast<std::size_t>(k)] += step(k);
    const bool valid = step.allFinite() && eval(m_new, ds, points, r_new, nullptr, &ne_new) < 0;
    const double F_new = valid ? 0.5 * r_new.squaredNorm() : std::numeric_limits<double>::infinity();
    if (F_new < F) {
      const double decrease = F - F_new;
      m = m_new;
      r.swap(r_new);
      ne = ne_new;
      F = F_new;
      ++res.accepted_steps;
      res.f_history.push_back(F);
      lambda = std::max(lambda * opts.lambda_down, 1e-300);
      if (decrease <= opts.f_tolerance * (F + decrease) || small_prediction) {
        res.stop_reason = "small change in F";
        break;
      }
      if (small_step) {
        res.stop_reason = "small step";
        break;
      }
    } else {
      if (small_step) {
        res.stop_reason = "small step";
        break;
      }
      if (small_prediction) {
        res.stop_reason = "small change in F";
        break;
      }
      lambda *= opts.lambda_up;
      if (lambda > opts.max_lambda) {
        res.stop_reason = "damping limit";
        break;
      }
    }
  }

  res.lm.m = m;
  res.lm.depth_sign = ds;
  res.objective_lm = F;
  finish(points, res);
  return res;
}

}  // namespace lfsim::vision
