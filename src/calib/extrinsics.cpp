// Extrinsic calibration: every camera's pose in the frame of one board on the floor.
#include <fmt/core.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "calib/internal.hpp"
#include "hulltrack/calibration.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

// A camera straight out of intrinsic calibration has R = I, t = 0: no pose to lean on.
bool hasPose(const Camera& c) { return !(c.R.isIdentity(1e-12) && c.t.isZero(1e-12)); }

}  // namespace

cv::Mat meanFrame(FrameSource& source, int max_frames) {
  const int count = source.count();
  const int wanted = std::max(1, max_frames);
  const int step = count > 0 ? std::max(1, count / wanted) : 1;
  cv::Mat sum, frame;
  int used = 0;
  for (int index = 0; used < wanted && source.read(index, frame); index += step) {
    if (sum.empty()) sum = cv::Mat::zeros(frame.size(), CV_32FC(frame.channels()));
    cv::accumulate(frame, sum);
    ++used;
  }
  if (used == 0) throw Error(source.path() + ": no frame to read");
  cv::Mat mean;
  sum.convertTo(mean, CV_8U, 1.0 / used);
  return mean;
}

BoardDetection meanDetection(const std::vector<BoardDetection>& frames) {
  if (frames.empty() || !frames.front().found())
    throw Error("meanDetection: no board detection to average");
  BoardDetection mean;
  for (std::size_t i = 0; i < frames.front().ids.size(); ++i) {
    const int id = frames.front().ids[i];
    cv::Point2d sum(0, 0);
    bool everywhere = true;
    for (const BoardDetection& frame : frames) {
      const auto at = std::find(frame.ids.begin(), frame.ids.end(), id);
      if (at == frame.ids.end()) {
        everywhere = false;
        break;
      }
      sum += cv::Point2d(frame.pixels[at - frame.ids.begin()]);
    }
    if (!everywhere) continue;
    mean.ids.push_back(id);
    mean.pixels.emplace_back(sum / double(frames.size()));
  }
  return mean;
}

ExtrinsicsResult calibrateExtrinsics(const BoardSpec& board, const Rig& rig,
                                     const std::vector<ExtrinsicsView>& views,
                                     const ExtrinsicsOptions& options) {
  rig.validate();
  ExtrinsicsResult result;
  result.rig = rig;
  std::vector<bool> posed(rig.size(), false);
  bool orientation_unresolved = false;
  for (const ExtrinsicsView& view : views) {
    const std::size_t index = rig.indexOf(view.camera);
    const Camera& prior = rig.cameras[index];
    if (view.image.cols != prior.width || view.image.rows != prior.height)
      throw Error(fmt::format("camera '{}': image is {}x{} but the rig says {}x{}", prior.name,
                              view.image.cols, view.image.rows, prior.width, prior.height));
    CameraExtrinsics out;
    BoardDetection detection;
    if (view.outline) {
      detection = refineBoardFromOutline(board, prior, view.image, *view.outline);
      out.method = "given corners";
    } else {
      detection = detectBoard(board, view.image, options.detect);
      out.method = "detected";
      if (detection.found() && board.orientationAmbiguous()) {
        if (hasPose(prior))
          detection = orientLikePrior(board, prior, detection);
        else
          orientation_unresolved = true;
      }
      if (!detection.found())
        throw Error(fmt::format(
            "camera '{}': the board ({}) was not found; give its four outer inner corners "
            "with --corners {}=x1,y1,x2,y2,x3,y3,x4,y4 (corner (0,0), ({},0), ({},{}), (0,{}))",
            prior.name, board.describe(), prior.name, board.innerCornersX() - 1,
            board.innerCornersX() - 1, board.innerCornersY() - 1, board.innerCornersY() - 1));
    }
    out.prior_rms_px = hasPose(prior) ? boardReprojectionRms(board, prior, detection)
                                      : std::numeric_limits<double>::quiet_NaN();
    out.pose = solveBoardPose(board, prior, detection);
    if (out.pose.rms_px > options.max_rms_px)
      result.warnings.push_back(fmt::format(
          "camera '{}': RMS reprojection error {:.2f} px is above {:.2f} px ({}); check the "
          "intrinsics and the board's corners",
          prior.name, out.pose.rms_px, options.max_rms_px, out.method));
    result.rig.cameras[index] = out.pose.camera;
    posed[index] = true;
    result.cameras.push_back(std::move(out));
  }
  if (orientation_unresolved)
    result.warnings.push_back(fmt::format(
        "the {} looks the same after a half turn, and the input rig has no poses to tell the "
        "two apart: cameras may disagree on the board's origin; give --corners or use a board "
        "with one odd and one even count",
        board.describe()));
  for (std::size_t i = 0; i < rig.size(); ++i)
    if (!posed[i])
      result.warnings.push_back("camera '" + rig.cameras[i].name +
                                "': no view given, its pose is the input rig's");
  return result;
}

}  // namespace hulltrack
