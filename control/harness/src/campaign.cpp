// lfsim campaign: expansion, runs, merge (lfsim/harness/campaign.hpp, docs/campaigns.md).
#include "lfsim/harness/campaign.hpp"

#include "lfsim/control/criteria.hpp"
#include "lfsim/core/format.hpp"
#include "lfsim/core/hash.hpp"
#include "lfsim/core/splitmix.hpp"
#include "lfsim/harness/following_run.hpp"
#include "lfsim/harness/plot.hpp"
#include "lfsim/io/atomic_file.hpp"
#include "lfsim/io/input_file.hpp"
#include "lfsim/io/process_pool.hpp"
#include "lfsim/io/progress.hpp"
#include "lfsim/sim/camera/cmos.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <thread>

namespace lfsim::harness {
namespace {

namespace fs = std::filesystem;

// Run ids are directory names: anything but letters, digits, '-', '_' and '.' becomes '_'.
std::string id_part(const std::string& s) {
  std::string out;
  for (char ch : s) {
    const bool ok = std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.';
    out += ok ? ch : '_';
  }
  return out;
}

std::string scene_run_name(const std::string& entry) {
  return entry == "default" ? entry : fs::path(entry).stem().string();
}

// Where the spec gave the value of override `key` (set, grid or draws), "" if nowhere.
std::string where_given(const Campaign& c, const std::string& key) {
  for (const sim::CampaignAxis& a : c.spec.grid)
    if (a.key == key) return a.where + ": grid." + key;
  for (const sim::CampaignDrawRange& d : c.spec.draws.ranges)
    if (d.key == key) return d.where + ": draws." + std::string(d.whole ? "integer." : "uniform.") + key;
  for (std::size_t i = 0; i < c.spec.set.size(); ++i)
    if (c.spec.set[i].path == key) return c.spec.set_where[i] + ": set." + key;
  return {};
}

const std::vector<const char*>& metric_columns() {
  static const std::vector<const char*> names{"frames", "sim_seconds", "detection_rate", "centre_error_px_median",
                                              "position_error_m_rmse", "range_error_m_rmse", "bearing_error_deg_rmse",
                                              "follow_range_error_m_rmse", "max_lost_seconds", "reacquisitions",
                                              "collisions", "leader_lost", "false_detections"};
  return names;
}

// The error metrics summary.json gives p50 / p95 / max of.
const std::vector<const char*>& error_metrics() {
  static const std::vector<const char*> names{"centre_error_px_median", "position_error_m_rmse", "range_error_m_rmse",
                                              "bearing_error_deg_rmse", "follow_range_error_m_rmse", "max_lost_seconds"};
  return names;
}

double metric(const control::Metrics& m, const std::string& name) {
  if (name == "frames") return m.frames;
  if (name == "sim_seconds") return m.sim_seconds;
  if (name == "detection_rate") return m.detection_rate;
  if (name == "centre_error_px_median") return m.centre_error_px_median;
  if (name == "position_error_m_rmse") return m.position_error_m_rmse;
  if (name == "range_error_m_rmse") return m.range_error_m_rmse;
  if (name == "bearing_error_deg_rmse") return m.bearing_error_deg_rmse;
  if (name == "follow_range_error_m_rmse") return m.follow_range_error_m_rmse;
  if (name == "max_lost_seconds") return m.max_lost_seconds;
  if (name == "reacquisitions") return m.reacquisitions;
  if (name == "collisions") return m.collisions;
  if (name == "leader_lost") return m.leader_lost ? 1.0 : 0.0;
  if (name == "false_detections") return m.false_detections;
  throw std::logic_error("no metric " + name);
}

std::string number(double x) { return std::isfinite(x) ? format_double(x) : std::string(); }
// report.md rounds (4 significant digits); results.csv and summary.json keep every digit.
std::string shown(double x) {
  if (!std::isfinite(x)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}
nlohmann::json json_number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

const control::FollowCriteria& criteria_of(const sim::CampaignSpec& spec, const std::string& scene) {
  for (const sim::SceneCriteria& sc : spec.scene_criteria)
    if (sc.scene == scene) return sc.criteria;
  return spec.criteria;
}

std::string spec_copy_path(const std::string& dir) { return (fs::path(dir) / "spec.yaml").string(); }
fs::path run_dir(const std::string& dir, const CampaignRun& r) { return fs::path(dir) / "runs" / r.id; }
fs::path partial_dir(const std::string& dir, const CampaignRun& r) {
  return fs::path(dir) / "runs" / (r.id + ".partial");
}
bool complete(const std::string& dir, const CampaignRun& r) {
  std::error_code ec;
  return fs::is_regular_file(run_dir(dir, r) / "metrics.json", ec);
}

std::string png(const cv::Mat& img) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", img, buf, {cv::IMWRITE_PNG_COMPRESSION, 3})) throw std::runtime_error("cannot encode a plot");
  return {buf.begin(), buf.end()};
}

// The run `r` made into DIR: its files in the partial folder, then one rename.
void make_run(const Campaign& c, const CampaignRun& r, const std::string& dir) {
  const sim::Scene scene = campaign_scene(c, r);
  const FollowingRun run = run_following(scene, {}, c.spec.detector == "scene" ? "" : c.spec.detector);
  nlohmann::json metrics = following_metrics_json(scene, run);
  // The wall clock differs from one try to the next: a campaign's files hold only what
  // its parameters determine.
  metrics.erase("wall_seconds");
  metrics.erase("realtime_factor");
  nlohmann::json swept = nlohmann::json::object();
  for (const sim::Override& o : r.swept) swept[o.path] = o.value;
  metrics["run"] = {{"id", r.id},         {"index", r.index}, {"scene", r.scene_name},
                    {"preset", r.preset}, {"seed", r.seed},   {"swept", swept}};
  const fs::path part = partial_dir(dir, r);
  std::error_code ec;
  fs::remove_all(part, ec);
  fs::create_directories(part);
  const std::string m = metrics.dump(2) + "\n", f = control::frames_csv(run.result.frames);
  io::write_file(part / "frames.csv", f.data(), f.size(), false);
  io::write_file(part / "metrics.json", m.data(), m.size(), false);
  fs::rename(part, run_dir(dir, r));
}

double percentile(std::vector<double> v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  // Nearest rank: the smallest value with at least p of the values at or below it.
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

}  // namespace

std::string run_parameters(const Campaign& c, const CampaignRun& r) {
  std::string out = "scene=" + r.scene_name + "\npreset=" + r.preset + "\nseed=" + std::to_string(r.seed) +
                    "\nsource=" + c.spec.source + "\ndetector=" + c.spec.detector +
                    "\nduration=" + format_double(c.spec.duration_s) + "\n";
  for (const sim::Override& o : c.spec.set) out += "set " + o.path + "=" + o.value + "\n";
  for (const sim::Override& o : r.swept) out += "swept " + o.path + "=" + o.value + "\n";
  return out;
}

Campaign expand_campaign(const sim::CampaignSpec& spec, const std::string& spec_file) {
  Campaign c;
  c.spec = spec;
  c.spec_file = spec_file;
  for (const sim::CampaignAxis& a : spec.grid) c.axes.push_back(a.key);
  for (const sim::CampaignDrawRange& d : spec.draws.ranges) c.axes.push_back(d.key);

  // The drawn values: draw j, range k is the (j * ranges + k)-th output of the stream.
  std::vector<std::vector<sim::Override>> draws(std::max(1, spec.draws.count));
  if (spec.draws.count > 0) {
    SplitMix64 rng(static_cast<std::uint64_t>(spec.draws.seed));
    for (auto& d : draws) {
      for (const sim::CampaignDrawRange& range : spec.draws.ranges) {
        const double u = rng.uniform();
        const double x = range.whole ? std::min(range.hi, range.lo + std::floor(u * (range.hi - range.lo + 1.0)))
                                     : range.lo + u * (range.hi - range.lo);
        d.push_back({range.key, format_double(x)});
      }
    }
  }
  // The grid's combinations, the last axis varying fastest.
  std::vector<std::vector<sim::Override>> combos{{}};
  for (const sim::CampaignAxis& a : spec.grid) {
    std::vector<std::vector<sim::Override>> next;
    for (const auto& prefix : combos)
      for (const std::string& v : a.values) {
        next.push_back(prefix);
        next.back().push_back({a.key, v});
      }
    combos = std::move(next);
  }
  std::set<std::string> ids;
  for (std::size_t s = 0; s < spec.scenes.size(); ++s)
    for (const std::string& preset : spec.presets)
      for (const auto& combo : combos)
        for (const auto& drawn : draws)
          for (std::uint64_t seed : spec.seeds) {
            CampaignRun r;
            r.index = c.runs.size();
            r.scene = s;
            r.scene_name = scene_run_name(spec.scenes[s]);
            r.preset = preset;
            r.seed = seed;
            r.swept = combo;
            r.swept.insert(r.swept.end(), drawn.begin(), drawn.end());
            r.id = id_part(r.scene_name) + "-" + id_part(preset) + "-s" + std::to_string(seed) + "-" +
                   core::fnv1a64_hex(run_parameters(c, r)).substr(0, 8);
            if (!ids.insert(r.id).second)
              throw std::invalid_argument(spec_file + ": two runs with the parameters of " + r.id +
                                          " (a preset or value given twice?)");
            c.runs.push_back(std::move(r));
          }
  return c;
}

sim::Scene campaign_scene(const Campaign& c, const CampaignRun& r) {
  const std::string& entry = c.spec.scenes[r.scene];
  std::string file;
  if (entry != "default") file = (fs::path(c.spec_file).parent_path() / entry).lexically_normal().string();
  std::vector<sim::Override> o{{"cmos.preset", r.preset},
                               {"seed", std::to_string(r.seed)},
                               {"controller.source", c.spec.source}};
  if (c.spec.duration_s > 0) o.push_back({"duration", format_double(c.spec.duration_s)});
  o.insert(o.end(), c.spec.set.begin(), c.spec.set.end());
  o.insert(o.end(), r.swept.begin(), r.swept.end());
  std::error_code ec;
  if (!file.empty() && !fs::is_regular_file(file, ec))
    throw std::invalid_argument(c.spec.scene_where[r.scene] + ": scenes: " + entry + ": no such scene file (" + file + ")");
  try {
    return sim::load_scene_or_default(file, o);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    // "--set: KEY: problem" is about a value of the spec: point at its line.
    constexpr std::string_view kSet = "--set: ";
    if (what.starts_with(kSet)) {
      const std::size_t colon = what.find(": ", kSet.size());
      if (colon != std::string::npos) {
        const std::string where = where_given(c, what.substr(kSet.size(), colon - kSet.size()));
        if (!where.empty()) throw std::invalid_argument(where + ": " + what.substr(colon + 2) + " (run " + r.id + ")");
      }
    }
    throw std::invalid_argument(what + " (run " + r.id + " of " + c.spec_file + ")");
  }
}

void validate_campaign(const Campaign& c) {
  for (const CampaignRun& r : c.runs) (void)campaign_scene(c, r);
}

CampaignRunStats run_campaign(const Campaign& c, const std::string& spec_text, const std::string& dir,
                              const CampaignRunOptions& options) {
  const fs::path copy = spec_copy_path(dir);
  std::error_code ec;
  if (fs::exists(copy, ec)) {
    if (read_input_file(copy.string(), sim::kMaxCampaignSpecBytes, "campaign spec") != spec_text)
      throw std::invalid_argument(copy.string() + ": this folder holds a campaign of another spec (use another --out)");
  } else {
    io::write_file_atomic(copy, spec_text);
  }
  fs::create_directories(fs::path(dir) / "runs");
  if (options.shard) io::write_file_atomic(fs::path(dir) / "shards", std::to_string(options.shard->count) + "\n");

  CampaignRunStats stats;
  std::vector<const CampaignRun*> todo;
  for (const CampaignRun& r : c.runs) {
    if (options.shard && !options.shard->owns(r.index)) continue;
    ++stats.runs;
    if (complete(dir, r)) ++stats.skipped;
    else todo.push_back(&r);
  }
  const auto start = std::chrono::steady_clock::now();
  io::ProgressBar bar(options.progress, todo.size(), "runs");
  const unsigned jobs =
      std::max(1u, static_cast<unsigned>(std::min<std::size_t>(options.jobs, std::max<std::size_t>(1, todo.size()))));
  if (jobs > 1) sim::release_camera_threads();  // its idle workers would forbid the fork
  if (jobs > 1 && io::single_threaded()) {
    // Worker processes: Mesa's llvmpipe rasterises the frames of every context of one
    // process in turn (one rasteriser per screen, one screen per process), so renderers on
    // threads wait for each other; in processes they do not (docs/performance.md).
    try {
      io::for_each_in_processes(
          todo.size(), jobs, [&](std::size_t i) { make_run(c, *todo[i], dir); },
          [&](std::size_t d) { bar.update(d); });
    } catch (const io::ItemFailed& e) {
      throw std::runtime_error("run " + todo.at(e.item())->id + ": " + e.reason());
    }
    bar.finish();
    stats.done = todo.size();
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return stats;
  }
  // Threads (one, or where this process already runs others and so must not fork).
  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<bool> stop{false};
  std::mutex m;
  std::exception_ptr first_error;
  std::string failed_id;
  const auto worker = [&] {
    while (!stop) {
      const std::size_t i = next++;
      if (i >= todo.size()) return;
      try {
        make_run(c, *todo[i], dir);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(m);
        if (!first_error) first_error = std::current_exception(), failed_id = todo[i]->id;
        stop = true;
        return;
      }
      const std::size_t d = ++done;
      const std::lock_guard<std::mutex> lock(m);
      bar.update(d);
    }
  };
  std::vector<std::thread> threads;
  for (unsigned j = 1; j < jobs; ++j) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  if (first_error) {
    try {
      std::rethrow_exception(first_error);
    } catch (const std::exception& e) {
      throw std::runtime_error("run " + failed_id + ": " + e.what());
    }
  }
  bar.finish();
  stats.done = done;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

CampaignVerdict merge_campaign(const std::string& dir, std::optional<std::uint64_t> shards) {
  const std::string spec_path = spec_copy_path(dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::invalid_argument(dir + ": not a directory");
  if (!fs::exists(spec_path, ec)) throw std::invalid_argument(dir + ": no spec.yaml (not a campaign folder)");
  const Campaign c = expand_campaign(sim::load_campaign_spec(spec_path), spec_path);
  std::uint64_t n = 1;
  if (shards) {
    n = *shards;
    if (const std::string problem = core::shard_problem(0, n); !problem.empty())
      throw std::invalid_argument("--shards " + std::to_string(n) + ": " + problem);
  } else if (fs::exists(fs::path(dir) / "shards", ec)) {
    const std::string path = (fs::path(dir) / "shards").string();
    const std::string text = read_input_file(path, 64, "shard count");
    n = core::parse_shard("0/" + text.substr(0, text.find('\n')), path).count;
  }

  CampaignVerdict verdict;
  verdict.runs = c.runs.size();
  std::vector<control::Metrics> metrics(c.runs.size());
  for (const CampaignRun& r : c.runs) {
    if (!complete(dir, r)) {
      verdict.missing.push_back({r.id, {r.index % n, n}});
      continue;
    }
    const std::string path = (run_dir(dir, r) / "metrics.json").string();
    try {
      metrics[r.index] = control::metrics_from_json(nlohmann::json::parse(read_input_file(path, 1 << 20, "metrics file")));
    } catch (const nlohmann::json::exception& e) {
      throw std::invalid_argument(path + ": " + e.what());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(path + ": " + e.what());
    }
  }
  if (!verdict.missing.empty()) return verdict;

  // Verdicts, results.csv.
  const std::vector<std::string>& crit = control::criterion_names();
  std::vector<std::vector<control::CriterionResult>> judged;
  std::ostringstream csv;
  csv << "index,id,scene,preset,seed";
  for (const std::string& a : c.axes) csv << ',' << csv_cell(a);
  for (const char* m : metric_columns()) csv << ',' << m;
  for (const std::string& k : crit) csv << ",pass_" << k;
  csv << ",pass,failed\n";
  std::vector<bool> pass(c.runs.size());
  for (const CampaignRun& r : c.runs) {
    judged.push_back(control::judge(metrics[r.index], criteria_of(c.spec, r.scene_name)));
    std::string failed;
    bool ok = true;
    for (const control::CriterionResult& v : judged.back())
      if (!v.pass) ok = false, failed += (failed.empty() ? "" : "; ") + v.detail;
    pass[r.index] = ok;
    verdict.passed += ok;
    csv << r.index << ',' << r.id << ',' << csv_cell(r.scene_name) << ',' << r.preset << ',' << r.seed;
    for (const sim::Override& o : r.swept) csv << ',' << csv_cell(o.value);
    for (const char* m : metric_columns()) csv << ',' << number(metric(metrics[r.index], m));
    for (const control::CriterionResult& v : judged.back()) csv << ',' << (v.pass ? 1 : 0);
    csv << ',' << (ok ? 1 : 0) << ',' << csv_cell(failed) << '\n';
  }

  // summary.json.
  const double total = static_cast<double>(c.runs.size());
  nlohmann::json summary;
  summary["campaign"] = c.spec.name;
  summary["runs"] = c.runs.size();
  summary["passed"] = verdict.passed;
  summary["pass_rate"] = static_cast<double>(verdict.passed) / total;
  nlohmann::json per_criterion = nlohmann::json::object();
  for (std::size_t k = 0; k < crit.size(); ++k) {
    std::size_t p = 0;
    for (const auto& j : judged) p += j[k].pass;
    per_criterion[crit[k]] = static_cast<double>(p) / total;
  }
  summary["criteria_pass_rate"] = per_criterion;
  nlohmann::json errors = nlohmann::json::object();
  for (const char* name : error_metrics()) {
    std::vector<double> v;
    for (const control::Metrics& m : metrics) v.push_back(metric(m, name));
    errors[name] = {{"p50", json_number(percentile(v, 0.5))},
                    {"p95", json_number(percentile(v, 0.95))},
                    {"max", json_number(percentile(v, 1.0))}};
  }
  summary["errors"] = errors;
  // The worst runs: most criteria failed, then largest follow-range error (NaN first), then index.
  std::vector<std::size_t> order(c.runs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const auto fails = [&](std::size_t i) {
    return std::count_if(judged[i].begin(), judged[i].end(), [](const auto& v) { return !v.pass; });
  };
  const auto follow_err = [&](std::size_t i) {
    const double e = metrics[i].follow_range_error_m_rmse;
    return std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
  };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (fails(a) != fails(b)) return fails(a) > fails(b);
    return follow_err(a) > follow_err(b);
  });
  constexpr std::size_t kWorst = 10;
  nlohmann::json worst = nlohmann::json::array();
  for (std::size_t w = 0; w < std::min(kWorst, order.size()); ++w) {
    const std::size_t i = order[w];
    nlohmann::json failed = nlohmann::json::array();
    for (const auto& v : judged[i])
      if (!v.pass) failed.push_back(v.detail);
    worst.push_back({{"id", c.runs[i].id},
                     {"follow_range_error_m_rmse", json_number(metrics[i].follow_range_error_m_rmse)},
                     {"position_error_m_rmse", json_number(metrics[i].position_error_m_rmse)},
                     {"failed", failed}});
  }
  summary["worst"] = worst;
  std::vector<std::string> scene_names;
  for (const std::string& s : c.spec.scenes) scene_names.push_back(scene_run_name(s));
  nlohmann::json per_scene = nlohmann::json::object();
  std::vector<double> scene_rate;
  for (const std::string& s : scene_names) {
    std::size_t runs = 0, passed = 0;
    for (const CampaignRun& r : c.runs)
      if (r.scene_name == s) ++runs, passed += pass[r.index];
    per_scene[s] = {{"runs", runs}, {"passed", passed}};
    scene_rate.push_back(static_cast<double>(passed) / static_cast<double>(runs));
  }
  summary["scenes"] = per_scene;

  // Plots: the CDF of the two errors, the pass map over the first two axes with more than
  // one value (scene, preset, grid keys, seed), pass rate per scene.
  Series pos{"position error (m)", {}, {}, {40, 160, 40}}, follow{"follow range error (m)", {}, {}, {200, 110, 30}};
  const auto cdf = [&](Series& s, double control::Metrics::*member) {
    std::vector<double> v;
    for (const control::Metrics& m : metrics)
      if (std::isfinite(m.*member)) v.push_back(m.*member);
    std::sort(v.begin(), v.end());
    for (std::size_t i = 0; i < v.size(); ++i)
      s.x.push_back(v[i]), s.y.push_back(static_cast<double>(i + 1) / static_cast<double>(v.size()));
  };
  cdf(pos, &control::Metrics::position_error_m_rmse);
  cdf(follow, &control::Metrics::follow_range_error_m_rmse);
  const cv::Mat cdf_plot = plot_lines({"CDF of the run errors (RMSE per run)", "m", "fraction of runs", 900, 500, false},
                                      {pos, follow});
  struct Axis {
    std::string name;
    std::vector<std::string> values;
    std::function<std::string(const CampaignRun&)> of;
  };
  std::vector<Axis> axes;
  axes.push_back({"scene", scene_names, [](const CampaignRun& r) { return r.scene_name; }});
  axes.push_back({"preset", c.spec.presets, [](const CampaignRun& r) { return r.preset; }});
  for (std::size_t k = 0; k < c.spec.grid.size(); ++k)
    axes.push_back({c.spec.grid[k].key, c.spec.grid[k].values, [k](const CampaignRun& r) { return r.swept[k].value; }});
  std::vector<std::string> seeds;
  for (std::uint64_t s : c.spec.seeds) seeds.push_back(std::to_string(s));
  axes.push_back({"seed", seeds, [](const CampaignRun& r) { return std::to_string(r.seed); }});
  std::vector<const Axis*> swept;
  for (const Axis& a : axes)
    if (a.values.size() > 1) swept.push_back(&a);
  const Axis all{"all runs", {"all"}, [](const CampaignRun&) { return std::string("all"); }};
  while (swept.size() < 2) swept.push_back(&all);
  const Axis &ax = *swept[0], &ay = *swept[1];
  std::vector<std::vector<double>> cells(ay.values.size(), std::vector<double>(ax.values.size(), 0.0));
  std::vector<std::vector<double>> counts = cells;
  for (const CampaignRun& r : c.runs) {
    const auto col = std::find(ax.values.begin(), ax.values.end(), ax.of(r)) - ax.values.begin();
    const auto row = std::find(ay.values.begin(), ay.values.end(), ay.of(r)) - ay.values.begin();
    cells[row][col] += pass[r.index];
    counts[row][col] += 1;
  }
  for (std::size_t y = 0; y < cells.size(); ++y)
    for (std::size_t x = 0; x < cells[y].size(); ++x)
      cells[y][x] = counts[y][x] > 0 ? cells[y][x] / counts[y][x] : std::numeric_limits<double>::quiet_NaN();
  const cv::Mat map_plot = plot_heatmap("Pass rate: " + ax.name + " x " + ay.name, ax.values, ay.values, ax.name, ay.name, cells);
  const cv::Mat scene_plot = plot_bars("Pass rate per scene", scene_names, scene_rate, "pass rate", 1.0);

  // report.md.
  std::ostringstream md;
  md << "# Campaign " << c.spec.name << "\n\n"
     << c.runs.size() << " runs: " << verdict.passed << " pass, " << c.runs.size() - verdict.passed << " fail (pass rate "
     << shown(static_cast<double>(verdict.passed) / total) << "). Source " << c.spec.source << ", detector "
     << c.spec.detector << ". Every number below is in `results.csv` (one row per run) and `summary.json`.\n\n"
     << "## Criteria\n\n| criterion | bound | pass rate |\n|---|---|---|\n";
  const control::FollowCriteria& cr = c.spec.criteria;
  const std::vector<std::string> bounds{"<= " + format_double(cr.max_follow_range_rmse_m) + " m",
                                        ">= " + format_double(cr.min_detection_rate),
                                        "<= " + format_double(cr.max_position_rmse_m) + " m",
                                        "<= " + std::to_string(cr.max_collisions),
                                        cr.allow_leader_lost ? "allowed" : "not allowed"};
  for (std::size_t k = 0; k < crit.size(); ++k)
    md << "| " << crit[k] << " | " << bounds[k] << " | " << shown(per_criterion[crit[k]].get<double>()) << " |\n";
  for (const sim::SceneCriteria& sc : c.spec.scene_criteria)
    md << "\nScene `" << sc.scene << "` is judged by its own criteria (`scene_criteria` in the spec).\n";
  md << "\n## Errors over the runs\n\n| metric | p50 | p95 | max |\n|---|---|---|---|\n";
  for (const char* name : error_metrics()) {
    const auto cell = [&](const char* q) {
      const nlohmann::json& v = errors[name][q];
      return v.is_null() ? std::string("-") : shown(v.get<double>());
    };
    md << "| " << name << " | " << cell("p50") << " | " << cell("p95") << " | " << cell("max") << " |\n";
  }
  md << "\n![CDF of the errors](cdf.png)\n\n## Per scene\n\n| scene | runs | pass |\n|---|---|---|\n";
  for (const std::string& s : scene_names)
    md << "| " << s << " | " << per_scene[s]["runs"].get<std::size_t>() << " | " << per_scene[s]["passed"].get<std::size_t>()
       << " |\n";
  md << "\n![Pass rate per scene](scenes.png)\n\n## Pass map\n\n![Pass rate over " << ax.name << " and " << ay.name
     << "](pass-map.png)\n\n## Worst runs\n\n| run | follow range error (m) | failed |\n|---|---|---|\n";
  for (const nlohmann::json& w : worst) {
    std::string failed;
    for (const auto& f : w["failed"]) failed += (failed.empty() ? "" : "; ") + f.get<std::string>();
    md << "| `" << w["id"].get<std::string>() << "` | "
       << (w["follow_range_error_m_rmse"].is_null() ? std::string("-") : shown(w["follow_range_error_m_rmse"].get<double>()))
       << " | " << (failed.empty() ? "-" : failed) << " |\n";
  }

  // All outputs staged, then renamed together.
  std::vector<io::StagedFile> staged;
  const auto stage = [&](const char* name, const std::string& bytes) {
    staged.emplace_back(fs::path(dir) / name, bytes);
  };
  stage("results.csv", csv.str());
  stage("summary.json", summary.dump(2) + "\n");
  stage("report.md", md.str());
  stage("cdf.png", png(cdf_plot));
  stage("pass-map.png", png(map_plot));
  stage("scenes.png", png(scene_plot));
  for (io::StagedFile& f : staged) f.commit();
  return verdict;
}

}  // namespace lfsim::harness
