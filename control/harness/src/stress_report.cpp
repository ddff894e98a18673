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

std::string cell_name(const StressCell& c) {
  std::string name = c.sweep + " ";
  if (!c.variant.empty()) return name + c.variant;
  name += format_double(c.a);
  if (c.sweep == "cast_illumination") name.append(" x ").append(format_double(c.b));
  return name;
}

std::string percent(double x) { return format_double(std::round(x * 100)) + "%"; }

// Per detector: the share of cells whose rendered rate agrees with the photo rate, and
// every cell that does not.
std::string transfer_section(const StressResult& r, const StressOptions& o) {
  const std::vector<TransferRow> rows = stress_transfer(r);
  std::ostringstream md;
  md << "\n## Transfer\n\n";
  if (rows.empty()) {
    md << "No photo composites (photo_samples 0): the rendered rates are not checked against photographs.\n";
    return md.str();
  }
  md << "Each cell's conditions also on " << o.resolved_photo_samples()
     << " photo composites (the identifier on photographs, docs/stress.md). A cell agrees when |rendered - photo| "
        "<= max("
     << format_double(kTransferMinMargin)
     << ", 2 x the binomial standard error of the difference).\n\n"
        "| detector | cells that agree | rendered higher | photo higher | photo false positives |\n"
        "|---|---|---|---|---|\n";
  for (const std::string& d : o.detectors) {
    int n = 0, agree = 0, higher = 0, lower = 0;
    for (const TransferRow& t : rows) {
      if (t.cell->detector != d) continue;
      ++n;
      if (t.agrees) ++agree;
      else if (t.difference > 0) ++higher;
      else ++lower;
    }
    md << "| " << d << " | " << agree << " of " << n << " (" << percent(n ? double(agree) / n : 0.0) << ") | "
       << higher << " | " << lower << " | "
       << format_double(std::round(r.summary.at(d).value("photo_false_positive_rate", 0.0) * 1000) / 1000)
       << " |\n";
  }
  for (const std::string& d : o.detectors) {
    std::string list;
    for (const TransferRow& t : rows) {
      if (t.cell->detector != d || t.agrees) continue;
      list += std::string("  - ") + cell_name(*t.cell) + ": rendered " + percent(t.rendered) + ", photo " + percent(t.photo) +
              " (" + (t.difference > 0 ? "+" : "") + format_double(std::round(t.difference * 100)) +
              " points; margin " + format_double(std::round(t.margin * 100)) + ")\n";
    }
    md << "\n- `" << d << "`: " << (list.empty() ? "every cell agrees.\n" : "cells that do not agree:\n" + list);
  }
  return md.str();
}

}  // namespace

std::string stress_report(const StressResult& r, const StressOptions& o, double seconds) {
  std::ostringstream md;
  md << "# Colour-robustness stress report\n\n"
     << "Images " << r.width << "x" << r.height << ", " << (o.quick ? "quick" : "full") << " grid, "
     << (o.kinds.empty() ? r.cells.size() / o.detectors.size() : r.groups) << " cells, " << format_double(std::round(seconds * 10) / 10)
     << " s. A detection is correct within " << format_double(o.correct_px)
     << " px of the true centre; a detector's robust envelope is where it keeps "
     << format_double(o.envelope_rate * 100) << "% correct detections (docs/stress.md).\n\n";
  md << "| detector | illumination scale | green gain | colour temperature | read noise | blur | JPEG quality | "
        "distance | angle | cast x illumination cells | false positives |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& d : o.detectors) {
    const nlohmann::json& e = r.summary.at(d);
    // With several kinds each detector reads its own kind's renders.
    const std::string label = o.kinds.empty() ? d : d + " (" + stress_detector_kind(d) + ")";
    md << "| " << label << " | " << describe(e["illumination_scale"], "x") << " | " << describe(e["green_gain"], "x")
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
  for (const std::string& d : o.detectors) {
    const nlohmann::json& e = r.summary.at(d);
    std::string looks, grounds;
    if (e.contains("appearances"))
      for (const auto& v : e.at("appearances")) looks.append(looks.empty() ? "" : ", ").append(v.get<std::string>());
    if (e.contains("backgrounds"))
      for (const auto& v : e.at("backgrounds")) grounds.append(grounds.empty() ? "" : ", ").append(v.get<std::string>());
    if (!r.appearances.empty())
      md << "- `" << d << "` keeps " << format_double(o.envelope_rate * 100) << "% on the looks: "
         << (looks.empty() ? "none" : looks) << " (of " << r.appearances.size() << ").\n";
    if (!r.backgrounds.empty())
      md << "- `" << d << "` keeps " << format_double(o.envelope_rate * 100) << "% in front of: "
         << (grounds.empty() ? "none" : grounds) << " (of " << r.backgrounds.size() << ").\n";
  }
  md << transfer_section(r, o);
  md << "\nHeat maps of the correct-detection rate over cast x illumination: "
     << "`heatmap-<detector>.png`. Every cell: `results.csv`; the transfer of each: `transfer.csv`.\n";
  return md.str();
}

std::string stress_results_csv(const StressResult& r) {
  std::ostringstream csv;
  csv << "sweep,a,b,variant,detector,samples,found,correct,detection_rate,negatives,false_positives,"
         "false_positive_rate,centre_error_median_px,photo_samples,photo_correct,photo_rate,photo_negatives,"
         "photo_false_positives,photo_false_positive_rate\n";
  for (const StressCell& c : r.cells) {
    csv << c.sweep << ',' << num(c.a) << ',' << num(c.b) << ',' << c.variant << ',' << c.detector << ','
        << c.samples << ',' << c.found << ',' << c.correct << ',' << num(c.detection_rate()) << ',' << c.negatives
        << ',' << c.false_positives << ',' << num(c.false_positive_rate()) << ',' << num(c.centre_error_median_px)
        << ',' << c.photo_samples << ',' << c.photo_correct << ',' << (c.photo_samples ? num(c.photo_rate()) : "")
        << ',' << c.photo_negatives << ',' << c.photo_false_positives << ','
        << (c.photo_negatives ? num(c.photo_false_positive_rate()) : "") << '\n';
  }
  return csv.str();
}

std::string stress_transfer_csv(const StressResult& r) {
  std::ostringstream csv;
  csv << "sweep,a,b,variant,detector,samples,rendered_rate,photo_samples,photo_rate,difference,margin,verdict\n";
  for (const TransferRow& t : stress_transfer(r)) {
    const StressCell& c = *t.cell;
    csv << c.sweep << ',' << num(c.a) << ',' << num(c.b) << ',' << c.variant << ',' << c.detector << ','
        << c.samples << ',' << num(t.rendered) << ',' << c.photo_samples << ',' << num(t.photo) << ','
        << num(t.difference) << ',' << num(t.margin) << ',' << (t.agrees ? "agrees" : "differs") << '\n';
  }
  return csv.str();
}

nlohmann::json stress_summary(const StressResult& r, const StressOptions& o, double seconds) {
  nlohmann::json summary = r.summary;
  summary["_grid"] = {{"quick", o.quick},
                      {"width", r.width},
                      {"height", r.height},
                      {"seconds", seconds},
                      {"correct_px", o.correct_px},
                      {"envelope_rate", o.envelope_rate},
                      {"photo_samples", o.resolved_photo_samples()},
                      {"transfer_min_margin", kTransferMinMargin}};
  return summary;
}

}  // namespace lfsim::harness
