// Hostile and careless input to the CLI, one row per case: the command, the exit code it
// must give, a fragment of the one line it must print on stderr, and the files it must not
// leave behind. Every row has failed once (docs/errors.md states the policy).
#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"
#include "lfsim/sim/render/renderer.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;

// Runs `lfsim ARGS` in `dir` (ARGS may redirect stdout; otherwise it is discarded).
lfsim::test::CliResult run(const fs::path& dir, const std::string& args) {
  std::string line = args;
  if (args.find('>') == std::string::npos) line.append(" >/dev/null");
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  const lfsim::test::CliResult r = lfsim::test::run_cli(line, lfsim::test::Stderr::kSeparate);
  fs::current_path(cwd);
  return r;
}

struct Case {
  const char* args;
  int code;
  const char* fragment;                // expected in the single stderr line
  std::vector<const char*> not_left;   // paths relative to the scratch folder
};

class BadInput : public testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir_ / "d.yaml");
    std::ofstream(dir_ / "deep.json") << std::string(100000, '[') << std::string(100000, ']');
    std::ofstream(dir_ / "grid.yaml") << "quick: true\nangles: [0, 95]\n";
    std::ofstream(dir_ / "grid-zero.yaml") << "quick: true\nsamples: 0\n";
    std::ofstream(dir_ / "grid-kinds.yaml") << "quick: true\nkinds: [checker, april]\n";
    {  // broken images: half a PNG, a PPM whose raster ends early
      std::ifstream png(LFSIM_TEST_DATA_DIR "/sample.png", std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(png)), std::istreambuf_iterator<char>());
      std::ofstream(dir_ / "half.png", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
      std::ofstream(dir_ / "short.ppm", std::ios::binary) << "P6\n640 480\n255\nabc";
    }
    // Found by fuzz_calibration_csv: a reprojection fit whose m1 is 2e13 (its plane origin
    // crosses the focal plane), which calibrate wrote and measure refused.
    std::ofstream(dir_ / "huge-m.csv") << "x,y,u,v\n1,0.2,250.5,300\n1.5,-0.2,380,280\n2,0,320,260\n0.8,0.1,290,330\n"
                                          "1.2,0.3,230,295\n";
    // Outputs: a regular file where a directory is expected, a full device (/dev/full's
    // numbers, made here and never on /dev) as an annotated copy and as a calibration
    // file, and correspondences to calibrate from.
    std::ofstream(dir_ / "file") << "x\n";
    fs::create_directories(dir_ / "drawn");
    has_devices_ = ::mknod((dir_ / "full").c_str(), S_IFCHR | 0600, makedev(1, 7)) == 0 &&
                   ::mknod((dir_ / "drawn/sample.detect.png").c_str(), S_IFCHR | 0600, makedev(1, 7)) == 0 &&
                   fs::create_directories(dir_ / "rundir") &&
                   ::mknod((dir_ / "rundir/metrics.json").c_str(), S_IFCHR | 0600, makedev(1, 7)) == 0;
    std::ofstream pts(dir_ / "pts.csv");
    pts << "x,y,u,v\n";
    for (int i = 0; i < 12; ++i) {  // on the homography u = (320 + 400 x + 256 y) / w, v = (320 + 50 y) / w
      const double x = -0.3 + 0.1 * (i % 6), y = 0.8 + 0.4 * (i / 6), w = 1 + 0.8 * y;
      pts << x << ',' << y << ',' << (320 + 400 * x + 256 * y) / w << ',' << (320 + 50 * y) / w << '\n';
    }
    std::ofstream(dir_ / "sig.csv") << "x,y,u,v,sigma_px,sigma_m\n0,1,300,200,-0.5,0.004\n";
    std::ofstream(dir_ / "overflow.json") << R"({"format": "lfsim-calibration", "version": 1, "m": [1e999]})";
    std::ofstream(dir_ / "grid-list-key.yaml") << "[a]: 1\n";
    std::ofstream(dir_ / "grid-map-detector.yaml") << "detectors: [paper, {refined: 1}]\n";
    // Values the docs forbid and the messages that must name them.
    std::ofstream(dir_ / "dup.json") << R"({"format": "lfsim-calibration", "version": 1, "m": [1, 0, 0, 0, 1, 0, 0, 0],)"
                                     << R"( "m": [2, 0, 0, 0, 1, 0, 0, 0], "depth_sign": 1})";
    std::ofstream(dir_ / "huge_m.json") << R"({"format": "lfsim-calibration", "version": 1,)"
                                        << R"( "m": [1e308, 0, 0, 0, 1, 0, 0, 0], "depth_sign": 1})";
    {
      std::ofstream csv(dir_ / "huge.csv");
      csv << "x,y,u,v\n";
      for (int i = 0; i < 25; ++i) csv << 0.1 * (i % 5) << ',' << 0.5 + 0.1 * (i / 5) << ',' << 10 * i << ',' << 7 * i << '\n';
      csv << "1e308,1,2,3\n";
    }
    std::ofstream(dir_ / "binary.csv") << "x,y,u,v\n1,2,3,\xff\xfe\x01zz\n";
    // Photo textures: a PNG header announcing 10000 x 10000 pixels (nothing after it), bytes
    // that are no image, a scene naming a texture beside it that is not there.
    std::ofstream(dir_ / "huge-texture.png", std::ios::binary)
        << std::string("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\x27\x10\0\0\x27\x10\x08\x02\0\0\0\0\0\0\0", 33);
    std::ofstream(dir_ / "junk.jpg") << "xx";
    std::ofstream(dir_ / "photo-floor.yaml") << "world:\n  floor: {pattern: photo, texture: gone.jpg}\n";
    fs::create_directories(dir_ / "no-photos");
    // A dataset one of whose label files lacks a required key (detect-eval).
    fs::copy(LFSIM_TEST_DATA_DIR "/photo-corpus/render", dir_ / "ds-broken", fs::copy_options::recursive);
    std::ofstream(dir_ / "ds-broken/labels/000000003.json") << R"({"index": 3, "seed": 3})";
    std::ofstream(dir_ / "grid-look.yaml") << "quick: true\nappearances: [white-primary, pink-print]\n";
    std::ofstream(dir_ / "grid-photo.yaml") << "photo_samples: 2.5\n";
    // Campaign specs: a misspelt key, a grid value the scene refuses, a scene not there, a
    // drawn value out of a scene key's range.
    std::ofstream(dir_ / "camp-key.yaml") << "scenes: [default]\nsedes: [1, 2]\n";
    std::ofstream(dir_ / "camp-grid.yaml") << "scenes: [default]\ngrid:\n  camera.width: [320, 5]\n";
    std::ofstream(dir_ / "camp-scene.yaml") << "scenes: [gone.yaml]\n";
    // The pnp measurement source on a scene whose leader shows the checker (no corners).
    std::ofstream(dir_ / "pnp-checker.yaml") << "name: pnp-checker\ncontroller:\n  source: pnp\n";
    std::ofstream(dir_ / "camp-pnp.yaml") << "scenes: [default]\nsource: pnp\ndetector: paper\n";
    std::ofstream(dir_ / "camp-pnp-checker.yaml") << "scenes: [default]\nsource: pnp\ndetector: scene\n";
    std::ofstream(dir_ / "camp-draw.yaml") << "scenes: [default]\ndraws: {count: 1, integer: {camera.width: [1, 2]}}\n";
  }
  bool has_devices_ = false;  // mknod needs root
  lfsim::test::ScratchDir scratch_{"lfsim-bad-input"};
  const fs::path& dir_ = scratch_.path();
};

// Render back-ends that cannot serve: one asked for by name that does not initialise (EGL
// without a vendor library) is failed work, exit 1, and leaves no output; one this build
// lacks is bad input, exit 2, at its key.
TEST_F(BadInput, RenderBackEndsThatCannotServe) {
  struct EnvCase {
    const char* env;
    std::string args;
    int code;
    const char* fragment;
  };
  std::vector<EnvCase> cases{{"__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent",
                              "render --frame 1 --set render.backend=egl --out a.png --labels a.json", 1,
                              "lfsim render: error: render.backend egl: cannot initialise: EGL: "}};
  for (const char* name : {"egl", "osmesa"}) {
    const std::vector<std::string>& built = lfsim::sim::built_render_backends();
    if (std::find(built.begin(), built.end(), name) != built.end()) continue;
    cases.push_back({"", std::string("render --frame 1 --set render.backend=").append(name).append(" --out a.png"), 2,
                     "is not built into this lfsim (built: "});
  }
  for (const EnvCase& c : cases) {
    SCOPED_TRACE(c.args);
    const fs::path cwd = fs::current_path();
    fs::current_path(dir_);
    const lfsim::test::CliResult r = lfsim::test::run_program(
        "env", std::string(c.env).append(" ").append(lfsim::test::quote(LFSIM_CLI)).append(" ").append(c.args),
        lfsim::test::Stderr::kSeparate);
    fs::current_path(cwd);
    EXPECT_EQ(r.code, c.code);
    EXPECT_NE(r.err.find(c.fragment), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "a.png"));
    EXPECT_FALSE(fs::exists(dir_ / "a.json"));
  }
}

TEST_F(BadInput, EachCaseExitsWithItsCodeAndOneLine) {
  const Case cases[] = {
      {"measure --calibration deep.json 1 2", 2, "deep.json: not a calibration file: arrays and objects nested deeper", {}},
      {"sim d.yaml", 2, "lfsim sim: d.yaml: is a directory (scene file expected)", {}},
      {"render d.yaml --out a.png", 2, "d.yaml: is a directory (scene file expected)", {"a.png"}},
      {"dataset d.yaml --count 1 --out ds", 2, "d.yaml: is a directory", {"ds"}},
      {"sim /dev/zero", 2, "/dev/zero: scene file larger than 67108864 bytes", {}},
      {"calibrate /dev/zero", 2, "/dev/zero: correspondence file larger than", {}},
      {"render --frame 100000000 --out a.png", 2, "--frame 100000000: past the end of scene default", {"a.png"}},
      {"render --set duration=1 --frame 30 --out b.png", 2, "frames 0..29 at 30 Hz", {"b.png"}},
      {"sim --duration nan", 2, "lfsim sim: --duration: 'nan' is not a finite number", {}},
      {"render --time nan --out x.png", 2, "lfsim render: --time: 'nan' is not a finite number", {"x.png"}},
      {"dataset --seed -1 --count 1 --out ds", 2, "--seed: '-1' is negative", {"ds"}},
      {"dataset --count -5 --out ds", 2, "--count: '-5' is negative", {"ds"}},
      {"sim --duration -1", 2, "lfsim sim: --duration:", {}},
      {"sim --duration 0.1 >/dev/full", 1, "lfsim sim: cannot write standard output", {}},
      {"stress --grid grid.yaml --out st", 2, "lfsim stress: grid.yaml:2: angles: 95 is outside the allowed range", {"st"}},
      {"stress --grid d.yaml --out st", 2, "lfsim stress: --grid:", {"st"}},
      // The joint calibration objective's stated noise.
      {"calibrate pts.csv --sigma-px 0 --sigma-m 0", 2, "lfsim calibrate: --sigma-px and --sigma-m: at most one may be 0", {}},
      {"calibrate pts.csv --sigma-m 20", 2, "--sigma-m 20: allowed 0 .. 10 m", {}},
      {"calibrate sig.csv", 2, "sig.csv:2: column 'sigma_px': -0.5 is negative", {}},
      {"calibrate-sim --out c.json --position-noise 0.5", 2, "--position-noise 0.5: allowed 0 .. 0.1 m", {"c.json"}},
      {"scene-keys nosuch", 2, "lfsim scene-keys: section: nosuch not in {world,", {}},
      // Outputs: checked before the work, every output of a command or none, no temporaries.
      {"sim --duration 0.1 --out d.yaml", 2, "lfsim sim: --out d.yaml: is a directory", {}},
      {"sim --duration 0.1 --out nodir/t.csv", 2, "--out nodir/t.csv: no such directory: 'nodir'", {"nodir"}},
      {"sim --duration 0.1 --out file/t.csv", 2, "--out file/t.csv: 'file' is not a directory", {}},
      {"sim --duration 0.1 --out - --json", 2, "--out - and --json both write standard output", {}},
      {"dataset --count 1 --out file", 2, "lfsim dataset: --out file: 'file' is not a directory", {}},
      {"run --duration 0.1 --out file", 2, "lfsim run: --out file: 'file' is not a directory", {}},
      {"stress --quick --out file", 2, "lfsim stress: --out file: 'file' is not a directory", {}},
      {"render --frame 0 --out ok.png --labels nodir/l.json", 2, "--labels nodir/l.json: no such directory", {"ok.png"}},
      {"render --frame 0 --out ok.png --labels ok.png", 2, "--labels ok.png: the same file as --out ok.png", {"ok.png"}},
      {"render --frame 0 --out - ", 2, "--out -: must end in .png", {}},
      {"calibrate-sim --points 4 --out f.json --plot nodir/f.png", 2, "--plot nodir/f.png: no such directory", {"f.json"}},
      {"calibrate-sim --points 4 --out - ", 2, "--out -: standard output is not offered", {}},
      {"detect --draw file " LFSIM_TEST_DATA_DIR "/sample.png", 2, "--draw file: 'file' is not a directory", {}},
      {"run --duration 0.1 --out -", 2, "lfsim run: --out -: an output directory expected", {"-"}},
      {"dataset --count 1 --out -", 2, "lfsim dataset: --out -: an output directory expected", {"-"}},
      // Fuzzed inputs (docs/fuzzing.md): a number beyond a double in a calibration file; grid
      // files with a list for a key or a detector, or without an end.
      {"measure --calibration overflow.json 1 2", 2, "overflow.json: not valid JSON: [json.exception.out_of_range.406] number overflow parsing '1e999'", {}},
      {"stress --grid grid-list-key.yaml --out st", 2, "grid-list-key.yaml:1: a key is a name", {"st"}},
      {"stress --grid grid-map-detector.yaml --out st", 2, "grid-map-detector.yaml:1: detectors: expected names", {"st"}},
      {"calibrate-sim --out c.json --set follower.camera.tilt_deg=45 --set follower.camera.forward_m=0.1", 2,
       "follower.camera (height_m, tilt_deg, forward_m, lateral_m, yaw_deg) with leader.identifier.centre_height_m: "
       "pinhole camera: the plane origin lies on the camera's focal plane", {"c.json"}},
      // Broken images: one line of ours, no decoder library text (exit 1: detect's failed work).
      {"detect half.png", 1, "lfsim detect: half.png: cannot decode image: PNG: ", {}},
      {"detect short.ppm", 1, "lfsim detect: short.ppm: cannot decode image: PNM: the raster ends early", {}},
      {"stress --grid grid-zero.yaml --out st", 2, "grid-zero.yaml:2: samples: 0 is outside the allowed range [1, 10000]", {"st"}},
      {"stress --grid /dev/zero --out st", 2, "/dev/zero: grid file larger than 1048576 bytes", {"st"}},
      // Values the docs forbid, and messages that blamed the wrong place.
      {"sim --duration 1 --set controller.miss_tolerance_s=0.01", 2,
       "--set: controller.miss_tolerance_s: value 0.01 <= the camera period 1/camera.rate_hz", {}},
      {"stress --samples 0 --out st", 2, "lfsim stress: --samples: Value 0 not in range 1 to 10000", {"st"}},
      {"stress --negatives 0 --out st", 2, "lfsim stress: --negatives: Value 0 not in range 1 to 10000", {"st"}},
      // Marker kinds (docs/stress.md, "Marker kinds"): a name, and each kind its detector.
      {"stress --quick --out st --kinds checker,qr", 2,
       "lfsim stress: stress option kinds: 'qr' is not one of checker, apriltag, aruco", {"st"}},
      {"stress --quick --out st --kinds checker,apriltag", 2,
       "lfsim stress: stress option kinds: apriltag has no detector among detectors (apriltag)", {"st"}},
      {"stress --grid grid-kinds.yaml --out st", 2, "grid-kinds.yaml:2: stress option kinds: 'april' is not one of", {"st"}},
      // Slurm job arrays (docs/scaling.md): refused before anything is written or submitted.
      {"dataset --count 1 --out ds --slurm --array-size 0", 2, "--array-size: Value 0 not in range 1 to 10000", {"ds"}},
      {"dataset --count 1 --out ds --slurm --array-size 10001", 2, "--array-size: Value 10001 not in range", {"ds"}},
      {"dataset --count 1 --out ds --slurm --shard 0/2", 2,
       "lfsim dataset: --slurm with --shard: the array chooses the shards", {"ds"}},
      {"dataset --count 1 --out ds --array-size 2", 2, "lfsim dataset: --array-size: only with --slurm", {"ds"}},
      {"dataset --count 1 --out ds --sbatch=--mem=1G", 2, "lfsim dataset: --sbatch: only with --slurm", {"ds"}},
      {"dataset --count 1 --out ds --dry-run", 2, "lfsim dataset: --dry-run: only with --slurm", {"ds"}},
      {"dataset --count 1 --out ds --slurm '--sbatch=--partition cpu'", 2,
       "--sbatch '--partition cpu': one sbatch option without spaces expected", {"ds"}},
      {"dataset --count 1 --out ds --slurm --sbatch=partition=cpu", 2,
       "--sbatch 'partition=cpu': one sbatch option expected, such as --sbatch=--partition=cpu", {"ds"}},
      {"stress --quick --out st --slurm --sbatch=--array=0-3", 2,
       "--sbatch '--array=0-3': set by the scripts themselves", {"st"}},
      {"stress --quick --out st --slurm --sbatch=-o/tmp/x", 2, "--sbatch '-o/tmp/x': set by the scripts themselves",
       {"st"}},
      {"stress --quick --out 'st\"q' --slurm --dry-run", 2, "holds a double quote, which an sbatch directive cannot carry",
       {"st\"q"}},
      {"stress --quick --out st --shard 3/3", 2, "lfsim stress: --shard '3/3': K = 3 not below N = 3; expected K/N with integers 0 <= K < N <= 10000",
       {"st"}},
      // One parser and one limit behind every --shard.
      {"stress --quick --out st --shard 0/10001", 2,
       "lfsim stress: --shard '0/10001': N = 10001 out of range (allowed 1..10000)", {"st"}},
      {"dataset --count 1 --out ds --shard 0/10001", 2,
       "lfsim dataset: --shard '0/10001': N = 10001 out of range (allowed 1..10000)", {"ds"}},
      {"dataset --count 1 --out ds --shard 1", 2, "lfsim dataset: --shard '1': expected K/N", {"ds"}},
      {"stress --quick --out st --dry-run", 2, "lfsim stress: --dry-run: only with --slurm", {"st"}},
      {"campaign none.yaml --out cs --slurm --shard 0/2", 2, "lfsim campaign: --slurm with --shard", {"cs"}},
      {"campaign none.yaml --out cs --array-size 4", 2, "lfsim campaign: --array-size: only with --slurm", {"cs"}},
      {"stress-merge nowhere", 2, "lfsim stress-merge: nowhere: no such directory", {}},
      {"stress-merge d.yaml --shards 0", 2, "--shards: Value 0 not in range 1 to 10000", {}},
      {"dataset-merge d.yaml --shards 2", 2, "lfsim dataset-merge: d.yaml: no dataset.json", {}},
      {"dataset-merge d.yaml", 2, "--shards is required", {}},
      {"render --camera '' --out a.png", 2, "lfsim render: --camera: empty preset name", {"a.png"}},
      {"calibrate huge.csv --plane-height -5 --out c.json", 2, "--plane-height -5: out of range (allowed 0 .. 10 m", {"c.json"}},
      {"measure --calibration huge_m.json --sigma-px 1e308 1 2", 2, "--sigma-px 1e+308: out of range (allowed 0 .. 1000 px)", {}},
      {"sim --duration 1 --set world..size=[4,4]", 2, "--set world..size: empty key after '.' at character 7", {}},
      {"sim --duration 1 --set world.size.=[4,4]", 2, "--set world.size.: empty key after the last '.' at character 11", {}},
      {"sim --duration 1 --set 'world.size[0=3'", 2, "--set world.size[0: '[' without a closing ']' at character 11", {}},
      {"sim --duration 1 --set 'world.size[0]=0.01'", 2, "lfsim sim: --set: world.size: element 0 = 0.01 out of range (allowed in [0.5, 1000])", {}},
      {"sim --duration 1 --set 'world.obstacles[5].radius=1'", 2,
       "--set world.obstacles[5].radius: index 5 out of range: world.obstacles has 0 entries", {}},
      {"measure --calibration dup.json 1 2", 2, "dup.json: key \"m\" given twice", {}},
      {"measure --calibration huge_m.json 1 2", 2, "huge_m.json: key 'm[0]': 1e+308 out of range (allowed |m| <= 1e100)", {}},
      {"calibrate huge.csv", 2, "huge.csv:27: column 'x': \"1e308\" out of range (allowed |value| <= 1e6", {}},
      {"calibrate binary.csv", 2, "binary.csv:2: column 'v': \"\\ufffd", {}},
      {"calibrate d.yaml", 2, "d.yaml: is a directory", {}},
      {"measure --calibration d.yaml 1 2", 2, "d.yaml: is a directory", {}},
      {"sim --duration 1 --set follower.camera.height_m=0.15", 2,
       "--set: follower.camera.height_m: value 0.15 is the identifier's height (leader.identifier.centre_height_m = 0.15)", {}},
      {"dataset --count 1 --format webdataset --shard-size 8589934592 --out ds", 2,
       "--shard-size 8589934592 out of range (allowed 1000000..8589934591 bytes", {"ds"}},
      {"run --duration 0 --out r", 2, "lfsim run: --duration 0: allowed > 0 .. 1e5 s", {"r"}},
      {"dataset --count 1 --jobs 0 --out ds", 2, "lfsim dataset: --jobs: Value 0 not in range 1 to 1024", {"ds"}},
      // The identifier's look and its dataset draws: unknown names, values out of range.
      {"sim --duration 1 --set leader.identifier.frame_colour=pink", 2,
       "lfsim sim: --set: leader.identifier.frame_colour: unknown value 'pink' (allowed: white, black, grey, none)", {}},
      {"sim --duration 1 --set leader.identifier.inks=cmyk", 2,
       "--set: leader.identifier.inks: unknown value 'cmyk' (allowed: primary, print)", {}},
      {"sim --duration 1 --set leader.identifier.block_aspect=0", 2,
       "--set: leader.identifier.block_aspect: value 0 out of range (allowed in [0.25, 4])", {}},
      {"sim --duration 1 --set leader.identifier.material=metal", 2,
       "--set: leader.identifier.material: unknown value 'metal' (allowed: matte, glossy)", {}},
      {"sim --duration 1 --set leader.identifier.specular=2", 2,
       "--set: leader.identifier.specular: value 2 out of range (allowed in [0, 1])", {}},
      // Fiducial tags: kind, family and id checked against the library's family tables.
      {"render --set leader.identifier.kind=qr --out a.png", 2,
       "lfsim render: --set: leader.identifier.kind: unknown value 'qr' (allowed: checker, apriltag, aruco)", {"a.png"}},
      {"render --set leader.identifier.kind=aruco --set leader.identifier.tag_id=50 --out a.png", 2,
       "lfsim render: --set: leader.identifier.tag_id: value 50 out of range for DICT_4X4_50 (allowed 0..49)", {"a.png"}},
      {"render --set leader.identifier.kind=apriltag --set leader.identifier.family=DICT_4X4_50 --out a.png", 2,
       "leader.identifier.family: unknown value 'DICT_4X4_50' for kind apriltag (allowed: tag36h11, tag25h9, tag16h5)",
       {"a.png"}},
      {"detect --mode apriltag --family tag99 " LFSIM_TEST_DATA_DIR "/sample.png", 2,
       "lfsim detect: unknown apriltag family 'tag99' (allowed: tag36h11, tag25h9, tag16h5)", {}},
      {"detect --mode aruco --tag-id 5000 " LFSIM_TEST_DATA_DIR "/sample.png", 2,
       "lfsim detect: aruco detector: id 5000 out of range for DICT_4X4_50 (allowed 0..49)", {}},
      // The measurement source: pnp needs a tag's corners.
      {"run --duration 1 --set controller.source=pnp --out r", 2,
       "lfsim run: --set: controller.source: value 'pnp' needs a fiducial tag on the leader (leader.identifier.kind is "
       "checker; allowed with kind apriltag or aruco, or source vision | oracle)",
       {"r"}},
      {"run pnp-checker.yaml --duration 1 --out r", 2,
       "pnp-checker.yaml:3: controller.source: value 'pnp' needs a fiducial tag on the leader", {"r"}},
      {"campaign camp-pnp.yaml --out cp", 2,
       "lfsim campaign: camp-pnp.yaml:3: detector: value 'paper' gives no tag corners for source pnp (allowed: scene, "
       "apriltag, aruco)",
       {"cp"}},
      {"campaign camp-pnp-checker.yaml --out cp", 2,
       "lfsim campaign: --set: controller.source: value 'pnp' needs a fiducial tag on the leader", {"cp"}},
      {"sim --duration 1 --set controller.source=sonar", 2,
       "--set: controller.source: unknown value 'sonar' (allowed: vision, pnp, oracle)", {}},
      // Dataset formats and label options.
      {"dataset --count 1 --out ds --missing-points none", 2,
       "lfsim dataset: --missing-points 'none' unknown (allowed null, zeros)", {"ds"}},
      {"dataset --count 1 --out ds --format yaml", 2,
       "lfsim dataset: --format 'yaml' unknown (allowed folder, coco, webdataset, yolo)", {"ds"}},
      {"render --set leader.identifier.shininess=0 --out a.png", 2,
       "lfsim render: --set: leader.identifier.shininess: value 0 out of range (allowed in [1, 10000])", {"a.png"}},
      {"dataset --count 1 --out ds --set 'dataset.identifier.frame_colours=[white, pink]'", 2,
       "--set: dataset.identifier.frame_colours: element 1: unknown value 'pink' (allowed: white, black, grey, none)",
       {"ds"}},
      {"dataset --count 1 --out ds --set 'dataset.identifier.block_aspect=[0.1, 2]'", 2,
       "--set: dataset.identifier.block_aspect: min 0.1 < 0.25 (allowed [0, 0] = the scene's own, or [min, max] in [0.25, 4])",
       {"ds"}},
      {"dataset --count 1 --out ds --set 'dataset.identifier.border_m=[0.01, 2]'", 2,
       "--set: dataset.identifier.border_m: element 1 = 2 out of range (allowed in [0, 1])", {"ds"}},
      {"dataset --count 1 --out ds --set 'dataset.identifier.specular=[0.1, 0.2]'", 2,
       "--set: dataset.identifier.specular: used only with identifier.materials", {"ds"}},
      {"dataset --count 1 --out ds --set 'dataset.leader_colour.classes=[blue]'", 2,
       "--set: dataset.leader_colour.classes: element 0: unknown value 'blue' (allowed: dark, grey, red, green, other)",
       {"ds"}},
      // Photo textures: a missing, too large, undecodable or absent texture file, at its key.
      {"render photo-floor.yaml --out a.png", 2, "photo-floor.yaml:2: world.floor.texture: gone.jpg: cannot open texture file: no such file", {"a.png"}},
      {"render --set world.floor.pattern=photo --set world.floor.texture=huge-texture.png --out a.png", 2,
       "world.floor.texture: huge-texture.png: the image header announces 10000x10000 pixels (allowed at most 40000000)", {"a.png"}},
      {"render --set world.wall.pattern=photo --set world.wall.texture=junk.jpg --out a.png", 2,
       "world.wall.texture: junk.jpg: cannot decode image: not a PNG, JPEG or PNM", {"a.png"}},
      {"render --set world.wall.pattern=photo --set world.wall.texture=d.yaml --out a.png", 2,
       "world.wall.texture: d.yaml: is a directory (texture file expected)", {"a.png"}},
      {"dataset --set world.floor.pattern=photo --set world.floor.texture=/dev/zero --count 1 --out ds", 2,
       "world.floor.texture: /dev/zero: texture file larger than 67108864 bytes", {"ds"}},
      {"render --set world.wall.pattern=photo --out a.png", 2, "world.wall.texture: pattern 'photo' needs a texture", {"a.png"}},
      {"dataset --count 1 --out ds --set 'dataset.backgrounds.photos=[gone]' --set dataset.backgrounds.walls_share=1", 2,
       "lfsim dataset: dataset.backgrounds.photos: gone: no such file or folder", {"ds"}},
      {"dataset --count 1 --out ds --source composite --set 'dataset.backgrounds.photos=[no-photos]'", 2,
       "dataset.backgrounds.photos: no-photos: no .jpg, .jpeg or .png files in this folder", {"ds"}},
      {"dataset --count 1 --out ds --set dataset.backgrounds.floor_share=0.5", 2,
       "dataset.backgrounds.floor_share: photos on walls or floor need backgrounds.photos", {"ds"}},
      {"dataset --count 1 --out ds --source photos", 2, "lfsim dataset: --source photos: unknown (allowed render, composite)", {"ds"}},
      // Camera lens and ISP stages, and the ranges a dataset draws them from: values outside their tables.
      {"render --frame 0 --set cmos.defocus.radius_px=9 --out a.png", 2,
       "lfsim render: --set: cmos.defocus.radius_px: value 9 out of range (allowed in [0.05, 8])", {"a.png"}},
      {"render --frame 0 --set cmos.defocus.model=box --out a.png", 2,
       "--set: cmos.defocus.model: unknown value 'box' (allowed: disc, gaussian)", {"a.png"}},
      {"render --frame 0 --set cmos.defocus.sigma_px=3 --out a.png", 2,
       "--set: cmos.defocus.sigma_px: value 3 out of range (allowed in [0.05, 2.6])", {"a.png"}},
      {"render --frame 0 --set cmos.lateral_ca.red_scale=0.1 --out a.png", 2,
       "--set: cmos.lateral_ca.red_scale: value 0.1 out of range (allowed in [-0.05, 0.05])", {"a.png"}},
      {"render --frame 0 --set cmos.sharpen.amount=-1 --out a.png", 2,
       "--set: cmos.sharpen.amount: value -1 out of range (allowed in [0, 5])", {"a.png"}},
      {"render --frame 0 --set cmos.chroma_denoise.sigma_px=0 --out a.png", 2,
       "--set: cmos.chroma_denoise.sigma_px: value 0 out of range (allowed in [0.1, 8])", {"a.png"}},
      {"render --frame 0 --set cmos.yuv.format=411 --out a.png", 2,
       "--set: cmos.yuv.format: unknown value '411' (allowed: 444, 422, 420)", {"a.png"}},
      {"render --frame 0 --set cmos.yuv.upsample=cubic --out a.png", 2,
       "--set: cmos.yuv.upsample: unknown value 'cubic' (allowed: nearest, bilinear)", {"a.png"}},
      {"dataset --count 1 --set dataset.camera_stages.defocus.share=1.5 --out ds", 2,
       "--set: dataset.camera_stages.defocus.share: value 1.5 out of range (allowed in [0, 1])", {"ds"}},
      {"dataset --count 1 --set 'dataset.camera_stages.sharpen.amount=[1, 0.2]' --out ds", 2,
       "--set: dataset.camera_stages.sharpen.amount: min 1 > max 0.2", {"ds"}},
      {"dataset --count 1 --set 'dataset.camera_stages.lateral_ca.scale=[-0.1, 0]' --out ds", 2,
       "--set: dataset.camera_stages.lateral_ca.scale: element 0 = -0.1 out of range (allowed in [-0.05, 0.05])", {"ds"}},
      {"dataset --count 1 --set 'dataset.camera_stages.yuv.formats=[420, 411]' --out ds", 2,
       "--set: dataset.camera_stages.yuv.formats: element 1: unknown value '411' (allowed: 444, 422, 420)", {"ds"}},
      {"dataset --count 1 --set 'dataset.camera_stages.defocus.models=[]' --out ds", 2,
       "--set: dataset.camera_stages.defocus.models: expected at least 1 name", {"ds"}},
      // detect-eval: no dataset, broken labels, unknown detectors and tolerances; no output left.
      {"detect-eval gone --json e.json", 2, "lfsim detect-eval: gone: not a directory", {"e.json"}},
      {"detect-eval no-photos", 2, "lfsim detect-eval: no-photos: no dataset found", {}},
      {"detect-eval ds-broken --json e.json --csv e.csv", 2,
       "lfsim detect-eval: ds-broken/labels/000000003.json: camera: missing", {"e.json", "e.csv"}},
      {"detect-eval ds-broken --detectors paper,yolo", 2, "--detectors: yolo not in {paper,refined,opencv_baseline}", {}},
      {"detect-eval ds-broken --found-px 0", 2, "--found-px: '0' is not a number in (0, 1000] px", {}},
      {"detect-eval ds-broken --csv gone/e.csv", 2, "lfsim detect-eval: --csv gone/e.csv: no such directory", {}},
      // Stress looks, surroundings and photo samples: each bad value named with what is allowed.
      {"stress --appearances white-neon --out st", 2, "lfsim stress: stress option appearances: 'white-neon' has no inks",
       {"st"}},
      {"stress --appearances white-print-a9 --out st", 2, "appearances: 'white-print-a9' has a bad aspect", {"st"}},
      {"stress --appearances white-print-shiny --out st", 2, "'white-print-shiny' has an unknown part 'shiny'", {"st"}},
      {"stress --backgrounds beach --out st", 2,
       "stress option backgrounds: 'beach' is not one of enclosure, photo-walls, photo-floor, photo", {"st"}},
      {"stress --photo-samples -1 --out st", 2, "lfsim stress: --photo-samples: Value -1 not in range 0 to 10000", {"st"}},
      {"stress --grid grid-look.yaml --out st", 2, "grid-look.yaml:2: stress option appearances: 'pink-print' has no frame",
       {"st"}},
      {"stress --grid grid-photo.yaml --out st", 2,
       "grid-photo.yaml:1: photo_samples: 2.5 is outside the allowed range [0, 10000] (whole numbers)", {"st"}},
      // The pattern filter: an unknown filter named with those allowed, no image left.
      {"render --frame 0 --set camera.pattern_filter=blur --out f.png", 2,
       "lfsim render: --set: camera.pattern_filter: unknown value 'blur' (allowed: box, none)", {"f.png"}},
      // Render back-ends: a name that is none (one this build lacks: BadInput.RenderBackEnds...).
      {"render --set render.backend=vulkan --out a.png", 2,
       "lfsim render: --set: render.backend: unknown value 'vulkan' (allowed: auto, egl, osmesa)", {"a.png"}},
      {"run --duration 0.2 --set render.backend=gl --out rb", 2, "--set: render.backend: unknown value 'gl'", {"rb"}},
      // Campaigns: the spec's errors at its lines, every run's scene built before any run
      // starts (no campaign folder is made), bad shards and flags.
      {"campaign camp-key.yaml --out c", 2, "lfsim campaign: camp-key.yaml:2: sedes: unknown key", {"c"}},
      {"campaign camp-grid.yaml --out c", 2,
       "lfsim campaign: camp-grid.yaml:3: grid.camera.width: value 5 out of range (allowed in [16, 8192]) (run default-",
       {"c"}},
      {"campaign camp-scene.yaml --out c", 2, "camp-scene.yaml:1: scenes: gone.yaml: no such scene file", {"c"}},
      {"campaign camp-draw.yaml --out c", 2, "camp-draw.yaml:2: draws.integer.camera.width: value 2 out of range", {"c"}},
      {"campaign gone.yaml --out c", 2, "lfsim campaign: gone.yaml: cannot open campaign spec: no such file", {"c"}},
      {"campaign camp-key.yaml --out c --shard 2/2", 2, "lfsim campaign: --shard '2/2': K = 2 not below N = 2; expected K/N with integers 0 <= K < N <= 10000", {"c"}},
      {"campaign camp-key.yaml --out c --shard 1", 2, "lfsim campaign: --shard '1': expected K/N", {"c"}},
      {"campaign camp-key.yaml --out c --jobs 0", 2, "lfsim campaign: --jobs: Value 0 not in range 1 to 1024", {"c"}},
      {"campaign camp-grid.yaml", 2, "lfsim campaign: --out: required", {}},
      {"campaign-merge gone", 2, "lfsim campaign-merge: gone: not a directory", {}},
      {"campaign-merge no-photos", 2, "lfsim campaign-merge: no-photos: no spec.yaml (not a campaign folder)", {}},
      {"campaign-merge no-photos --shards 0", 2, "--shards: Value 0 not in range 1 to 10000", {}},
  };
  // Full devices (root only): failed work, exit 1, and no other output of the command.
  const Case full_cases[] = {
      {"calibrate pts.csv --out full", 1, "lfsim calibrate: full: cannot write: No space left on device", {}},
      {"detect --draw drawn " LFSIM_TEST_DATA_DIR "/sample.png " LFSIM_TEST_DATA_DIR "/sample.png", 1,
       "drawn/sample.detect.png: cannot write: No space left on device", {"drawn/sample-2.detect.png"}},
      {"sim --duration 0.1 --out full", 1, "lfsim sim: full: cannot write: No space left on device", {}},
      {"run --duration 0.2 --video --out rundir", 1, "rundir/metrics.json: cannot write: No space left on device",
       {"rundir/frames.csv", "rundir/trajectory.png", "rundir/errors.png", "rundir/video.avi", "rundir/video.part.avi"}},
      {"calibrate-sim --points 4 --out full --plot plot.png", 1, "full: cannot write: No space left on device",
       {"plot.png"}},
  };
  std::vector<Case> all(std::begin(cases), std::end(cases));
  if (has_devices_) all.insert(all.end(), std::begin(full_cases), std::end(full_cases));
  for (const Case& c : all) {
    SCOPED_TRACE(c.args);
    const lfsim::test::CliResult r = run(dir_, c.args);
    EXPECT_EQ(r.code, c.code);
    EXPECT_NE(r.err.find(c.fragment), std::string::npos) << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r.err;
    for (const char* p : c.not_left) EXPECT_FALSE(fs::exists(dir_ / p)) << p;
  }
  for (const auto& e : fs::recursive_directory_iterator(dir_)) {
    const std::string name = e.path().filename().string();
    EXPECT_FALSE(name.ends_with(".tmp") || name.ends_with(".part") || name.rfind(".", 0) == 0)
        << "temporary left: " << e.path();
  }
  if (has_devices_) {
    struct stat st;
    EXPECT_TRUE(::lstat((dir_ / "full").c_str(), &st) == 0 && S_ISCHR(st.st_mode));
    EXPECT_TRUE(::lstat((dir_ / "drawn/sample.detect.png").c_str(), &st) == 0 && S_ISCHR(st.st_mode));
    EXPECT_TRUE(::lstat((dir_ / "rundir/metrics.json").c_str(), &st) == 0 && S_ISCHR(st.st_mode));
  }
}

// Outputs that are not regular files: a device and a FIFO are written in place and stay
// what they were, a symbolic link stays a link and its target gets the bytes, and "-"
// is standard output where offered. Each gets the bytes a regular file would.
TEST_F(BadInput, EveryFileCalibrateWritesLoads) {
  ASSERT_EQ(run(dir_, "calibrate huge-m.csv --objective image --out c.json").code, 0);
  const lfsim::test::CliResult r = run(dir_, "measure --calibration c.json 300 300");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(BadInput, SpecialOutputsGetTheBytesAndKeepTheirKind) {
  const std::string sim = "sim --duration 0.2 --out ";
  ASSERT_EQ(run(dir_, sim + "plain.csv").code, 0);
  const std::string plain = lfsim::test::read_text(dir_ / "plain.csv");
  ASSERT_FALSE(plain.empty());

  fs::create_directories(dir_ / "sub");
  fs::create_symlink("sub/target.csv", dir_ / "link");
  lfsim::test::write_text(dir_ / "sub/target.csv", "old\n");
  EXPECT_EQ(run(dir_, sim + "link").code, 0);
  EXPECT_TRUE(fs::is_symlink(dir_ / "link"));
  EXPECT_EQ(lfsim::test::read_text(dir_ / "sub/target.csv"), plain);

  fs::create_symlink("sub/new.csv", dir_ / "dangling");
  EXPECT_EQ(run(dir_, sim + "dangling").code, 0);
  EXPECT_TRUE(fs::is_symlink(dir_ / "dangling"));
  EXPECT_EQ(lfsim::test::read_text(dir_ / "sub/new.csv"), plain);

  ASSERT_EQ(::mkfifo((dir_ / "fifo").c_str(), 0600), 0);
  // Held open for reading and writing, the FIFO has a reader and the CLI's open does not
  // block; the trajectory fits in the pipe's buffer (64 KiB on Linux).
  const int fd = ::open((dir_ / "fifo").c_str(), O_RDWR | O_NONBLOCK);
  ASSERT_GE(fd, 0);
  EXPECT_EQ(run(dir_, sim + "fifo").code, 0);
  std::string piped(plain.size() + 1, '\0');
  const ssize_t n = ::read(fd, piped.data(), piped.size());
  ::close(fd);
  piped.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  EXPECT_EQ(piped, plain);
  struct stat st;
  EXPECT_TRUE(::lstat((dir_ / "fifo").c_str(), &st) == 0 && S_ISFIFO(st.st_mode));

  EXPECT_EQ(run(dir_, sim + "- >stdout.csv").code, 0);
  EXPECT_EQ(lfsim::test::read_text(dir_ / "stdout.csv"), plain);

  ASSERT_EQ(run(dir_, "calibrate pts.csv --out c.json").code, 0);
  EXPECT_EQ(run(dir_, "calibrate pts.csv --out - >c-stdout.json").code, 0);
  EXPECT_EQ(lfsim::test::read_text(dir_ / "c-stdout.json"), lfsim::test::read_text(dir_ / "c.json"));

  if (has_devices_) {
    ASSERT_EQ(::mknod((dir_ / "null").c_str(), S_IFCHR | 0600, makedev(1, 3)), 0);
    EXPECT_EQ(run(dir_, sim + "null").code, 0);
    EXPECT_TRUE(::lstat((dir_ / "null").c_str(), &st) == 0 && S_ISCHR(st.st_mode));
  }
  for (const auto& e : fs::recursive_directory_iterator(dir_))
    EXPECT_NE(e.path().filename().string().rfind(".", 0), 0u) << "temporary left: " << e.path();
}

// `lfsim dataset` stopped by SIGTERM part-way: it dies of the signal (the shell's 143),
// leaves no temporary (*.tmp, *.part), and the same command again completes the dataset to
// the bytes of a run that was never stopped.
TEST_F(BadInput, DatasetStoppedBySigtermLeavesNoTemporariesAndResumes) {
  struct Layout {
    const char* args;
    const char* first_done;  // exists once the run is part-way through
  } layouts[] = {{"--format folder", "stopped/labels/000000010.json"},
                 {"--format webdataset --shard-samples 8", "stopped/shard-000001.tar"}};
  for (const Layout& l : layouts) {
    SCOPED_TRACE(l.args);
    fs::remove_all(dir_ / "whole");
    fs::remove_all(dir_ / "stopped");
    const std::string common = std::string("dataset --count 80 --jobs 1 --quiet ") + l.args + " --out ";
    ASSERT_EQ(run(dir_, common + "whole").code, 0);

    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::chdir(dir_.c_str());
      const std::string line = "exec " + lfsim::test::quote(LFSIM_CLI) + " " + common + "stopped";
      ::execl("/bin/sh", "sh", "-c", line.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    for (int i = 0; i < 5000 && !fs::exists(dir_ / l.first_done); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ::kill(child, SIGTERM);
    int status = 0;
    ::waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before the signal; raise --count";
    EXPECT_EQ(WTERMSIG(status), SIGTERM);
    for (const auto& e : fs::recursive_directory_iterator(dir_ / "stopped")) {
      const std::string name = e.path().filename().string();
      EXPECT_FALSE(name.ends_with(".tmp") || name.ends_with(".part")) << "temporary left: " << e.path();
    }

    ASSERT_EQ(run(dir_, common + "stopped").code, 0);
    EXPECT_EQ(lfsim::test::tree(dir_ / "stopped"), lfsim::test::tree(dir_ / "whole"));
  }
}

// Dataset identity: a dataset made from one scene may not be resumed or sharded from
// another; comments do not count; a hand-mixed directory is not sound.
class DatasetIdentity : public testing::Test {
 protected:
  void SetUp() override {
    fs::copy_file(fs::path(LFSIM_SCENES_DIR) / "default.yaml", dir_ / "s.yaml");
    ASSERT_EQ(run(dir_, "dataset s.yaml --count 2 --shard 0/2 --quiet --out ds").code, 0);
  }
  // Rewrites `hfov_deg: 60` in s.yaml as `replacement`.
  void edit_fov(const std::string& replacement) {
    std::ifstream in(dir_ / "s.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = text.find("hfov_deg: 60\n");
    ASSERT_NE(at, std::string::npos) << "scenes/default.yaml no longer sets camera.hfov_deg: 60";
    text.replace(at, std::string("hfov_deg: 60").size(), replacement);
    std::ofstream(dir_ / "s.yaml") << text;
  }
  lfsim::test::ScratchDir scratch_{"lfsim-dataset-identity"};
  const fs::path& dir_ = scratch_.path();
};

TEST_F(DatasetIdentity, ShardWithOtherIntrinsicsIsRefused) {
  const auto r = run(dir_, "dataset s.yaml --count 2 --shard 1/2 --quiet --out ds --set camera.hfov_deg=70");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("lfsim dataset: ds/dataset.json: directory holds dataset identity "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(", this run makes identity "), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "ds/labels/000000001.json"));
}

TEST_F(DatasetIdentity, ResumeAfterEditingTheSceneIsRefused) {
  edit_fov("hfov_deg: 70");
  const auto r = run(dir_, "dataset s.yaml --count 2 --quiet --out ds");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("directory holds dataset identity"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "ds/labels/000000001.json"));
}

TEST_F(DatasetIdentity, CommentAndSpellingEditsAreTheSameScene) {
  edit_fov("hfov_deg:   60.0   # the same value, spelt otherwise");
  const auto r = run(dir_, "dataset s.yaml --count 2 --shard 1/2 --quiet --out ds");
  EXPECT_EQ(r.code, 0) << r.err;
  const auto check = run(dir_, "dataset-check ds >check.txt");
  EXPECT_EQ(check.code, 0);
}

TEST_F(DatasetIdentity, HandMixedDatasetIsNotSound) {
  ASSERT_EQ(run(dir_, "dataset s.yaml --count 2 --shard 1/2 --quiet --out other --set camera.hfov_deg=70").code, 0);
  for (const char* f : {"images/000000001.png", "labels/000000001.json"})
    fs::copy_file(dir_ / "other" / f, dir_ / "ds" / f);
  const auto r = run(dir_, "dataset-check ds >check.txt");
  EXPECT_EQ(r.code, 1);
  std::ifstream in(dir_ / "check.txt");
  const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(out.find("ds/labels/000000001.json: dataset_identity "), std::string::npos) << out;
  EXPECT_NE(out.find("(a mixed dataset)"), std::string::npos) << out;
}

TEST_F(DatasetIdentity, ADirectoryInPlaceOfAnImageIsNamed) {
  // Shard 0/2 of 2 wrote sample 0; a directory where its image was is a problem of that
  // file, reported by name and reason (it used to read as "std::bad_alloc").
  fs::remove(dir_ / "ds/images/000000000.png");
  fs::create_directories(dir_ / "ds/images/000000000.png");
  const auto r = run(dir_, "dataset-check ds >check.txt 2>&1");
  EXPECT_EQ(r.code, 1);
  std::ifstream in(dir_ / "check.txt");
  const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(out.find("ds/images/000000000.png: cannot read: Is a directory"), std::string::npos) << out;
  EXPECT_EQ(out.find("bad_alloc"), std::string::npos) << out;
}

}  // namespace
