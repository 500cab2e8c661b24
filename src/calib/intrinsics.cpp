// Intrinsic calibration from board views: view selection for spread, cv::calibrateCamera
// with the 5-coefficient distortion model, outlier views dropped once, then a joint
// refinement of the intrinsics over every usable view.
#include <fmt/core.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include "calib/internal.hpp"
#include "hulltrack/calibration.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

// Where and how a view shows the board, as a point in a feature space in which distance
// means "teaches the calibration something different": image position of the board's
// centre, its apparent size and its tilt (the projected outline's edge-length ratios).
std::vector<double> viewFeature(const BoardSpec& board, cv::Size size, const BoardDetection& v) {
  std::vector<cv::Point2f> plane;
  for (int id : v.ids) {
    const cv::Point3d c = board.corner(id);
    plane.emplace_back(float(c.x), float(c.y));
  }
  const cv::Mat H = cv::findHomography(plane, v.pixels, 0);
  const double w = (board.innerCornersX() - 1) * board.square_m;
  const double h = (board.innerCornersY() - 1) * board.square_m;
  std::vector<cv::Point2d> outline{{0, 0}, {w, 0}, {w, h}, {0, h}, {w / 2, h / 2}}, image;
  if (H.empty()) return {0, 0, 0, 0, 0};
  cv::perspectiveTransform(outline, image, H);
  const double diagonal = std::hypot(size.width, size.height);
  auto len = [&](int a, int b) { return cv::norm(image[a] - image[b]); };
  const double top = len(0, 1), right = len(1, 2), bottom = len(2, 3), left = len(3, 0);
  double twice_area = 0;  // shoelace formula over the outline
  for (int k = 0; k < 4; ++k) twice_area += image[k].cross(image[(k + 1) % 4]);
  const double scale = std::sqrt(std::abs(twice_area) / 2) / diagonal;
  return {image[4].x / size.width, image[4].y / size.height, 2 * scale,
          (top - bottom) / (top + bottom), (left - right) / (left + right)};
}

// Greedy farthest-point selection: the view with the largest board first, then always the
// view farthest from everything chosen so far.
std::vector<std::size_t> pickSpreadViews(const std::vector<std::vector<double>>& features,
                                         std::size_t count) {
  const std::size_t n = features.size();
  if (n <= count) {
    std::vector<std::size_t> all(n);
    std::iota(all.begin(), all.end(), 0);
    return all;
  }
  auto dist2 = [&](std::size_t a, std::size_t b) {
    double s = 0;
    for (std::size_t k = 0; k < features[a].size(); ++k)
      s += (features[a][k] - features[b][k]) * (features[a][k] - features[b][k]);
    return s;
  };
  std::size_t first = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (features[i][2] > features[first][2]) first = i;
  std::vector<std::size_t> chosen{first};
  std::vector<double> nearest(n, 1e30);
  while (chosen.size() < count) {
    std::size_t best = 0;
    double best_d = -1;
    for (std::size_t i = 0; i < n; ++i) {
      nearest[i] = std::min(nearest[i], dist2(i, chosen.back()));
      if (nearest[i] > best_d) {
        best_d = nearest[i];
        best = i;
      }
    }
    chosen.push_back(best);
  }
  return chosen;
}

struct CalibrationRun {
  double rms = 0;
  cv::Mat K, dist;
  std::vector<double> per_view_rms;
};

// The camera (intrinsics only, identity pose) of a calibration run.
Camera intrinsicsOf(const CalibrationRun& run, cv::Size image_size) {
  Camera camera;
  camera.width = image_size.width;
  camera.height = image_size.height;
  camera.fx = run.K.at<double>(0, 0);
  camera.fy = run.K.at<double>(1, 1);
  camera.cx = run.K.at<double>(0, 2);
  camera.cy = run.K.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) camera.distortion[i] = run.dist.at<double>(i);
  return camera;
}

CalibrationRun runCalibration(const BoardSpec& board, cv::Size size,
                              const std::vector<const BoardDetection*>& views) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const BoardDetection* v : views) {
    object.emplace_back();
    for (int id : v->ids) {
      const cv::Point3d c = board.corner(id);
      object.back().emplace_back(float(c.x), float(c.y), 0.f);
    }
    image.push_back(v->pixels);
  }
  CalibrationRun run;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intrinsics, std_extrinsics, per_view;
  run.K = cv::Mat::eye(3, 3, CV_64F);
  run.dist = cv::Mat::zeros(1, 5, CV_64F);
  // flags = 0: fx, fy, cx, cy free; k1 k2 p1 p2 k3 (OpenCV's 5-coefficient model).
  run.rms = cv::calibrateCamera(object, image, size, run.K, run.dist, rvecs, tvecs, std_intrinsics,
                                std_extrinsics, per_view, 0,
                                {cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 1e-10});
  run.per_view_rms.assign(per_view.begin<double>(), per_view.end<double>());
  return run;
}

// Joint refinement of the intrinsics over many views: Levenberg-Marquardt on the
// reprojection error of every corner of every view, in the 9 intrinsics (fx fy cx cy k1 k2
// p1 p2 k3) and 6 pose parameters per view, the poses eliminated by the Schur complement
// (Triggs et al., "Bundle Adjustment - A Modern Synthesis", 2000, section 6.1), so that an
// iteration costs O(views) where cv::calibrateCamera's dense normal equations cost
// O(views^2) and more (40 views take it 0.5 s, 100 views 10-20 s). Starts from `K`, `dist`
// (a calibrateCamera solution) and every view's pose through them (`start[v]`, from
// solveBoardPose). Returns the RMS reprojection error and overwrites K, dist,
// per_view_rms.
double refineOverViews(const BoardSpec& board, const std::vector<const BoardDetection*>& views,
                       const std::vector<BoardPose>& start, cv::Mat& K, cv::Mat& dist,
                       std::vector<double>& per_view_rms) {
  constexpr int kIntrinsics = 9, kPose = 6;
  struct View {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    Eigen::Matrix<double, kPose, 1> pose;  // rvec, tvec
  };
  using Intrinsics = Eigen::Matrix<double, kIntrinsics, 1>;
  const auto toMats = [](const Intrinsics& x, cv::Mat& k, cv::Mat& d) {
    k = (cv::Mat_<double>(3, 3) << x[0], 0, x[2], 0, x[1], x[3], 0, 0, 1);
    d = (cv::Mat_<double>(1, 5) << x[4], x[5], x[6], x[7], x[8]);
  };
  Intrinsics intrinsics;
  intrinsics << K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2),
      dist.at<double>(0), dist.at<double>(1), dist.at<double>(2), dist.at<double>(3),
      dist.at<double>(4);
  std::vector<View> data(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    for (std::size_t i = 0; i < views[v]->ids.size(); ++i) {
      data[v].object.push_back(board.corner(views[v]->ids[i]));
      data[v].image.emplace_back(views[v]->pixels[i]);
    }
    const cv::Mat rvec = internal::rodrigues(start[v].camera.R);
    for (int k = 0; k < 3; ++k) {
      data[v].pose[k] = rvec.at<double>(k);
      data[v].pose[3 + k] = start[v].camera.t[k];
    }
  }
  // Residuals (and, when asked, their Jacobians) of one view through cv::projectPoints,
  // whose Jacobian columns are rvec (3), tvec (3), fx fy, cx cy, then the distortion.
  const auto project = [&](const View& view, const Intrinsics& x,
                           const Eigen::Matrix<double, kPose, 1>& pose, cv::Mat* jacobian) {
    cv::Mat k, d;
    toMats(x, k, d);
    const cv::Mat rvec = (cv::Mat_<double>(3, 1) << pose[0], pose[1], pose[2]);
    const cv::Mat tvec = (cv::Mat_<double>(3, 1) << pose[3], pose[4], pose[5]);
    std::vector<cv::Point2d> projected;
    if (jacobian)
      cv::projectPoints(view.object, rvec, tvec, k, d, projected, *jacobian);
    else
      cv::projectPoints(view.object, rvec, tvec, k, d, projected);
    Eigen::VectorXd r(2 * projected.size());
    for (std::size_t i = 0; i < projected.size(); ++i) {
      r[2 * i] = projected[i].x - view.image[i].x;
      r[2 * i + 1] = projected[i].y - view.image[i].y;
    }
    return r;
  };
  const auto cost = [&](const Intrinsics& x,
                        const std::vector<Eigen::Matrix<double, 6, 1>>& poses) {
    double sum = 0;
    for (std::size_t v = 0; v < data.size(); ++v)
      sum += project(data[v], x, poses[v], nullptr).squaredNorm();
    return sum;
  };
  std::vector<Eigen::Matrix<double, kPose, 1>> poses;
  for (const View& v : data) poses.push_back(v.pose);
  double current = cost(intrinsics, poses);
  double lambda = 1e-3;
  bool converged = false;
  for (int iteration = 0; iteration < 50 && !converged; ++iteration) {
    // Normal equations J^T J dx = -J^T r, split into intrinsics (c) and poses (p).
    Eigen::Matrix<double, kIntrinsics, kIntrinsics> Hcc = Eigen::Matrix<double, 9, 9>::Zero();
    Intrinsics gc = Intrinsics::Zero();
    std::vector<Eigen::Matrix<double, kIntrinsics, kPose>> Hcp(data.size());
    std::vector<Eigen::Matrix<double, kPose, kPose>> Hpp(data.size());
    std::vector<Eigen::Matrix<double, kPose, 1>> gp(data.size());
    for (std::size_t v = 0; v < data.size(); ++v) {
      cv::Mat jac;
      const Eigen::VectorXd r = project(data[v], intrinsics, poses[v], &jac);
      Eigen::MatrixXd Jp(r.size(), kPose), Jc(r.size(), kIntrinsics);
      for (int row = 0; row < r.size(); ++row) {
        for (int k = 0; k < kPose; ++k) Jp(row, k) = jac.at<double>(row, k);
        for (int k = 0; k < kIntrinsics; ++k) Jc(row, k) = jac.at<double>(row, kPose + k);
      }
      Hcc += Jc.transpose() * Jc;
      gc += Jc.transpose() * r;
      Hcp[v] = Jc.transpose() * Jp;
      Hpp[v] = Jp.transpose() * Jp;
      gp[v] = Jp.transpose() * r;
    }
    bool improved = false;
    while (!improved && lambda < 1e10) {
      // Marquardt's damping, scaled by the diagonal; the poses eliminated (Schur).
      Eigen::Matrix<double, kIntrinsics, kIntrinsics> S = Hcc;
      S.diagonal() *= 1 + lambda;
      Intrinsics b = -gc;
      std::vector<Eigen::LDLT<Eigen::Matrix<double, kPose, kPose>>> pose_solvers;
      for (std::size_t v = 0; v < data.size(); ++v) {
        Eigen::Matrix<double, kPose, kPose> D = Hpp[v];
        D.diagonal() *= 1 + lambda;
        pose_solvers.emplace_back(D);
        S -= Hcp[v] * pose_solvers[v].solve(Hcp[v].transpose());
        b -= Hcp[v] * pose_solvers[v].solve(-gp[v]);
      }
      const Intrinsics dc = S.ldlt().solve(b);
      Intrinsics next = intrinsics + dc;
      std::vector<Eigen::Matrix<double, kPose, 1>> next_poses = poses;
      for (std::size_t v = 0; v < data.size(); ++v)
        next_poses[v] += pose_solvers[v].solve(-gp[v] - Hcp[v].transpose() * dc);
      const double trial = cost(next, next_poses);
      if (std::isfinite(trial) && trial < current) {
        const double decrease = (current - trial) / current;
        intrinsics = next;
        poses = std::move(next_poses);
        current = trial;
        lambda = std::max(lambda / 10, 1e-9);
        improved = true;
        converged = decrease < 1e-12;
      } else {
        lambda *= 10;
      }
    }
    converged = converged || !improved;
  }
  toMats(intrinsics, K, dist);
  per_view_rms.clear();
  std::size_t points = 0;
  for (std::size_t v = 0; v < data.size(); ++v) {
    const Eigen::VectorXd r = project(data[v], intrinsics, poses[v], nullptr);
    per_view_rms.push_back(std::sqrt(r.squaredNorm() / (r.size() / 2)));
    points += r.size() / 2;
  }
  return std::sqrt(current / double(points));
}

}  // namespace

IntrinsicsResult calibrateIntrinsics(const BoardSpec& board, cv::Size image_size,
                                     const std::vector<BoardDetection>& views,
                                     const IntrinsicsOptions& options) {
  std::vector<const BoardDetection*> usable;
  for (const BoardDetection& v : views)
    if (v.pixels.size() >= 6 && v.pixels.size() == v.ids.size()) usable.push_back(&v);
  if (int(usable.size()) < options.min_views)
    throw Error(
        fmt::format("the board ({}) was found in {} usable views; intrinsics need at "
                    "least {}",
                    board.describe(), usable.size(), options.min_views));
  std::vector<std::vector<double>> features;
  for (const BoardDetection* v : usable) features.push_back(viewFeature(board, image_size, *v));
  std::vector<const BoardDetection*> chosen;
  for (std::size_t i : pickSpreadViews(features, std::size_t(std::max(options.max_views, 1))))
    chosen.push_back(usable[i]);

  CalibrationRun run = runCalibration(board, image_size, chosen);
  // One outlier pass: a view far worse than the others (a mislabelled or motion-blurred
  // detection) pulls the whole solution, so it is dropped and the calibration redone.
  std::vector<double> sorted = run.per_view_rms;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::vector<const BoardDetection*> kept;
  for (std::size_t i = 0; i < chosen.size(); ++i)
    if (run.per_view_rms[i] <= std::max(3 * median, 0.5)) kept.push_back(chosen[i]);
  if (kept.size() < chosen.size() && int(kept.size()) >= options.min_views) {
    chosen = kept;
    run = runCalibration(board, image_size, chosen);
  }
  // Every other usable view adds information at little cost: refine jointly over all of
  // them (those whose pose, through the calibration so far, leaves them far worse than the
  // views used are dropped as above).
  if (options.refine_all_views && usable.size() > chosen.size()) {
    std::vector<double> used_rms = run.per_view_rms;
    std::sort(used_rms.begin(), used_rms.end());
    const double threshold = std::max(3 * used_rms[used_rms.size() / 2], 0.5);
    const Camera so_far = intrinsicsOf(run, image_size);
    std::vector<const BoardDetection*> all;
    std::vector<BoardPose> poses;  // the refinement's start
    for (const BoardDetection* v : usable) {
      BoardPose pose = solveBoardPose(board, so_far, *v);
      if (pose.rms_px > threshold) continue;
      all.push_back(v);
      poses.push_back(std::move(pose));
    }
    if (all.size() > chosen.size()) {
      CalibrationRun refined = run;
      refined.rms =
          refineOverViews(board, all, poses, refined.K, refined.dist, refined.per_view_rms);
      if (std::isfinite(refined.rms)) {
        run = refined;
        chosen = all;
      }
    }
  }

  IntrinsicsResult result;
  result.camera = intrinsicsOf(run, image_size);
  result.rms_px = run.rms;
  result.views_found = int(usable.size());
  result.views_used = int(chosen.size());
  if (board.orientationAmbiguous())
    result.warnings.push_back(fmt::format(
        "the {} looks the same after a half turn (inner-corner counts of equal parity): "
        "harmless for intrinsics, but extrinsics from it need a prior rig or given corners to "
        "fix its orientation; a board with one odd and one even count avoids this",
        board.describe()));
  if (run.rms > options.max_rms_px)
    result.warnings.push_back(fmt::format(
        "RMS reprojection error {:.3f} px is above {:.3f} px: check the board size, focus and "
        "motion blur",
        run.rms, options.max_rms_px));
  return result;
}

IntrinsicsResult calibrateIntrinsics(const BoardSpec& board, FrameSource& source,
                                     const std::string& camera_name,
                                     const IntrinsicsOptions& options) {
  const int count = source.count();
  const int step =
      options.frame_step > 0 ? options.frame_step : (count > 0 ? std::max(1, count / 150) : 1);
  const int to_examine = count > 0 ? (count + step - 1) / step : -1;
  // Frames are decoded in order and searched in parallel, a batch at a time (detection is
  // 20-60 ms a frame and independent from frame to frame; decoding is sequential).
  std::vector<BoardDetection> views;
  const int batch_size = std::max(1, 4 * cv::getNumThreads());
  std::vector<cv::Mat> batch;
  std::vector<BoardDetection> found;
  int examined = 0;
  bool more = true;
  for (int index = 0; more;) {
    batch.clear();
    while (int(batch.size()) < batch_size) {
      cv::Mat frame;
      if (!source.read(index, frame)) {
        more = false;
        break;
      }
      batch.push_back(std::move(frame));
      index += step;
    }
    found.assign(batch.size(), {});
    cv::parallel_for_(cv::Range(0, int(batch.size())), [&](const cv::Range& range) {
      for (int i = range.start; i < range.end; ++i)
        found[i] = detectBoard(board, batch[i], options.detect);
    });
    for (BoardDetection& d : found) {
      if (d.found()) views.push_back(std::move(d));
      ++examined;
      if (options.progress) options.progress(examined, to_examine, int(views.size()));
    }
  }
  if (views.empty())
    throw Error(
        fmt::format("camera '{}': the board was never found in {} frames of {}: looked for a {} "
                    "(COLSxROWS counts INNER corners: a board of 9x7 squares has 8x6)",
                    camera_name, examined, source.path(), board.describe()));
  if (int(views.size()) < options.min_views)
    throw Error(fmt::format(
        "camera '{}': the board ({}) was found in only {} of {} frames examined of {}; "
        "intrinsics need at least {} views (examine more frames with a smaller step, or "
        "record more views)",
        camera_name, board.describe(), views.size(), examined, source.path(), options.min_views));
  IntrinsicsResult result = calibrateIntrinsics(board, source.size(), views, options);
  result.camera.name = camera_name;
  result.frames_examined = examined;
  for (std::string& w : result.warnings) w = "camera '" + camera_name + "': " + w;
  return result;
}

}  // namespace hulltrack
