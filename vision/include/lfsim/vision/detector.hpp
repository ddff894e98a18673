// Finding the red/green identifier's centre in an image.
//
// Conventions (docs/vision-detection.md; control/core/include/lfsim/core/frames.hpp for the rest):
//  - Input: 8-bit, 3-channel BGR image (OpenCV order).
//  - Image coordinates: u = column (right), v = row (down); (0, 0) is the centre of the
//    top-left pixel, so a pixel covers [u - 0.5, u + 0.5] x [v - 0.5, v + 0.5].
//  - The identifier as the camera sees it is a 2x2 checker: top row green | red, bottom
//    row red | green. Its centre is the point where the four blocks meet.
//  - P_mark (paper, Section II), with i the column and j the row: red at (i, j), green at
//    (i + k, j), red at (i + k, j - k), green at (i, j - k); the mark is (i + k/2, j - k/2).
//
// Modes:
//  - paper:   Algorithm 1 exactly (coarse grid with k_i = 10, ROIs of at most 47 x 47,
//             fine grid with k_i = 5, the ROI with most fine marks wins, centre = mean of
//             its fine marks), with the paper's colour test (colour.hpp).
//  - refined: grey-world white balance and a relative chroma test; a multi-scale P_mark
//             search (offsets down to 4 px); candidates merged; each candidate's centre
//             refined to the checker's saddle point with sub-pixel accuracy; each checker
//             verified (two edge directions crossing at the saddle; four alternating
//             sectors on a ring, opposite sectors alike in chroma and brightness, leaning
//             the same way in the stored pixels, red sectors where the layout puts them)
//             before it may win. Where none verifies, a retry on the pixels as stored tells
//             the inks apart by r - g alone and tests the ring about the midpoint of its
//             two diagonals (a camera's balance at its limit moves both inks one way).
//
// Fiducial tags (fiducial.hpp, docs/fiducials.md): make_detector("apriltag" | "aruco")
// finds the one tag of DetectorConfig::tag's family and id; its centre is the black
// square's centre (where its diagonals cross, the point the renderer puts at the
// identifier's centre), and Detection::corners holds its four outer corners in the
// library's corner order.
#pragma once

#include "lfsim/vision/colour.hpp"
#include "lfsim/vision/fiducial.hpp"

#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace lfsim::vision {

enum class DetectMode { paper, refined };

// The fiducial detectors' settings; the libraries' other parameters keep their defaults.
struct TagDetectorConfig {
  std::string family;        // the family searched; "" = default_tag_family() of the detector's kind
  int id = 0;                // 1; the one id reported: other tags of the family are ignored
  double quad_decimate = 2;  // 1; apriltag: quads are found on the image decimated by this
                             // (libapriltag's default 2; 1 = full resolution, slower, finds smaller tags)
  int nthreads = 1;          // 1; apriltag: worker threads (libapriltag's default 1)
  bool aruco_subpixel = true;  // aruco: cornerRefinementMethod CORNER_REFINE_SUBPIX (OpenCV's
                               // default, none, leaves the corners on whole pixels: 0.8 px off
                               // on a 65 px marker, docs/fiducials.md)
};

struct DetectorConfig {
  DetectMode mode = DetectMode::refined;

  // --- Algorithm 1 (both modes use the colour factor; `paper` uses all of these) ---
  int coarse_interval_px = 6;  // px; grid step k_s of the coarse stage. Not given by the
                               // paper; must not exceed the pass region of the k_i = 10
                               // test: 10 x 10 px for axis-aligned blocks >= 10 px, a band
                               // of 10 (cos r - sin r) px under a roll r, so 6 keeps rolls
                               // up to 20 deg (typ. 6)
  int coarse_offset_px = 10;   // px; k_i of the coarse stage (paper: 10)
  int fine_interval_px = 1;    // px; grid step of the fine stage ("minor k_s"), typ. 1
  int fine_offset_px = 5;      // px; k_i of the fine stage (paper: 5)
  int roi_size_px = 47;        // px; side of the fine-stage ROI, clipped at the border (paper: 47)
  double colour_factor = 1.15;  // 1; the paper's factor on G_T (paper: 1.15)

  // --- refined mode ---
  int refined_interval_px = 6;  // px; sparse coarse grid, searched first (blocks >= ~6 px)
  int refined_dense_interval_px = 3;  // px; dense grid searched only when the sparse one finds
                                      // no verified checker; <= 3 so that 4-px blocks are hit
                                      // (0 disables the dense pass)
  int refined_dense_max_offset_px = 9;  // px; largest probe offset used on the dense grid
  std::vector<int> refined_offsets_px{4, 6, 9, 13, 18};  // px; P_mark offsets k tried at
                                                        // each grid point (multi-scale)
  std::vector<double> refined_probe_angles_deg{0, -30, 30};  // deg; rotations of the P_mark
                                  // probe square (each covers about +-15 deg of identifier roll)
  WhiteBalanceConfig white_balance{};  // grey-world estimate (colour.hpp)
  bool refined_unbalanced_retry = true;  // when no checker verifies on the grey-world balanced
                                         // pixels, search again on the pixels as the camera
                                         // balanced them (photographs are often not grey on
                                         // average; docs/vision-detection.md)
  ChromaConfig chroma{};               // refined colour test (colour.hpp)
  ChromaConfig retry_chroma{.margin = 0.10, .red_blue_weight = 0.0};
      // colour test of the retry on the camera's pixels: r' - g' alone, with a smaller margin
      // (a camera's white balance at its limit turns a printed red salmon or magenta and a
      // green white or cyan; what survives is which diagonal is redder). Its ring test is
      // relative too: the ring's chroma is taken about the midpoint of its two diagonals.
  bool refined_retry_dense_always = false;  // the retry's dense grid also where grey world
                                             // moved no gain by more than 25 % (off: sparse
                                             // grid only there, blocks >= ~6 px)
  double merge_radius_px = 6;   // px; coarse marks closer than this to a candidate join it (typ. 6)
  int max_candidates = 24;      // 1; candidates refined and verified per frame, most marks first
  int saddle_max_iter = 12;     // 1; iterations of the saddle refinement (typ. converges in 3-6)
  int smooth_min_offset_px = 6;  // px; chroma is smoothed (sigma 1 px) before the saddle fit
                                 // only for candidates whose largest passing offset is >= this
                                 // (typ. 6: blocks of about 4 px and less stay unsmoothed)
  double saddle_eps_px = 0.005;  // px; stop when the centre moves less than this
  double min_ring_contrast = 0.10;  // 1; min |red-minus-green chroma| averaged per sector on
                                    // the verification ring (chroma in [-1, 1]; typ. 0.1)
  double ring_min_signal_sigmas = 2.8;  // 1; each ring sector's mean |r' - g'| (balanced
                                        // levels) must be at least this many times the image's
                                        // r' - g' noise sigma (robust estimate): a relative
                                        // chroma test amplifies noise where the image is dark.
                                        // Measured: dark-noise rings <= 2.0, identifiers at
                                        // 1/20 of nominal light >= 4.0 (typ. 2.8)
  double ring_weak_ink_floor = 0.5;     // 1; where a sector misses that floor, the ring still
  double ring_strong_ink_factor = 2.0;  // passes when every sector reaches weak_ink_floor times
                                        // it and the other ink's two sectors average
                                        // strong_ink_factor times it: one ink weak beside a
                                        // strong one (a dark green in weak light), which noise
                                        // does not give (weak_ink_floor 1: every sector at the
                                        // floor, as before; in (0, 1], strong factor >= 1)
  double min_edge_direction_ratio = 0.15;  // 1; smaller over larger eigenvalue of the chroma
                                           // gradient tensor in the saddle window: two block
                                           // edges cross at the centre, where parallel stripes
                                           // have one direction only (0.15 = edges of equal
                                           // weight crossing at 43 deg or more; photo corpus:
                                           // no identifier lost up to 0.35)
  double min_opposite_luma_ratio = 0.4;   // 1; darker over brighter mean luma of two opposite
                                          // ring sectors (the same ink): a dark frame or a
                                          // shadow in a block's place is far darker than it
  bool ring_stored_sign = true;  // every ring sector leans to red or green in the stored
                                 // pixels as it does after grey world (docs/vision-detection.md)
  double max_saddle_shift_px = 2;  // px; reject a candidate whose refined centre moved farther
                                   // than this plus saddle_shift_per_offset k from the coarse
                                   // estimate (typ. 2)

  // --- refined mode: sizes that scale with the candidate's block ---
  // k below is the largest P_mark offset that passed at a candidate: a block of the checker
  // is at least about that wide, so windows and rings are sized from it.

  // Half-width h of the saddle fit's window, as a fraction of k (1; typ. 0.35), rounded
  // and then clamped to [saddle_window_min_px, saddle_window_max_px]. At 0.35 k the window
  // stays clear of the blocks' outer edges, and its Gaussian weight (sigma h / 1.5 + 0.5) is
  // down to 0.4-0.55 at the window's edge. Wider than k/4 because JPEG's 8 x 8 blocks make
  // the gradients of a few pixels around the centre unreliable.
  double saddle_window_per_offset = 0.35;

  // Smallest half-width of the saddle window (px; typ. 2): below 2 px, the 5 x 5 samples
  // cannot hold both edge directions of a checker blurred by demosaicing.
  int saddle_window_min_px = 2;

  // Largest half-width of the saddle window (px; typ. 7): beyond it a near identifier costs
  // more per iteration without a more precise centre.
  int saddle_window_max_px = 7;

  // Retries of the saddle fit, each with a window 1 px wider, when it fails (too little
  // chroma contrast across one edge) or its ring test fails (1; typ. 1).
  int saddle_window_retries = 1;

  // Radius of the verification ring around the refined centre, as a fraction of k (1;
  // typ. 0.45): inside the four blocks, clear of the centre's blur, clamped to
  // [ring_radius_min_px, ring_radius_max_px].
  double ring_radius_per_offset = 0.45;

  // Smallest ring radius (px; typ. 1.8): a ring of 40 samples closer to the centre samples
  // the demosaiced edges rather than the blocks.
  double ring_radius_min_px = 1.8;

  // Largest ring radius (px; typ. 9): far enough inside the blocks of a near identifier
  // without reaching into the board around it.
  double ring_radius_max_px = 9.0;

  // How much farther the refined centre may move per unit of k (1; typ. 0.25, i.e. k/4):
  // a coarse mark lies within about half a block of the crossing.
  double saddle_shift_per_offset = 0.25;

  // Half-side of the reported ROI around a verified checker, in units of k (1; typ. 2):
  // the 2x2 checker spans about 2 k each side of its centre.
  int roi_half_per_offset = 2;

  // --- fiducial detectors ("apriltag", "aruco") ---
  TagDetectorConfig tag{};
};

struct Detection {
  bool found = false;
  double u = 0, v = 0;  // px; centre (see conventions above)
  int marks = 0;        // paper: fine marks in the winning ROI; refined: coarse marks of the winner
  cv::Rect roi;         // px; paper: winning ROI; refined: window around the verified checker
  double block_px = 0;  // px; estimated block side (refined: from the ring test; paper: 0)
  double score = 0;     // refined: mean |chroma| on the verification ring; paper: marks
  int candidates = 0;   // candidates examined (ROIs in paper mode); tags: tags of any id decoded
  // Fiducial detectors only: the tag's id and its black square's outer corners (px, the
  // library's corner order, fiducial.hpp). The colour detectors leave them unset.
  int id = -1;
  std::optional<TagCorners> corners;
};

// The interface a user plugs their own detector into.
class IdentifierDetector {
 public:
  virtual ~IdentifierDetector() = default;
  virtual Detection detect(const cv::Mat& bgr8) = 0;
  virtual std::string name() const = 0;
};

// Throws std::invalid_argument for an image that is not 8-bit 3-channel, or a bad config.
Detection detect_identifier(const cv::Mat& bgr8, const DetectorConfig& cfg = {});

// What a user would otherwise write with OpenCV: HSV inRange for red and green, external
// contours, and the centre of the closest red/green contour pair (midpoint of their centroids).
Detection detect_opencv_baseline(const cv::Mat& bgr8);

// "paper" | "refined" | "opencv_baseline" | "apriltag" | "aruco". Throws std::invalid_argument on
// an unknown name, listing the allowed ones, or a bad cfg.tag (family unknown to the kind, id
// outside the family, quad_decimate < 1, nthreads < 1). For "paper"/"refined", cfg.mode is
// overridden by the name.
std::unique_ptr<IdentifierDetector> make_detector(const std::string& name,
                                                  const DetectorConfig& cfg = {});

// The names make_detector() accepts, in that order.
const std::vector<std::string>& detector_names();

// --- building blocks, exposed for tests and for users composing their own detector ---

// The paper's P_mark at grid point (i, j) = (column, row) with offset k, using the paper's
// colour test. False when any of the four points falls outside the image.
bool p_mark(const cv::Mat& bgr8, int i, int j, int k, double factor = 1.15);

// Sub-pixel saddle point of the checker near (u0, v0): the point q minimising
// sum_p w(p) (grad D(p) . (p - q))^2 over a (2 half_window + 1)^2 window, where D is the
// white-balanced red-minus-green chroma, iterated with the window re-centred (the
// gradient-orthogonality corner model of Foerstner / cv::cornerSubPix, on chroma). Luma's
// equations join, weighted by the two channels' residuals, where luma is the same checker
// and fits better than chroma (JPEG's 4:2:0 chroma; docs/vision-detection.md).
// Returns false when the system is singular or the point leaves the image.
bool refine_saddle(const cv::Mat& bgr8, const ChromaClassifier& chroma, double u0, double v0,
                   int half_window, int max_iter, double eps_px, double& u, double& v);

}  // namespace lfsim::vision
