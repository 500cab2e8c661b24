// The CPU twin of the background stage: per-pixel thresholds from the learnt spread,
// the covariance along a colour line, shadows, the adaptive update, and bad input.
#include <opencv2/imgproc.hpp>

#include "hulltrack/background.hpp"
#include "hulltrack/error.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

// K frames of a grey (100) scene whose left half has Gaussian noise of sigma 2 and whose
// right half has sigma 15, per channel, independently.
std::vector<cv::Mat> noisyScene(int k, cv::RNG& rng, cv::Size size = {64, 32}) {
  std::vector<cv::Mat> frames;
  for (int i = 0; i < k; ++i) {
    cv::Mat f(size, CV_8UC3);
    cv::Mat noise(size, CV_32FC3);
    rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(1));
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        const float s = x < size.width / 2 ? 2.0f : 15.0f;
        const cv::Vec3f n = noise.at<cv::Vec3f>(y, x);
        for (int c = 0; c < 3; ++c)
          f.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uint8_t>(100.0f + s * n[c]);
      }
    frames.push_back(f);
  }
  return frames;
}

TEST(Background, PerPixelThresholdFollowsTheLearntNoise) {
  cv::RNG rng(7);
  BackgroundModel model;
  model.learn(noisyScene(200, rng));
  // The same +20 offset in all channels (34.6 levels) in both halves: about 9.6 of the
  // quiet half's sigmas (sqrt(2^2 + 3^2) with the floor's 12 / 4 = 3 levels), only 2.3 of
  // the noisy half's (sqrt(15^2 + 3^2)), against the default sigma_factor of 4.
  cv::Mat frame(32, 64, CV_8UC3, cv::Scalar::all(100));
  frame(cv::Rect(4, 8, 16, 16)) = cv::Scalar::all(120);
  frame(cv::Rect(40, 8, 16, 16)) = cv::Scalar::all(120);
  cv::Mat mask;
  model.classify(frame, mask);
  EXPECT_EQ(cv::countNonZero(mask(cv::Rect(4, 8, 16, 16))), 256);
  EXPECT_EQ(cv::countNonZero(mask(cv::Rect(40, 8, 16, 16))), 0);
  EXPECT_EQ(cv::countNonZero(mask), 256);

  // Fresh noise from the learnt distribution is background almost everywhere (a 3-D
  // Gaussian exceeds 4 sigma with probability 0.0011).
  int false_positives = 0;
  for (const cv::Mat& f : noisyScene(10, rng)) {
    model.classify(f, mask);
    false_positives += cv::countNonZero(mask);
  }
  EXPECT_LT(false_positives, 10 * 64 * 32 / 500);
}

TEST(Background, FloorHoldsForNoiselessPixels) {
  // A constant scene has zero variance; the floor (min_threshold, 12 levels) decides.
  std::vector<cv::Mat> frames(5, cv::Mat(8, 8, CV_8UC3, cv::Scalar(90, 100, 110)));
  BackgroundOptions o;
  o.detect_shadows = false;
  o.learning_rate = 0;
  BackgroundModel model(o);
  model.learn(frames);
  cv::Mat mask;
  model.classify(cv::Mat(8, 8, CV_8UC3, cv::Scalar(90, 111, 110)), mask);
  EXPECT_EQ(cv::countNonZero(mask), 0);
  model.classify(cv::Mat(8, 8, CV_8UC3, cv::Scalar(90, 113, 110)), mask);
  EXPECT_EQ(cv::countNonZero(mask), 64);
  // Euclidean across channels: 8 levels in each of three channels is 13.9 levels away.
  model.classify(cv::Mat(8, 8, CV_8UC3, cv::Scalar(98, 108, 118)), mask);
  EXPECT_EQ(cv::countNonZero(mask), 64);
}

TEST(Background, CovarianceFollowsAColourLine) {
  // A pixel that flickers between two colours (leaf and sky): the learnt distribution is
  // stretched along the line between them. A colour on the line is background; a colour
  // just as far from the mean per channel, but off the line, is foreground.
  const cv::Vec3b leaf(40, 90, 50), sky(200, 170, 150);
  std::vector<cv::Mat> frames;
  cv::RNG rng(3);
  for (int i = 0; i < 100; ++i) {
    const double t = rng.uniform(0.0, 1.0);
    cv::Vec3b c;
    for (int ch = 0; ch < 3; ++ch)
      c[ch] = cv::saturate_cast<uint8_t>(leaf[ch] + t * (sky[ch] - leaf[ch]));
    frames.emplace_back(4, 4, CV_8UC3, cv::Scalar(c[0], c[1], c[2]));
  }
  BackgroundOptions o;
  o.detect_shadows = false;
  BackgroundModel model(o);
  model.learn(frames);
  cv::Mat mask;
  model.classify(cv::Mat(4, 4, CV_8UC3, cv::Scalar(60, 100, 60)), mask);  // near the leaf end
  EXPECT_EQ(cv::countNonZero(mask), 0);
  // Mean ~ (120, 130, 100); per-channel deviations of 60 / 30 / 50 but the wrong way round
  // for the line (blue up while green and red go down).
  model.classify(cv::Mat(4, 4, CV_8UC3, cv::Scalar(180, 100, 50)), mask);
  EXPECT_EQ(cv::countNonZero(mask), 16);
}

TEST(Background, ShadowsAreBackgroundButDarkObjectsAreNot) {
  std::vector<cv::Mat> frames(4, cv::Mat(8, 8, CV_8UC3, cv::Scalar(80, 120, 160)));
  BackgroundModel model;
  model.learn(frames);
  cv::Mat mask;
  // 70 % brightness, same chromaticity: shadow.
  model.classify(cv::Mat(8, 8, CV_8UC3, cv::Scalar(56, 84, 112)), mask);
  EXPECT_EQ(cv::countNonZero(mask), 0);
  // Same brightness drop, different chromaticity (a grey object): foreground.
  model.classify(cv::Mat(8, 8, CV_8UC3, cv::Scalar(84, 84, 84)), mask);
  EXPECT_EQ(cv::countNonZero(mask), 64);
  // Far too dark to be a shadow (20 %): foreground.
  model.classify(cv::Mat(8, 8, CV_8UC3, cv::Scalar(16, 24, 32)), mask);
  EXPECT_EQ(cv::countNonZero(mask), 64);
  // Brighter with the same chromaticity is not a shadow.
  model.classify(cv::Mat(8, 8, CV_8UC3, cv::Scalar(100, 150, 200)), mask);
  EXPECT_EQ(cv::countNonZero(mask), 64);

  BackgroundOptions no_shadows;
  no_shadows.detect_shadows = false;
  BackgroundModel plain(no_shadows);
  plain.learn(frames);
  plain.classify(cv::Mat(8, 8, CV_8UC3, cv::Scalar(56, 84, 112)), mask);
  EXPECT_EQ(cv::countNonZero(mask), 64);
}

// A shadow on a dark, noisy floor: its chromaticity is noisy (about 0.8 sigma / S_I), so
// the plain chroma bound breaks it into foreground specks; the bound widened by the
// pixel's own learnt noise keeps it background, and still finds a dark object of another
// hue. The noise is the covariance's smallest direction, so a pixel that sways along a
// colour line (a tree: sky and leaf) gains no room from its sway.
TEST(Background, ShadowTestAllowsForEachPixelsOwnNoise) {
  const cv::Size size(64, 64);
  const cv::Scalar floor(60, 110, 90);  // utrecht4's green floor, BGR
  cv::RNG rng(5);
  auto noisy = [&](const cv::Scalar& colour, double sigma) {
    cv::Mat f(size, CV_8UC3, colour), noise(size, CV_32FC3);
    rng.fill(noise, cv::RNG::NORMAL, 0, sigma);
    cv::Mat g;
    f.convertTo(g, CV_32FC3);
    g += noise;
    g.convertTo(f, CV_8UC3);
    return f;
  };
  std::vector<cv::Mat> empty;
  for (int i = 0; i < 30; ++i) empty.push_back(noisy(floor, 4));
  auto foreground = [&](const BackgroundOptions& options, const cv::Mat& frame) {
    BackgroundModel model(options);
    model.learn(empty);
    cv::Mat mask;
    model.classify(frame, mask);
    return cv::countNonZero(mask) / double(size.area());
  };
  BackgroundOptions plain;
  plain.shadow_noise_sigmas = 0;
  const cv::Mat shadow = noisy(0.6 * floor, 4);
  EXPECT_GT(foreground(plain, shadow), 0.15);
  EXPECT_LT(foreground({}, shadow), 0.02);
  const cv::Mat dark_object = noisy(cv::Scalar(40, 40, 70), 4);  // 60 % as bright, reddish
  EXPECT_GT(foreground({}, dark_object), 0.98);

  // Learnt noise: a little under the floor's 4 levels (the smallest of three sample
  // eigenvalues of 30 frames is biased low), nearly 0 for a pixel whose colour only sways
  // along one line in RGB.
  BackgroundModel model;
  model.learn(empty);
  EXPECT_GT(cv::mean(model.noise())[0] / 16, 2.5);
  EXPECT_LT(cv::mean(model.noise())[0] / 16, 4.0);
  std::vector<cv::Mat> sway;
  for (int i = 0; i < 30; ++i)
    sway.push_back(cv::Mat(size, CV_8UC3, cv::Scalar(60 + 3 * (i % 10), 110 + 3 * (i % 10), 90)));
  model.learn(sway);
  EXPECT_LT(cv::mean(model.noise())[0] / 16, 0.1);
}

TEST(Background, AdaptiveUpdateFollowsSlowDrift) {
  // The scene brightens by one level every frame for 40 frames; 40 levels is well past
  // the floor, so a frozen model loses the scene while an adaptive one follows it (an
  // exponential average at rate 0.2 lags a ramp of slope 1 by (1 - 0.2) / 0.2 = 4 levels
  // per channel, 6.9 levels in all, inside the quiet pixels' 14.4). A foreground patch
  // held still meanwhile must not be learnt in. Updated every 4th frame, by 0.8: a model
  // updated every I-th frame lags a ramp by at least I times its slope just before an
  // update, whatever the rate, and 8 levels a channel is no longer inside the quiet
  // pixels' threshold. (At the default rate, 0.01 a frame, the rate sets how fast a drift
  // the model follows, about 0.1 level a frame, at an interval of 4 or 8 alike.)
  cv::RNG rng(11);
  std::vector<cv::Mat> learn = noisyScene(30, rng, {32, 16});
  for (cv::Mat& f : learn) f = f(cv::Rect(0, 0, 16, 16)).clone();  // the quiet half only
  BackgroundOptions adaptive;
  adaptive.update_interval = 4;
  adaptive.learning_rate = 0.2;
  BackgroundOptions frozen = adaptive;
  frozen.learning_rate = 0.0;
  BackgroundModel a(adaptive), b(frozen);
  a.learn(learn);
  b.learn(learn);
  const cv::Mat means_before = a.means().clone();
  cv::Mat mask_a, mask_b;
  for (int i = 1; i <= 40; ++i) {
    cv::Mat f(16, 16, CV_8UC3, cv::Scalar::all(100 + i));
    f(cv::Rect(0, 0, 4, 4)) = cv::Scalar(0, 0, 255);  // the still foreground object
    a.classify(f, mask_a);
    b.classify(f, mask_b);
  }
  EXPECT_EQ(cv::countNonZero(mask_a), 16) << "adaptive model lost the drifting scene";
  EXPECT_EQ(cv::countNonZero(mask_b), 256) << "frozen model should see all of it as changed";
  // The patch's model did not move; the rest followed to 140 - 4 (8.8 fixed point).
  const cv::Mat changed = (a.means() != means_before);
  EXPECT_EQ(cv::countNonZero(changed(cv::Rect(0, 0, 4, 4)).clone().reshape(1)), 0);
  EXPECT_NEAR(a.means().at<cv::Vec3w>(10, 10)[1] / 256.0, 136.0, 1.0);
  EXPECT_EQ(cv::countNonZero(cv::Mat(b.means() != means_before).reshape(1)), 0);
}

TEST(Background, UpdateArithmeticIsTheDocumentedFixedPoint) {
  // M = 100 * 256 = 25600; by default the model is updated every 8th frame at 8 times the
  // rate: a = round(min(1, 0.01 * 8) * 4096) = 328. For I = 105, d = 1280 and
  // step = (1280 * 328 + 2048) >> 12 = 103; for I = 95 the same step down.
  std::vector<cv::Mat> frames(3, cv::Mat(2, 2, CV_8UC3, cv::Scalar::all(100)));
  BackgroundModel model;
  ASSERT_EQ(model.options().update_interval, 8);
  model.learn(frames);
  EXPECT_EQ(model.means().at<cv::Vec3w>(0, 0), cv::Vec3w(25600, 25600, 25600));
  const cv::Mat frame(2, 2, CV_8UC3, cv::Scalar(105, 100, 95));
  cv::Mat mask;
  model.classify(frame, mask);  // frame 0 since learning: an update frame
  EXPECT_EQ(cv::countNonZero(mask), 0);
  EXPECT_EQ(model.means().at<cv::Vec3w>(1, 1), cv::Vec3w(25703, 25600, 25497));
  for (int k = 1; k < 8; ++k) {  // frames 1-7 only classify
    model.classify(frame, mask);
    EXPECT_EQ(model.means().at<cv::Vec3w>(1, 1), cv::Vec3w(25703, 25600, 25497)) << k;
  }
  // Frame 8 updates: d = 26880 - 25703 = 1177, step = (1177 * 328 + 2048) >> 12 = 94.
  model.classify(frame, mask);
  EXPECT_EQ(model.means().at<cv::Vec3w>(1, 1), cv::Vec3w(25797, 25600, 25403));
  // The caller's choice overrides the cadence and leaves the model's count alone.
  model.classify(frame, mask, cv::Mat(), false);
  EXPECT_EQ(model.means().at<cv::Vec3w>(1, 1), cv::Vec3w(25797, 25600, 25403));
  // Learning again restarts the cadence; an interval of 1 updates every frame at the
  // plain rate, a = round(0.01 * 4096) = 41, step = (1280 * 41 + 2048) >> 12 = 13.
  BackgroundOptions every_frame;
  every_frame.update_interval = 1;
  BackgroundModel plain(every_frame);
  plain.learn(frames);
  for (uint16_t expected : {25613, 25626}) {
    plain.classify(frame, mask);
    EXPECT_EQ(plain.means().at<cv::Vec3w>(1, 1)[0], expected);
  }
  model.learn(frames);
  model.classify(frame, mask);
  EXPECT_EQ(model.means().at<cv::Vec3w>(1, 1), cv::Vec3w(25703, 25600, 25497));
  // Whitening of a noiseless pixel: Q = I / min_threshold^2, L = I / 12 in Q15.
  const cv::Vec<int16_t, 6> l = model.whitening().at<cv::Vec<int16_t, 6>>(0, 0);
  EXPECT_EQ(l, (cv::Vec<int16_t, 6>(2731, 0, 0, 2731, 0, 2731)));
}

TEST(Background, CertainRadiusHoldsNoCandidate) {
  // The shortcut the GPU stage takes (BackgroundFixedPoint::certain_q2): a pixel whose
  // quarter-level difference q has q . q <= certain_q2 is background without its
  // whitening. The tightest whitening is a noiseless pixel's (Q = I / min_threshold^2),
  // and there q = 4 d exactly, so every colour of the cube within the radius must be
  // background, and some just outside it (the floor's 12 levels) foreground.
  for (double floor : {12.0, 5.0, 9.5}) {
    BackgroundOptions o;
    o.min_threshold = floor;
    o.detect_shadows = false;
    o.learning_rate = 0;
    const uint32_t certain = toFixedPoint(o).certain_q2;
    const int grey = 128;
    const int reach = std::min(13, int(floor) + 1);
    std::vector<cv::Mat> empty(3, cv::Mat(27 * 27, 27, CV_8UC3, cv::Scalar::all(grey)));
    BackgroundModel model(o);
    model.learn(empty);
    cv::Mat mask;
    model.classify(test::deviationCube(grey), mask);
    int inside = 0, outside_foreground = 0;
    for (int r = 0; r < 27; ++r)
      for (int g = 0; g < 27; ++g)
        for (int b = 0; b < 27; ++b) {
          const int db = b - 13, dg = g - 13, dr = r - 13;
          const uint32_t q2 = uint32_t(16 * (db * db + dg * dg + dr * dr));
          const bool fg = mask.at<uint8_t>(g + 27 * r, b) != 0;
          if (q2 <= certain) {
            ++inside;
            EXPECT_FALSE(fg) << "floor " << floor << ": (" << db << ", " << dg << ", " << dr
                             << ") is within the certain radius but a candidate";
          } else if (fg && q2 <= uint32_t(16 * reach * reach)) {
            ++outside_foreground;
          }
        }
    EXPECT_GT(inside, 100) << floor;
    // The radius is the floor's to within a level: a colour a level beyond it differs.
    EXPECT_GT(outside_foreground, 0) << floor;
    EXPECT_GE(double(certain), 16 * (floor - 0.2) * (floor - 0.2)) << floor;
  }
  // A floor of about a level would let the Q15 whitening clamp: no shortcut but q = 0.
  BackgroundOptions one;
  one.min_threshold = 1.0;
  EXPECT_EQ(toFixedPoint(one).certain_q2, 0u);
}

TEST(Background, RefusesBadInput) {
  BackgroundOptions o;
  std::string why;
  EXPECT_TRUE(o.isValid(&why));
  auto expectInvalid = [&](BackgroundOptions bad, const char* field) {
    std::string msg;
    EXPECT_FALSE(bad.isValid(&msg)) << field;
    EXPECT_NE(msg.find(field), std::string::npos) << msg;
    EXPECT_THROW(BackgroundModel{bad}, Error) << field;
  };
  o = {};
  o.sigma_factor = 0;
  expectInvalid(o, "sigma_factor");
  o = {};
  o.min_threshold = 0.5;
  expectInvalid(o, "min_threshold");
  o = {};
  o.shadow_min_brightness = 0.99;
  expectInvalid(o, "shadow_min_brightness");
  o = {};
  o.shadow_max_brightness = 1.0;
  expectInvalid(o, "shadow_max_brightness");
  o = {};
  o.shadow_max_chroma = -0.1;
  expectInvalid(o, "shadow_max_chroma");
  o = {};
  o.learning_rate = 1.5;
  expectInvalid(o, "learning_rate");
  o = {};
  o.update_interval = 0;
  expectInvalid(o, "update_interval");
  o = {};
  o.min_learning_frames = 1;
  expectInvalid(o, "min_learning_frames");

  BackgroundModel model;
  cv::Mat mask;
  const cv::Mat frame(4, 4, CV_8UC3, cv::Scalar::all(50));
  EXPECT_THROW(model.classify(frame, mask), Error);  // not learnt yet
  EXPECT_THROW(model.learn({frame}), Error);         // one frame: no stddev
  EXPECT_THROW(model.learn({frame, cv::Mat(5, 4, CV_8UC3, cv::Scalar::all(50))}), Error);
  EXPECT_THROW(model.learn({frame, cv::Mat(4, 4, CV_8UC1, cv::Scalar::all(50))}), Error);
  EXPECT_THROW(model.learn({frame, cv::Mat()}), Error);
  model.learn({frame, frame});
  EXPECT_THROW(model.classify(cv::Mat(4, 5, CV_8UC3, cv::Scalar::all(50)), mask), Error);
  EXPECT_THROW(model.classify(cv::Mat(4, 4, CV_8UC1, cv::Scalar::all(50)), mask), Error);
  try {
    model.classify(cv::Mat(4, 5, CV_8UC3, cv::Scalar::all(50)), mask);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("5x4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("4x4"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hulltrack
