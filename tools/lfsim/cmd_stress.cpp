// `lfsim stress`: colour-robustness sweeps of every detector (docs/stress.md).
#include "command.hpp"
#include "common.hpp"
#include "plot.hpp"

#include "lfsim/harness/stress.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

namespace lfsim::cli {
namespace {

struct StressArgs {
  SceneArgs scene;
  std::string out;
  bool quick = false;
  int samples = 0;
  bool json = false;
};

std::string num(double x) { return std::isfinite(x) ? format_double(x) : ""; }

std::string describe(const nlohmann::json& interval, const char* unit) {
  if (interval.is_null()) return "fails at the nominal value";
  std::ostringstream s;
  s << format_double(interval[0].get<double>()) << " to " << format_double(interval[1].get<double>()) << unit;
  return s.str();
}

std::string report(const harness::StressResult& r, const harness::StressOptions& o, double seconds) {
  std::ostringstream md;
  md << "# Colour-robustness stress report\n\n"
     << "Images " << r.width << "x" << r.height << ", " << (o.quick ? "quick" : "full") << " grid, "
     << r.cells.size() / o.detectors.size() << " cells, " << format_double(std::round(seconds * 10) / 10)
     << " s. A detection is correct within " << format_double(o.correct_px)
     << " px of the true centre; a detector's robust envelope is where it keeps "
     << format_double(o.envelope_rate * 100) << "% correct detections (docs/stress.md).\n\n";
  md << "| detector | illumination scale | green gain | colour temperature | read noise | blur | JPEG quality | "
        "distance | angle | cast x illumination cells | false positives |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& d : o.detectors) {
    const nlohmann::json& e = r.summary.at(d);
    md << "| " << d << " | " << describe(e["illumination_scale"], "x") << " | " << describe(e["green_gain"], "x")
       << " | " << describe(e["colour_temperature_k"], " K") << " | " << describe(e["read_noise_e"], " e-")
       << " | " << describe(e["blur_px"], " px") << " | " << describe(e["jpeg_quality"], "")
       << " | " << describe(e["distance_m"], " m") << " | " << describe(e["angle_deg"], " deg") << " | "
       << e["cast_illumination_cells"].size() << " of " << e["cast_illumination_cells_total"].get<int>() << " | "
       << format_double(std::round(e["false_positive_rate"].get<double>() * 1000) / 1000) << " |\n";
  }
  md << "\nIn words:\n\n";
  const std::vector<std::pair<std::string, std::pair<std::string, const char*>>> axes{
      {"illumination_scale", {"illumination", "x of nominal"}},
      {"green_gain", {"a green white-balance gain", "x"}},
      {"colour_temperature_k", {"light colour temperature (fixed white balance)", " K"}},
      {"read_noise_e", {"read noise", " e-"}},
      {"blur_px", {"motion blur", " px"}},
      {"jpeg_quality", {"JPEG quality", ""}},
      {"distance_m", {"distance", " m"}},
      {"angle_deg", {"plate angle", " deg"}}};
  for (const std::string& d : o.detectors) {
    const nlohmann::json& e = r.summary.at(d);
    std::string holds, fails;
    for (const auto& [key, what] : axes) {
      if (e[key].is_null())
        fails += (fails.empty() ? "" : ", ") + what.first;
      else
        holds += (holds.empty() ? "" : ", ") + what.first + " " + describe(e[key], what.second);
    }
    md << "- `" << d << "`: ";
    if (!holds.empty())
      md << "keeps " << format_double(o.envelope_rate * 100) << "% correct detections for " << holds << ". ";
    if (!fails.empty()) md << "Below that already at the nominal value of: " << fails << ". ";
    md << "False positives on identifier-free images: "
       << format_double(std::round(e["false_positive_rate"].get<double>() * 1000) / 10) << "%.\n";
  }
  md << "\nHeat maps of the correct-detection rate over cast x illumination: "
     << "`heatmap-<detector>.png`. Every cell: `results.csv`.\n";
  return md.str();
}

int stress(const StressArgs& a) {
  if (a.out.empty()) throw UsageError("--out: required (output directory)");
  if (a.samples < 0 || a.samples > 10000) throw UsageError("--samples " + std::to_string(a.samples) + ": allowed 1 .. 10000");
  const sim::Scene scene = load_scene(a.scene);
  ensure_directory(a.out);
  const std::filesystem::path dir(a.out);
  harness::StressOptions opts;
  opts.quick = a.quick;
  opts.samples = a.samples;

  const auto t0 = std::chrono::steady_clock::now();
  const harness::StressResult r = harness::run_stress(scene, opts);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::ostringstream csv;
  csv << "sweep,a,b,detector,samples,found,correct,detection_rate,negatives,false_positives,false_positive_rate,"
         "centre_error_median_px\n";
  for (const harness::StressCell& c : r.cells)
    csv << c.sweep << ',' << num(c.a) << ',' << num(c.b) << ',' << c.detector << ',' << c.samples << ',' << c.found
        << ',' << c.correct << ',' << num(c.detection_rate()) << ',' << c.negatives << ',' << c.false_positives << ','
        << num(c.false_positive_rate()) << ',' << num(c.centre_error_median_px) << '\n';
  write_file_atomic((dir / "results.csv").string(), csv.str());

  for (const std::string& d : opts.detectors) {
    std::vector<std::vector<double>> values;
    const auto cells = harness::cells_of(r, "cast_illumination", d);
    const std::size_t ni = r.illuminations.size();
    for (std::size_t ci = 0; ci < r.casts.size(); ++ci) {
      values.emplace_back();
      for (std::size_t ii = 0; ii < ni; ++ii) values.back().push_back(cells[ci * ni + ii]->detection_rate());
    }
    std::vector<std::string> xt, yt;
    for (double s : r.illuminations) xt.push_back(format_double(s) + "x");
    for (double g : r.casts) yt.push_back("G x" + format_double(g));
    write_image_atomic((dir / ("heatmap-" + d + ".png")).string(),
                       plot_heatmap("Correct detection rate: " + d, xt, yt, "illumination scale",
                                    "white-balance green gain", values));
  }
  nlohmann::json summary = r.summary;
  summary["_grid"] = {{"quick", a.quick}, {"width", r.width}, {"height", r.height}, {"seconds", seconds},
                      {"correct_px", opts.correct_px}, {"envelope_rate", opts.envelope_rate}};
  write_file_atomic((dir / "summary.json").string(), summary.dump(2) + "\n");
  const std::string md = report(r, opts, seconds);
  write_file_atomic((dir / "report.md").string(), md);
  if (a.json)
    std::cout << summary.dump() << '\n';
  else
    std::cout << md;
  return kExitOk;
}

const Register stress_command(120, [](CLI::App& root) {
  auto args = std::make_shared<StressArgs>();
  CLI::App* app = root.add_subcommand("stress", "Sweep colour cast, illumination, noise, blur, JPEG, distance and "
                                                "angle for every detector (docs/stress.md)");
  add_scene_options(app, args->scene, true);
  app->add_option("--out", args->out, "Output directory")->required();
  app->add_flag("--quick", args->quick, "A small grid (under a minute)");
  app->add_option("--samples", args->samples, "Positive images per cell (default 6 quick, 16 full)");
  app->add_flag("--json", args->json, "Print summary.json to stdout instead of the report");
  return Command{app, [args] { return stress(*args); }};
});

}  // namespace
}  // namespace lfsim::cli
