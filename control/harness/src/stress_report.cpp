// The stress sweep's text outputs: results.csv, summary.json and report.md.
#include "lfsim/core/format.hpp"
#include "lfsim/harness/stress.hpp"

#include <cmath>
#include <sstream>
#include <utility>

namespace lfsim::harness {
namespace {

std::string num(double x) { return std::isfinite(x) ? format_double(x) : ""; }

std::string describe(const nlohmann::json& interval, const char* unit) {
  if (interval.is_null()) return "fails at the nominal value";
  std::ostringstream s;
  s << format_double(interval[0].get<double>()) << " to " << format_double(interval[1].get<double>()) << unit;
  return s.str();
}

}  // namespace

std::string stress_report(const StressResult& r, const StressOptions& o, double seconds) {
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

std::string stress_results_csv(const StressResult& r) {
  std::ostringstream csv;
  csv << "sweep,a,b,detector,samples,found,correct,detection_rate,negatives,false_positives,false_positive_rate,"
         "centre_error_median_px\n";
  for (const StressCell& c : r.cells)
    csv << c.sweep << ',' << num(c.a) << ',' << num(c.b) << ',' << c.detector << ',' << c.samples << ',' << c.found
        << ',' << c.correct << ',' << num(c.detection_rate()) << ',' << c.negatives << ',' << c.false_positives << ','
        << num(c.false_positive_rate()) << ',' << num(c.centre_error_median_px) << '\n';
  return csv.str();
}

nlohmann::json stress_summary(const StressResult& r, const StressOptions& o, double seconds) {
  nlohmann::json summary = r.summary;
  summary["_grid"] = {{"quick", o.quick}, {"width", r.width}, {"height", r.height}, {"seconds", seconds},
                      {"correct_px", o.correct_px}, {"envelope_rate", o.envelope_rate}};
  return summary;
}

}  // namespace lfsim::harness
