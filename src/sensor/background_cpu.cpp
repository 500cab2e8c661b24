// CPU twin of the background stage: learning (shared with the GPU stage, which uploads
// the model learnt here) and the per-pixel fixed-point classification and update that
// shaders/background.comp mirrors line for line. See include/hulltrack/background.hpp
// for the exact arithmetic.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "hulltrack/background.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

std::string sizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

uint32_t q(double x, double scale) { return uint32_t(std::lround(x * scale)); }

}  // namespace

bool BackgroundOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& msg) {
    if (why) *why = "BackgroundOptions: " + msg;
    return false;
  };
  if (!(sigma_factor > 0.0 && sigma_factor <= 100.0))
    return fail("sigma_factor must be in (0, 100], got " + std::to_string(sigma_factor));
  if (!(min_threshold >= 1.0 && min_threshold <= 255.0))
    return fail("min_threshold must be in [1, 255] levels, got " + std::to_string(min_threshold));
  if (!(shadow_min_brightness > 0.0 && shadow_min_brightness <= shadow_max_brightness))
    return fail("shadow_min_brightness must be in (0, shadow_max_brightness], got " +
                std::to_string(shadow_min_brightness));
  if (!(shadow_max_brightness < 1.0))
    return fail("shadow_max_brightness must be below 1 (a shadow is darker), got " +
                std::to_string(shadow_max_brightness));
  if (!(shadow_max_chroma >= 0.0 && shadow_max_chroma <= 1.0))
    return fail("shadow_max_chroma must be in [0, 1], got " + std::to_string(shadow_max_chroma));
  if (!(shadow_noise_sigmas >= 0.0 && shadow_noise_sigmas <= 8.0))
    return fail("shadow_noise_sigmas must be in [0, 8], got " +
                std::to_string(shadow_noise_sigmas));
  if (!(learning_rate >= 0.0 && learning_rate <= 1.0))
    return fail("learning_rate must be in [0, 1], got " + std::to_string(learning_rate));
  if (!(update_interval >= 1 && update_interval <= 1000))
    return fail("update_interval must be in [1, 1000] frames, got " +
                std::to_string(update_interval));
  if (min_learning_frames < 2)
    return fail("min_learning_frames must be at least 2 (a stddev needs two frames), got " +
                std::to_string(min_learning_frames));
  return true;
}

namespace {

// BackgroundFixedPoint::certain_q2: |E| <= norm |q| <= 2^17 for |q|^2 <= (2^17 / norm)^2,
// with the norm bound widened by a millionth for the learning's floating point and the
// square's floor lowered by one for its own.
uint32_t certainQ2(double min_threshold) {
  if (!(min_threshold > 1.0001)) return 0;
  const double norm = 32768.0 / min_threshold * (1 + 1e-6) + 1.25;
  const double radius = 131072.0 / norm;
  return uint32_t(std::floor(radius * radius)) - 1;
}

}  // namespace

BackgroundFixedPoint toFixedPoint(const BackgroundOptions& o) {
  return BackgroundFixedPoint{
      .detect_shadows = o.detect_shadows ? 1u : 0u,
      .shadow_lo_q10 = q(o.shadow_min_brightness, 1024.0),
      .shadow_hi_q10 = q(o.shadow_max_brightness, 1024.0),
      .shadow_chroma_q10 = q(o.shadow_max_chroma, 1024.0),
      .shadow_noise_q6 = q(o.shadow_noise_sigmas, 64.0),
      .rate_q12 = q(std::min(1.0, o.learning_rate * std::max(1, o.update_interval)), 4096.0),
      .certain_q2 = certainQ2(o.min_threshold),
  };
}

BackgroundModel::BackgroundModel(const BackgroundOptions& options) : options_(options) {
  std::string why;
  if (!options_.isValid(&why)) throw Error(why);
}

void BackgroundModel::learn(const std::vector<cv::Mat>& frames) {
  if (int(frames.size()) < options_.min_learning_frames)
    throw Error("background learning: got " + std::to_string(frames.size()) +
                " empty-scene frames, need at least " +
                std::to_string(options_.min_learning_frames));
  const cv::Size size = frames.front().size();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const cv::Mat& f = frames[k];
    if (f.empty()) throw Error("background learning: frame " + std::to_string(k) + " is empty");
    if (f.type() != CV_8UC3)
      throw Error("background learning: frame " + std::to_string(k) +
                  " is not 8-bit 3-channel BGR (OpenCV type " + std::to_string(f.type()) + ")");
    if (f.size() != size)
      throw Error("background learning: frame " + std::to_string(k) + " is " + sizeText(f.size()) +
                  " but frame 0 is " + sizeText(size));
  }

  // Exact integer sums (K * 255^2 fits easily in 64 bits), so the learnt model does not
  // depend on summation order or floating-point accumulation. Per pixel: 3 sums and the
  // 6 distinct second moments BB BG BR GG GR RR.
  const std::size_t pixels = std::size_t(size.area());
  std::vector<uint32_t> sum(pixels * 3, 0);
  std::vector<uint64_t> moment(pixels * 6, 0);
  for (const cv::Mat& f : frames) {
    std::size_t p = 0;
    for (int y = 0; y < size.height; ++y) {
      const uint8_t* px = f.ptr<uint8_t>(y);
      for (int x = 0; x < size.width; ++x, ++p, px += 3) {
        const uint32_t b = px[0], g = px[1], r = px[2];
        uint32_t* s3 = &sum[p * 3];
        s3[0] += b;
        s3[1] += g;
        s3[2] += r;
        uint64_t* m6 = &moment[p * 6];
        m6[0] += b * b;
        m6[1] += b * g;
        m6[2] += b * r;
        m6[3] += g * g;
        m6[4] += g * r;
        m6[5] += r * r;
      }
    }
  }

  const uint64_t k = frames.size();
  const double floor_var = std::pow(options_.min_threshold / options_.sigma_factor, 2.0);
  const double inv_k2 = 1.0 / (options_.sigma_factor * options_.sigma_factor);
  cv::Mat means(size, CV_16UC3), whitening(size, CV_16SC(6)), noise(size, CV_16U);
  std::size_t p = 0;
  for (int y = 0; y < size.height; ++y) {
    uint16_t* m_row = means.ptr<uint16_t>(y);
    int16_t* w_row = whitening.ptr<int16_t>(y);
    uint16_t* n_row = noise.ptr<uint16_t>(y);
    for (int x = 0; x < size.width; ++x, ++p) {
      const uint32_t* s3 = &sum[p * 3];
      const uint64_t* m6 = &moment[p * 6];
      // 8.8 mean, rounded to nearest: (256 sum + K/2) / K.
      for (int c = 0; c < 3; ++c) m_row[x * 3 + c] = uint16_t((256 * uint64_t(s3[c]) + k / 2) / k);
      // Sample covariance (K - 1): (K m_ij - s_i s_j) / (K (K - 1)); the numerator is an
      // exact integer (a Gram determinant, never negative on the diagonal).
      double cov[3][3];
      static constexpr int kIndex[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const int64_t num = int64_t(k * m6[kIndex[i][j]]) - int64_t(uint64_t(s3[i]) * s3[j]);
          cov[i][j] = double(num) / double(k * (k - 1)) + (i == j ? floor_var : 0.0);
        }
      // Noise: the spread along the pixel's least varying colour direction. Scene motion
      // (a swaying tree mixing sky and leaf) stretches the covariance along its own line,
      // which must not widen the shadow test there; sensor noise is in every direction.
      Eigen::Matrix3d sample;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) sample(i, j) = cov[i][j] - (i == j ? floor_var : 0.0);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
      eigen.computeDirect(sample, Eigen::EigenvaluesOnly);
      const double sigma = std::sqrt(std::max(eigen.eigenvalues()[0], 0.0));
      n_row[x] = uint16_t(std::lround(16.0 * std::min(sigma, 100.0)));
      // Q = cov^-1 / sigma_factor^2 by cofactors (cov is symmetric positive definite:
      // the floor adds r^2 I), then its lower Cholesky factor L, Q = L L^T.
      const double c00 = cov[1][1] * cov[2][2] - cov[1][2] * cov[1][2];
      const double c01 = cov[0][2] * cov[1][2] - cov[0][1] * cov[2][2];
      const double c02 = cov[0][1] * cov[1][2] - cov[0][2] * cov[1][1];
      const double det = cov[0][0] * c00 + cov[0][1] * c01 + cov[0][2] * c02;
      const double s_inv = inv_k2 / det;
      const double q00 = c00 * s_inv, q10 = c01 * s_inv, q20 = c02 * s_inv;
      const double q11 = (cov[0][0] * cov[2][2] - cov[0][2] * cov[0][2]) * s_inv;
      const double q21 = (cov[0][2] * cov[0][1] - cov[0][0] * cov[1][2]) * s_inv;
      const double q22 = (cov[0][0] * cov[1][1] - cov[0][1] * cov[0][1]) * s_inv;
      const double l00 = std::sqrt(q00);
      const double l10 = q10 / l00, l20 = q20 / l00;
      const double l11 = std::sqrt(std::max(q11 - l10 * l10, 0.0));
      const double l21 = l11 > 0.0 ? (q21 - l20 * l10) / l11 : 0.0;
      const double l22 = std::sqrt(std::max(q22 - l20 * l20 - l21 * l21, 0.0));
      const double l[6] = {l00, l10, l20, l11, l21, l22};
      for (int i = 0; i < 6; ++i)
        w_row[x * 6 + i] = int16_t(std::clamp(std::lround(l[i] * 32768.0), -32767L, 32767L));
    }
  }
  means_ = means;
  whitening_ = whitening;
  noise_ = noise;
  frames_since_learn_ = 0;
}

void BackgroundModel::classify(const cv::Mat& bgr, cv::Mat& mask, const cv::Mat& region) {
  classify(bgr, mask, region, options_.updatesOn(frames_since_learn_));
  ++frames_since_learn_;
}

void BackgroundModel::classify(const cv::Mat& bgr, cv::Mat& mask, const cv::Mat& region,
                               bool update) {
  if (!learned()) throw Error("background classify: the model has not learnt a background yet");
  if (bgr.type() != CV_8UC3)
    throw Error("background classify: frame is not 8-bit 3-channel BGR (OpenCV type " +
                std::to_string(bgr.type()) + ")");
  if (bgr.size() != means_.size())
    throw Error("background classify: frame is " + sizeText(bgr.size()) +
                " but the background was learnt at " + sizeText(means_.size()));
  if (!region.empty() && (region.type() != CV_8UC1 || region.size() != means_.size()))
    throw Error("background classify: the region is not an 8-bit mask of " +
                sizeText(means_.size()));
  mask.create(bgr.size(), CV_8U);

  const BackgroundFixedPoint fp = toFixedPoint(options_);
  const int32_t a = int32_t(fp.rate_q12);
  for (int y = 0; y < bgr.rows; ++y) {
    const uint8_t* in = bgr.ptr<uint8_t>(y);
    uint16_t* m = means_.ptr<uint16_t>(y);
    const int16_t* w = whitening_.ptr<int16_t>(y);
    const uint16_t* noise = noise_.ptr<uint16_t>(y);
    uint8_t* out = mask.ptr<uint8_t>(y);
    const uint8_t* inside = region.empty() ? nullptr : region.ptr<uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x, in += 3, m += 3, w += 6) {
      if (inside && !inside[x]) {
        out[x] = 0;
        continue;
      }
      int32_t d[3], q[3];
      for (int c = 0; c < 3; ++c) {
        d[c] = int32_t(in[c]) * 256 - int32_t(m[c]);
        q[c] = (d[c] + 32) >> 6;  // C++20: arithmetic shift, as GLSL's
      }
      const int32_t e[3] = {std::abs(w[0] * q[0] + w[1] * q[1] + w[2] * q[2]),
                            std::abs(w[3] * q[1] + w[4] * q[2]), std::abs(w[5] * q[2])};
      bool candidate = e[0] > (1 << 17) || e[1] > (1 << 17) || e[2] > (1 << 17);
      if (!candidate) {
        const int32_t g0 = e[0] >> 3, g1 = e[1] >> 3, g2 = e[2] >> 3;
        candidate = g0 * g0 + g1 * g1 + g2 * g2 > (1 << 28);
      }
      if (!candidate) {
        out[x] = 0;
        for (int c = 0; c < 3 && update; ++c) {
          const int32_t step = (std::abs(d[c]) * a + 2048) >> 12;
          m[c] = uint16_t(int32_t(m[c]) + (d[c] < 0 ? -step : step));
        }
        continue;
      }
      bool shadow = false;
      if (fp.detect_shadows) {
        // All products stay below 2^32: S_I, S_M <= 765, so 1024 * 255 * 765 < 2^28, the
        // chroma term <= 1024 * 765^2 < 2^30 and the noise term <= 512 * 1600 * 765 < 2^30.
        const uint32_t mi[3] = {(uint32_t(m[0]) + 128) >> 8, (uint32_t(m[1]) + 128) >> 8,
                                (uint32_t(m[2]) + 128) >> 8};
        const uint32_t s_i = uint32_t(in[0]) + in[1] + in[2];
        const uint32_t s_m = mi[0] + mi[1] + mi[2];
        shadow = s_i < s_m && 1024 * s_i >= fp.shadow_lo_q10 * s_m &&
                 1024 * s_i <= fp.shadow_hi_q10 * s_m;
        const uint32_t bound =
            fp.shadow_chroma_q10 * s_i * s_m + fp.shadow_noise_q6 * uint32_t(noise[x]) * s_m;
        for (int c = 0; c < 3 && shadow; ++c) {
          const int32_t diff = int32_t(in[c] * s_m) - int32_t(mi[c] * s_i);
          shadow = 1024 * uint32_t(std::abs(diff)) <= bound;
        }
      }
      out[x] = shadow ? 0 : 255;
    }
  }
}

}  // namespace hulltrack
