#pragma once
// Background subtraction and silhouette cleanup: the first stage of the paper's RTS^3
// sensor (Luck et al. 2002, Section 2).
//
// Per camera and per pixel the model holds the mean colour of K empty-scene frames and a
// per-pixel threshold derived from their spread, so that noisy cameras and noisy image
// regions each get their own threshold (the paper's per-pixel standard deviation). The
// spread is the full 3x3 colour covariance rather than three per-channel variances: a
// swaying tree or a flickering screen mixes two colours (sky and leaf), which moves the
// pixel along one line in RGB space. The covariance follows that line, so a person in
// front of the tree, whose colour lies off the line, still stands out; per-channel sigmas
// would have to cover the whole box around the line. (On Wallflower WavingTrees,
// per-channel thresholds reached at best F1 0.87 over a grid of sigma factors and
// floors; the covariance model reaches 0.96 with its defaults; tests/test_wallflower.cpp.)
// A pixel that is darker than the background but keeps its chromaticity is a shadow and
// counts as background (the paper's "hue differencing"). Background pixels are blended
// slowly into the mean (adaptive update), so slow lighting drift does not eat silhouettes.
//
// Every per-frame operation is integer / fixed-point arithmetic, specified exactly below,
// so that the CPU twin here and the GPU compute shader (shaders/background.comp) produce
// bit-identical masks and models. Learning (mean and covariance over K frames) happens
// once, on the CPU, for both.
//
// Learning: mu = mean, C = sample covariance (levels^2) of the K frames, r = min_threshold
// / sigma_factor, and Q = (C + r^2 I)^-1 / sigma_factor^2, so that a pixel is "different"
// when its Mahalanobis distance exceeds sigma_factor, and never closer than min_threshold
// levels to the mean (the floor: a flat wall with a sigma of 0.5 would otherwise fire on
// noise the K frames did not show). Q = L L^T (Cholesky, L lower triangular) is stored.
//
// Fixed-point model (per pixel, channels c = B, G, R):
//   M_c   mean, 8.8 fixed point, uint16 in [0, 65280]                  (means(): CV_16UC3)
//   N     noise, round(16 sigma), sigma = sqrt of the smallest eigenvalue of the K frames'
//         sample covariance (before the floor), clamped to 100 levels     (noise(): CV_16U)
//   L_ij  whitening, Q15 fixed point, int16, round(L_ij * 32768) clamped to +-32767, in
//         the order L00 L10 L20 L11 L21 L22                          (whitening(): CV_16SC(6))
// Per frame, with I_c the pixel's 8-bit value and d_c = 256 I_c - M_c:
//   1. q_c = (d_c + 32) >> 6 (quarter levels, arithmetic shift), the whitened difference
//      E_0 = L00 q_0 + L10 q_1 + L20 q_2,  E_1 = L11 q_1 + L21 q_2,  E_2 = L22 q_2
//      (E = 2^17 L^T d, so |E|^2 / 2^34 is the squared Mahalanobis distance over
//      sigma_factor^2; every product fits in 26 bits),
//      candidate = any_i |E_i| > 2^17  or  sum_i (|E_i| >> 3)^2 > 2^28
//      (the first test decides the pixels whose squares would overflow 32 bits).
//   2. shadow     = candidate && detect_shadows && S_I < S_M
//                   && 1024 S_I >= lo S_M && 1024 S_I <= hi S_M
//                   && all_c 1024 |I_c S_M - m_c S_I| <= chroma S_I S_M + k N S_M
//      where m_c = (M_c + 128) >> 8, S_I = sum_c I_c, S_M = sum_c m_c; lo, hi, chroma are
//      shadow_min_brightness, shadow_max_brightness, shadow_max_chroma in Q10
//      (round(x * 1024)), k is shadow_noise_sigmas in Q6 (round(x * 64)) and N the
//      pixel's noise. The chroma test compares normalised chromaticities,
//      |I_c / S_I - m_c / S_M| <= chroma + shadow_noise_sigmas sigma / S_I, cross-
//      multiplied so no division is needed.
//   3. foreground = candidate && !shadow              (mask 255, else 0)
//   4. on an update frame (every update_interval-th frame, the first after learning
//      included), if !candidate: M_c += sign(d_c) * ((|d_c| a + 2048) >> 12), with
//      a = round(min(1, learning_rate * update_interval) * 4096)
//      (shadow and foreground pixels leave the model alone, so a person standing still
//      or their shadow is not learnt into the background; the covariance stays as learnt).
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace hulltrack {

struct BackgroundOptions {
  // A pixel is "different" when its Mahalanobis distance to the learnt colour
  // distribution exceeds sigma_factor, and it is never "different" within min_threshold
  // 8-bit levels of the mean (see the header comment for how the two combine).
  double sigma_factor = 4.0;
  double min_threshold = 12.0;

  // Shadow test (see the header comment). A shadow dims a surface by a factor of about
  // 0.4-0.95 while its chromaticity (r, g, b) / (r + g + b) stays put.
  bool detect_shadows = true;
  double shadow_min_brightness = 0.45;  // S_I / S_M >= this
  double shadow_max_brightness = 0.95;  // S_I / S_M <= this (a slight dimming is noise)
  double shadow_max_chroma = 0.03;  // |I_c / S_I - m_c / S_M| <= this + k sigma / S_I
  // Sensor noise of sigma levels per channel moves a pixel's chromaticity I_c / S_I by
  // about 0.8 sigma / S_I: the darker the shadowed surface, the noisier its hue, and a
  // fixed chroma bound turns shadow on a dark floor into specks and blobs of foreground
  // (which fill in and put floor voxels under the feet). The bound therefore grows by
  // k = this many of the pixel's own learnt sigmas over S_I: a clean camera (utrecht4's
  // compressed footage, sigma 0.4) keeps about the plain bound, a noisy one (sigma 4)
  // gets room for its noise. In [0, 8].
  double shadow_noise_sigmas = 2.0;

  // Fraction of the difference by which a background pixel's mean moves towards the
  // current frame each frame (0 freezes the model). 0.01 follows drift over seconds.
  double learning_rate = 0.01;
  // The model is updated on every update_interval-th frame only, by learning_rate *
  // update_interval (at most 1), so it follows drift as fast as one updated every frame.
  // The frames between are only classified: the GPU stage then writes no model back,
  // which on lavapipe saves about a third of the dispatch (bench_floor's
  // background_4px_classify_only), and the sensor classifies only the pixels near the
  // last silhouettes there (SensorOptions::follow_margin), so that the update frames,
  // over the whole region, were most of its work at 4: on lavapipe, `hulltrack bench
  // --voxels two-inch --image-scale 2 --no-full-resolution --no-cpu --passes 8
  // --update-interval 4` against 8, three alternated pairs, took 1.31-1.71 CPU ms a frame
  // against 1.22-1.49 (959-1396 fps against 1047-1399), and 8 moved the realistic runs
  // within the tracker's own noise (README, End to end). 1 updates every frame.
  int update_interval = 8;
  // Whether the `frame`-th frame classified since learning (from 0) updates the model.
  bool updatesOn(std::size_t frame) const {
    return update_interval > 0 && frame % std::size_t(update_interval) == 0;
  }

  // Fewer empty-scene frames than this give no usable standard deviation.
  int min_learning_frames = 2;

  bool isValid(std::string* why) const;
};

struct CleanupOptions {
  // Foreground regions (8-connected) with fewer pixels than this are removed: specks of
  // noise outside the silhouette. 0 keeps every region.
  int min_blob_area = 30;
  // Background regions (4-connected) that do not touch the image border and have fewer
  // pixels than this are filled: holes inside the silhouette. 0 fills none. The default
  // suits 640x480 images; a hole the size of a gap between arm and torso is larger.
  int max_hole_area = 100;

  bool isValid(std::string* why) const;
};

// The CPU twin of the GPU background stage; one model per camera.
class BackgroundModel {
 public:
  // Throws hulltrack::Error when `options` is not valid.
  explicit BackgroundModel(const BackgroundOptions& options = {});

  // Learns mean and covariance from empty-scene frames (8-bit BGR, all the same size).
  // Replaces any previous model. Throws hulltrack::Error for too few frames, an empty
  // frame, a frame that is not CV_8UC3 or a frame whose size differs from the first.
  void learn(const std::vector<cv::Mat>& empty_frames);

  // Classifies `bgr` (CV_8UC3, the learnt size) into `mask` (CV_8U, 255 = foreground,
  // 0 = background) and, on the update frames (BackgroundOptions::updatesOn, counted from
  // learn()), applies the adaptive update. With a `region` (CV_8U, the learnt size) only
  // its non-zero pixels are classified and updated; the others are 0 in the mask and
  // keep their model (the sensor skips pixels no voxel can see). Throws hulltrack::Error
  // before learn() or for a frame or region of the wrong size or type.
  void classify(const cv::Mat& bgr, cv::Mat& mask, const cv::Mat& region = cv::Mat());
  // The same with the update chosen by the caller, who keeps the cadence (the sensor
  // keeps one for all its cameras); the model's own count is left alone.
  void classify(const cv::Mat& bgr, cv::Mat& mask, const cv::Mat& region, bool update);

  bool learned() const { return !means_.empty(); }
  cv::Size size() const { return means_.size(); }
  const BackgroundOptions& options() const { return options_; }
  // The fixed-point model (see the header comment): CV_16UC3 8.8 means and CV_16SC(6)
  // Q15 whitening matrices, CV_16U noise. The GPU stage uploads exactly these.
  const cv::Mat& means() const { return means_; }
  const cv::Mat& whitening() const { return whitening_; }
  // CV_16U, round(16 sigma) per pixel (header comment).
  const cv::Mat& noise() const { return noise_; }

 private:
  BackgroundOptions options_;
  std::size_t frames_since_learn_ = 0;  // classify() calls that kept the cadence
  cv::Mat means_;
  cv::Mat whitening_;
  cv::Mat noise_;
};

// The options in the Q10 / Q12 integers the per-pixel maths uses (header comment);
// shared by the CPU twin and the GPU stage so they quantise identically.
struct BackgroundFixedPoint {
  uint32_t detect_shadows;     // 0 or 1
  uint32_t shadow_lo_q10;      // round(shadow_min_brightness * 1024)
  uint32_t shadow_hi_q10;      // round(shadow_max_brightness * 1024)
  uint32_t shadow_chroma_q10;  // round(shadow_max_chroma * 1024)
  uint32_t shadow_noise_q6;    // round(shadow_noise_sigmas * 64)
  uint32_t rate_q12;           // round(min(1, learning_rate * update_interval) * 4096)
  // A pixel with q . q <= certain_q2 (step 1's quarter levels) is never a candidate,
  // whatever its whitening, so a twin may skip the whitening there (the GPU stage does):
  // the floor makes Q <= I / min_threshold^2, so every stored L (Q15, rounded) has a norm
  // of at most 32768 / min_threshold + 1.25, and |E| <= 2^17 rules out both tests. 0
  // (no shortcut but q = 0) when min_threshold <= 1.0001, where entries of L may clamp.
  uint32_t certain_q2;
};
BackgroundFixedPoint toFixedPoint(const BackgroundOptions& options);

// Fills holes smaller than max_hole_area inside the silhouette and removes foreground
// specks smaller than min_blob_area, by connected regions rather than morphological
// opening/closing, which would round off fingers and shift the outline (the paper's
// contour routine). `mask` is CV_8U, 0 or 255, modified in place. Specks are removed
// first, so a speck inside a small hole does not keep the hole open. With a `region`
// (CV_8U, the mask's size) holes are filled only at its non-zero pixels, so a mask that
// is 0 outside the region stays so. `bounds`, when not empty, is a rectangle of the mask
// that holds every foreground pixel (the sensor's classified pixels), so that only it is
// searched for the foreground. Throws hulltrack::Error for invalid options, a mask that
// is not CV_8U, a region of another size or type, or bounds outside the mask.
void cleanupSilhouette(cv::Mat& mask, const CleanupOptions& options = {},
                       const cv::Mat& region = cv::Mat(), cv::Rect bounds = cv::Rect());

}  // namespace hulltrack
