// `lfsim detect-eval`: score the detectors on labelled datasets (the tables of
// docs/vision-detection.md, "Scoring a dataset"). The work is
// lfsim::sim::dataset::evaluate_detectors; this file reads the options and writes the outputs.
#include "command.hpp"
#include "common.hpp"

#include "lfsim/sim/dataset/detect_eval.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace lfsim::cli {
namespace {

namespace ds = lfsim::sim::dataset;

struct DetectEvalOptions {
  std::vector<std::string> dirs;
  std::vector<std::string> detectors{"paper", "refined", "opencv_baseline"};
  double found_px = 3.0;
  std::string json_path, csv_path;
};

int run_detect_eval(const DetectEvalOptions& opt) {
  // Outputs are checked before the first image is read, and appear together at the end.
  OutputSet outputs;
  std::size_t json_out = 0, csv_out = 0;
  if (!opt.json_path.empty()) json_out = outputs.add("--json", opt.json_path);
  if (!opt.csv_path.empty()) csv_out = outputs.add("--csv", opt.csv_path);

  ds::DetectEvalConfig cfg;
  cfg.detectors = opt.detectors;
  cfg.found_px = opt.found_px;
  std::vector<std::filesystem::path> dirs(opt.dirs.begin(), opt.dirs.end());
  const ds::DetectEvalReport report = ds::evaluate_detectors(dirs, cfg);

  if (!opt.json_path.empty()) outputs.put(json_out, ds::report_json(report).dump(2) + "\n");
  if (!opt.csv_path.empty()) outputs.put(csv_out, ds::report_csv(report));
  outputs.commit();
  // The targets are reported, not enforced: a FAIL is a result, exit 0.
  std::fputs(ds::format_report(report).c_str(), stdout);
  std::fflush(stdout);
  return kExitOk;
}

const Register reg(11, [](CLI::App& root) {
  auto opt = std::make_shared<DetectEvalOptions>();
  CLI::App* app = root.add_subcommand(
      "detect-eval", "Score the detectors on labelled datasets: found rates per block size and variant, "
                     "false positives, the paper/refined property, the targets");
  app->add_option("datasets", opt->dirs, "Dataset directories (lfsim dataset, any format)")->required();
  app->add_option("--detectors", opt->detectors, "Detectors to score, comma-separated (default all three)")
      ->delimiter(',')
      ->check(CLI::IsMember({"paper", "refined", "opencv_baseline"}));
  app->add_option("--found-px", opt->found_px, "A detection within this many px of the labelled centre is found")
      ->check(CLI::Validator(
          [](std::string& in) -> std::string {
            char* end = nullptr;
            const double x = std::strtod(in.c_str(), &end);
            if (end == in.c_str() || *end || !(x > 0 && x <= 1000))
              return std::string("'") + in.substr(0, 40) + "' is not a number in (0, 1000] px";
            return "";
          },
          "PX"));
  app->add_option("--json", opt->json_path, "Write the tables as JSON to this file");
  app->add_option("--csv", opt->csv_path, "Write one row per sample (variants, each detector's answer) to this file");
  return Command{app, [opt] { return run_detect_eval(*opt); }};
});

}  // namespace
}  // namespace lfsim::cli
