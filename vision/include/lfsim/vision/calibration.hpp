// Calibration of the identifier-plane homography, the paper's Section III-A and III-C:
// linear least squares (eq. (5), solved on normalised coordinates) followed by
// Levenberg-Marquardt on the plane error F of eq. (9) with the analytic derivatives of
// eqs. (10)-(11). Details and conventions: docs/vision-calibration.md.
#pragma once

#include "lfsim/vision/homography.hpp"

#include <Eigen/Core>

#include <string>
#include <array>
#include <vector>

namespace lfsim::vision {

// How the linear (least-squares) stage is solved.
enum class LinearMethod {
  // Hartley-normalised points, homogeneous DLT solved by SVD, then de-normalised and
  // scaled so that m9 = 1. The default.
  kNormalizedSvd,
  // Eq. (5) exactly as printed: m = (A^T A)^{-1} A^T B on raw pixels and metres. Kept to
  // compare with; its conditioning is poor (docs/vision-calibration.md).
  kPaperNormalEquations,
};

// What Levenberg-Marquardt minimises.
enum class RefineObjective {
  // F of eq. (9): the error in the plane, metres. The paper's choice, and the maximum-
  // likelihood fit when the noise is in the measured positions (x, y) only.
  kPlaneError,
  // The reprojection error in the image, pixels: the maximum-likelihood fit when the
  // noise is in the pixels (u, v) and the positions are exact, as in the simulator.
  // F of noisy pixels is biased by the curvature of eq. (8), so under pixel noise
  // kPlaneError stops improving with more points; this does not.
  kReprojectionError,
  // Errors in both (the gold-standard estimator of Hartley and Zisserman, sec. 4.2.5,
  // extended to errors in the plane; the default): the true plane positions are unknowns beside m,
  // and LM minimises
  //   1/2 sum_i |project(m, p_i) - (u_i, v_i)|^2 / sigma_px_i^2 + |p_i - (x_i, y_i)|^2 / sigma_m_i^2
  // over m and every p_i: the maximum-likelihood fit when both the pixels and the
  // measured positions carry independent Gaussian noise of the stated sigmas. With every
  // sigma_m = 0 it is kReprojectionError, with every sigma_px = 0 it is kPlaneError
  // (the latent positions are then fixed by the exact pixels).
  kJoint,
};

// The noise stated for one correspondence (RefineObjective::kJoint).
struct PointSigma {
  double px = 0.5;    // px, standard deviation of u and of v
  double m = 0.004;   // m, standard deviation of x and of y
};

struct CalibrationOptions {
  LinearMethod linear_method = LinearMethod::kNormalizedSvd;
  RefineObjective objective = RefineObjective::kJoint;

  // --- The stated noise, for RefineObjective::kJoint ---
  // Every point's sigmas when `point_sigmas` is empty (defaults: a detector's sub-pixel
  // centre, 0.5 px; a tape-measured position, 4 mm). Only their ratio changes the fit.
  PointSigma sigma;
  // One entry per correspondence, or empty. A sigma must be finite and >= 0, and a
  // point's two may not both be 0.
  std::vector<PointSigma> point_sigmas;

  // --- Levenberg-Marquardt on F (eq. (9)) ---
  // Iteration cap (each iteration solves one damped system). Count; typical 100.
  int max_iterations = 100;
  // Stop when the step is this small relative to |m| (infinity norm, after Marquardt
  // scaling of each parameter). Dimensionless; typical 1e-12.
  double step_tolerance = 1e-12;
  // Stop when an accepted step lowers F by less than this fraction of F.
  // Dimensionless; typical 1e-12.
  double f_tolerance = 1e-12;
  // Stop when every component of the scaled gradient, (J^T r)_k / |column k of J|
  // (the residual's projection on each parameter's direction), is below this. m;
  // typical 1e-15 (rounding level for plane coordinates of order 1 m).
  double gradient_tolerance = 1e-15;
  // Initial damping, relative to the diagonal of H = J^T J (Marquardt's scaling).
  // Dimensionless; typical 1e-3.
  double initial_lambda = 1e-3;
  // Damping multipliers after a failed / a successful step. Typical 10 and 0.1.
  double lambda_up = 10.0;
  double lambda_down = 0.1;
  // Give up (keep the best m so far) when the damping exceeds this. Typical 1e12.
  double max_lambda = 1e12;
  // Run the refinement at all (false: the result's lm equals ls).
  bool refine = true;

  // --- Degeneracy tests (input refused with std::invalid_argument) ---
  // Two plane points closer than this are the same point. m; typical 1e-6 (1 um).
  double duplicate_distance_m = 1e-6;
  // Two image points closer than this are the same pixel. px; typical 1e-6.
  double duplicate_distance_px = 1e-6;
  // Points count as collinear when the smaller spread of the (normalised) point cloud,
  // or of a triangle's height, falls below this fraction of the larger. Dimensionless;
  // typical 1e-6.
  double collinearity_tolerance = 1e-6;
  // Refuse when the normalised 2n x 9 design matrix has sigma_1 / sigma_8 above this:
  // the null space is then not one-dimensional to working precision. Well-spread sets
  // give 3-20 (4 points: up to a few hundred). Dimensionless; typical 1e8.
  double max_condition_number = 1e8;
  // Refuse when the plane origin's depth is below this fraction of the largest
  // calibration point's depth: the m9 = 1 form then has huge m and little precision.
  // Dimensionless; typical 1e-6.
  double min_origin_depth_ratio = 1e-6;
};

// A calibration point's error after refinement.
struct PointResidual {
  double world_m = 0;  // m, |measured - actual| on the plane (eq. (8) from the pixel)
  double pixel_px = 0;  // px, |projected - observed| in the image (eq. (3) from the plane point)
  double dx_m = 0, dy_m = 0;    // m, measured - actual
  double du_px = 0, dv_px = 0;  // px, projected - observed
};

struct CalibrationResult {
  PlaneHomography ls;  // the linear least-squares solution
  PlaneHomography lm;  // after Levenberg-Marquardt (equals ls when refinement is off)
  double f_ls = 0, f_lm = 0;  // m^2, F of eq. (9) for ls and lm; f_lm <= f_ls for kPlaneError
  // The refined objective for ls and lm (F in m^2, half the sum of squared reprojection
  // errors in px^2, or for kJoint the dimensionless weighted sum, at ls with the latent
  // positions at the measured ones); objective_lm <= objective_ls always.
  double objective_ls = 0, objective_lm = 0;
  double rms_world_ls_m = 0;  // m, sqrt(2 F / n) for ls
  double rms_world_lm_m = 0;  // m, sqrt(2 F / n) for lm
  double rms_px = 0;          // px, RMS reprojection error of lm
  int iterations = 0;         // LM iterations run (damped systems solved)
  int accepted_steps = 0;     // of which lowered F
  std::string stop_reason;    // why LM stopped, e.g. "small step"
  double condition_number = 0;  // sigma_1 / sigma_8 of the normalised design matrix
  std::vector<double> f_history;  // the objective after the LS stage and after each accepted step
  std::vector<PointResidual> residuals;  // per input point, after LM
  // RefineObjective::kJoint only: the fitted true positions p_i (m), one per point.
  std::vector<Eigen::Vector2d> latent_positions;
};

// Calibrates from >= 4 correspondences. Throws std::invalid_argument with a message
// naming the fault for degenerate input: fewer than 4 points, NaN or inf, duplicates
// leaving fewer than 4 distinct points, all points on one line, 4 points of which 3 are
// collinear, a near rank-deficient system, points that the fit puts behind the camera
// or beyond the horizon (inconsistent correspondences).
CalibrationResult calibrate(const std::vector<Correspondence>& points,
                            const CalibrationOptions& opts = {});

// The stages, exposed for tests and tools.

// Checks the input classes that need no fit (count, finiteness, duplicates, collinear
// sets); throws std::invalid_argument as calibrate() does.
void check_correspondences(const std::vector<Correspondence>& points,
                           const CalibrationOptions& opts = {});

// The linear stage alone. `condition_number`, if given, receives sigma_1 / sigma_8.
PlaneHomography fit_linear(const std::vector<Correspondence>& points,
                           const CalibrationOptions& opts = {},
                           double* condition_number = nullptr);

// Plane residuals r (2n: X_m - X_w, Y_m - Y_w per point, eq. (9)) and their Jacobian
// J = dr/dm (2n x 8) from eqs. (10)-(11). ok = false if some point has w = 0 or its
// solution lies behind the camera (then r and J are not meaningful).
struct PlaneResiduals {
  bool ok = false;
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
};
PlaneResiduals plane_residuals(const std::array<double, 8>& m, int depth_sign,
                               const std::vector<Correspondence>& points);

// The residuals of RefineObjective::kJoint at (m, latent positions): per point
// (u_hat - u) / s_px, (v_hat - v) / s_px, (x_hat - x) / s_m, (y_hat - y) / s_m (4n; every
// sigma must be > 0), and J (4n x (8 + 2n)), columns m1..m8 then x_hat_1, y_hat_1, ...
// ok = false if some latent position is behind the camera.
PlaneResiduals joint_residuals(const std::array<double, 8>& m, int depth_sign,
                               const std::vector<Eigen::Vector2d>& latent,
                               const std::vector<Correspondence>& points,
                               const std::vector<PointSigma>& sigmas);

// The same for the reprojection residuals (2n: u_hat - u, v_hat - v, px) of
// RefineObjective::kReprojectionError; ok = false if some plane point is behind the camera.
PlaneResiduals image_residuals(const std::array<double, 8>& m, int depth_sign,
                               const std::vector<Correspondence>& points);

// F of eq. (9), m^2; +infinity where plane_residuals() is not ok.
double plane_error(const std::array<double, 8>& m, int depth_sign,
                   const std::vector<Correspondence>& points);

// dF/dm of eq. (11) (= J^T r).
Eigen::Matrix<double, 8, 1> plane_error_gradient(const std::array<double, 8>& m, int depth_sign,
                                                 const std::vector<Correspondence>& points);

}  // namespace lfsim::vision
