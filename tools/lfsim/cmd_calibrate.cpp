// `lfsim calibrate` and `lfsim measure`: the paper's Section III from the command line.
// Model, file format and conventions: docs/vision-calibration.md.
#include "command.hpp"
#include "common.hpp"

#include "lfsim/vision/calibration.hpp"
#include "lfsim/vision/calibration_file.hpp"
#include "lfsim/vision/homography.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

namespace lfsim::cli {
namespace {

using nlohmann::json;
namespace lv = lfsim::vision;

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string general(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

struct CalibrateArgs {
  std::string points;
  std::string out;
  bool json = false;
  std::optional<int> width, height;
  std::optional<double> plane_height_m;
  std::string objective = "joint";
  double sigma_px = 0.5, sigma_m = 0.004;
};

lv::RefineObjective objective_named(const std::string& name) {
  if (name == "plane") return lv::RefineObjective::kPlaneError;
  if (name == "image") return lv::RefineObjective::kReprojectionError;
  return lv::RefineObjective::kJoint;
}

int run_calibrate(const CalibrateArgs& a) {
  if (a.width.has_value() != a.height.has_value()) throw UsageError("--width and --height go together");
  if (a.plane_height_m && !(*a.plane_height_m >= 0.0 && *a.plane_height_m <= lv::kMaxPlaneHeightM))
    throw UsageError("--plane-height " + general(*a.plane_height_m) + ": out of range (allowed 0 .. " +
                     general(lv::kMaxPlaneHeightM) + " m above the floor)");
  if (!(a.sigma_px >= 0.0 && a.sigma_px <= 100.0)) throw UsageError("--sigma-px " + general(a.sigma_px) + ": allowed 0 .. 100 px");
  if (!(a.sigma_m >= 0.0 && a.sigma_m <= 10.0)) throw UsageError("--sigma-m " + general(a.sigma_m) + ": allowed 0 .. 10 m");
  if (a.sigma_px == 0.0 && a.sigma_m == 0.0) throw UsageError("--sigma-px and --sigma-m: at most one may be 0");
  OutputSet outputs;
  const std::size_t calibration_out = a.out.empty() ? 0 : outputs.add("--out", a.out, OutputSet::Stdout::allowed);
  if (a.json && outputs.uses_stdout()) throw UsageError("--out - and --json both write standard output");
  const lv::CorrespondenceTable table = lv::read_correspondence_table(a.points);
  const std::vector<lv::Correspondence>& pts = table.points;
  lv::CalibrationOptions opts;
  opts.objective = objective_named(a.objective);
  opts.sigma = {a.sigma_px, a.sigma_m};
  opts.point_sigmas = table.sigmas;
  lv::CalibrationResult r;
  try {
    r = lv::calibrate(pts, opts);
  } catch (const std::invalid_argument& e) {
    // Points are numbered as the data rows of the file.
    throw std::invalid_argument(a.points + ": " + e.what());
  }
  if (!a.out.empty()) {
    lv::CalibrationFile f = lv::make_calibration_file(r);
    f.image_width = a.width;
    f.image_height = a.height;
    f.plane_height_m = a.plane_height_m;
    outputs.put(calibration_out, lv::calibration_to_json(f), /*fsync=*/true);
    outputs.commit();
  }
  if (a.json) {
    json j;
    j["m"] = r.lm.m;
    j["depth_sign"] = r.lm.depth_sign;
    j["points"] = pts.size();
    j["ls"] = {{"m", r.ls.m}, {"rms_world_m", r.rms_world_ls_m}};
    j["lm"] = {{"rms_world_m", r.rms_world_lm_m},
               {"iterations", r.iterations},
               {"stop", r.stop_reason},
               {"objective", a.objective}};
    j["rms_px"] = r.rms_px;
    j["condition_number"] = r.condition_number;
    if (!a.out.empty()) j["out"] = a.out;
    std::cout << j.dump() << '\n';
    return kExitOk;
  }
  // With the calibration file on standard output, the report goes to stderr.
  std::ostream& report = outputs.uses_stdout() ? std::cerr : std::cout;
  report << "calibrated from " << pts.size() << " points (" << a.points << ")\n";
  report << "m (eq. 3, m9 = 1):";
  for (double v : r.lm.m) report << ' ' << general(v);
  report << "\ndepth sign: " << (r.lm.depth_sign > 0 ? "+1" : "-1")
            << "   condition number (normalised): " << general(r.condition_number) << '\n';
  report << "RMS plane error: least squares " << fixed(1000.0 * r.rms_world_ls_m, 3) << " mm, after LM "
            << fixed(1000.0 * r.rms_world_lm_m, 3) << " mm (" << a.objective << " objective, "
            << r.iterations << " iterations, " << r.stop_reason << ")\n";
  report << "RMS reprojection error: " << fixed(r.rms_px, 3) << " px\n";
  report << "  #        x m        y m     err mm     err px\n";
  for (std::size_t i = 0; i < pts.size(); ++i) {
    char line[128];
    std::snprintf(line, sizeof line, "%3zu %10.4f %10.4f %10.3f %10.3f\n", i + 1, pts[i].x, pts[i].y,
                  1000.0 * r.residuals[i].world_m, r.residuals[i].pixel_px);
    report << line;
  }
  if (!a.out.empty() && !outputs.uses_stdout()) report << "wrote " << a.out << '\n';
  return kExitOk;
}

struct MeasureArgs {
  std::string calibration;
  double u = 0, v = 0;
  double sigma_px = 0.5;
  bool json = false;
};

int run_measure(const MeasureArgs& a) {
  if (!std::isfinite(a.u) || !std::isfinite(a.v)) throw UsageError("U and V must be finite numbers");
  if (!(a.sigma_px >= 0.0 && a.sigma_px <= lv::kMaxSigmaPx))
    throw UsageError("--sigma-px " + general(a.sigma_px) + ": out of range (allowed 0 .. " + general(lv::kMaxSigmaPx) +
                     " px)");
  const lv::CalibrationFile f = lv::load_calibration(a.calibration);
  const lv::PlaneMeasurement pm = lv::measure(f.homography, a.u, a.v, a.sigma_px);
  if (a.json) {
    json j;
    j["u"] = a.u;
    j["v"] = a.v;
    j["ok"] = pm.ok;
    if (pm.ok) {
      j["x_m"] = pm.p_follower.x();
      j["y_m"] = pm.p_follower.y();
      j["sigma_px"] = a.sigma_px;
      j["covariance"] = {{pm.covariance(0, 0), pm.covariance(0, 1)}, {pm.covariance(1, 0), pm.covariance(1, 1)}};
    } else {
      j["reason"] = pm.reason;
    }
    j["horizon_distance_px"] = finite_or_null(pm.horizon_distance_px);
    std::cout << j.dump() << '\n';
  }
  if (!pm.ok) {
    std::cerr << "lfsim measure: no position for pixel (" << general(a.u) << ", " << general(a.v)
              << "): " << pm.reason << '\n';
    return kExitFailed;
  }
  if (!a.json) std::cout << fixed(pm.p_follower.x(), 6) << ' ' << fixed(pm.p_follower.y(), 6) << '\n';
  return kExitOk;
}

const Register calibrate_command(30, [](CLI::App& root) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* app = root.add_subcommand(
      "calibrate",
      "Calibrate the identifier-plane homography (least squares + Levenberg-Marquardt) from a CSV of "
      "correspondences with header x,y,u,v (x, y in metres in the follower frame, u, v in pixels; "
      "optional columns sigma_px,sigma_m state each point's noise)");
  app->add_option("POINTS.csv", args->points, "correspondences, header x,y,u,v or x,y,u,v,sigma_px,sigma_m")
      ->required();
  app->add_option("--out", args->out, "write the calibration file (JSON) here (- for standard output)");
  app->add_flag("--json", args->json, "print the result as one JSON object");
  app->add_option("--objective", args->objective,
                  "what LM minimises: joint (default: noise in both the pixels and the measured positions, "
                  "weighted by their sigmas), plane (eq. 9, the paper's; noise in the positions only) or image "
                  "(reprojection error; noise in the pixels only)")
      ->check(CLI::IsMember({"joint", "plane", "image"}));
  app->add_option("--sigma-px", args->sigma_px,
                  "joint: the pixel noise (px, default 0.5) of points whose row states none");
  app->add_option("--sigma-m", args->sigma_m,
                  "joint: the measured positions' noise (m, default 0.004) of points whose row states none");
  app->add_option("--width", args->width, "image width in pixels, stored in the file")
      ->check(CLI::Range(1, 1000000));
  app->add_option("--height", args->height, "image height in pixels, stored in the file")
      ->check(CLI::Range(1, 1000000));
  app->add_option("--plane-height", args->plane_height_m,
                  "height of the identifier plane above the floor in metres, 0 .. 10, stored in the file");
  return Command{app, [args] { return run_calibrate(*args); }};
});

const Register measure_command(31, [](CLI::App& root) {
  auto args = std::make_shared<MeasureArgs>();
  CLI::App* app = root.add_subcommand(
      "measure",
      "Position (X right, Y forward, metres, follower frame) of the identifier seen at pixel (U, V); "
      "exit 1 if the pixel has no position (at or beyond the horizon, behind the camera)");
  app->add_option("--calibration", args->calibration, "calibration file written by `lfsim calibrate --out`")
      ->required();
  app->add_option("U", args->u, "pixel column (0 = centre of the left pixel column)")->required();
  app->add_option("V", args->v, "pixel row (0 = centre of the top pixel row)")->required();
  app->add_option("--sigma-px", args->sigma_px, "pixel noise for the covariance (px, 0 .. 1000, default 0.5)");
  app->add_flag("--json", args->json, "print one JSON object, including the covariance (m^2)");
  return Command{app, [args] { return run_measure(*args); }};
});

}  // namespace
}  // namespace lfsim::cli
