// Calibration boards: spec parsing, detection (checkerboard and ChArUco), corner
// refinement from a user-given outline, and the labelling conventions of the board frame.
#include <fmt/core.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>

#include "calib/internal.hpp"
#include "hulltrack/calibration.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack {
namespace {

cv::Mat toGray(const cv::Mat& image) {
  if (image.empty()) throw Error("empty image given to the board detector");
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return gray;
}

int dictionaryId(const std::string& name) {
  // "4x4_50" .. "7x7_1000": OpenCV's enum runs 4x4_50, 4x4_100, 4x4_250, 4x4_1000, 5x5_50, ...
  static const std::regex pattern(R"(([4-7])x\1_(50|100|250|1000))");
  std::smatch m;
  if (!std::regex_match(name, m, pattern))
    throw Error("unknown ArUco dictionary '" + name + "' (use 4x4_50 .. 7x7_1000)");
  const int bits = std::stoi(m[1]);
  const int size_index = m[2] == "50" ? 0 : m[2] == "100" ? 1 : m[2] == "250" ? 2 : 3;
  return (bits - 4) * 4 + size_index;
}

// Half-window for cv::cornerSubPix: well inside one square, so that the refinement cannot
// jump to a neighbouring corner. `spacing` = smallest distance between adjacent corners.
cv::Size subPixWindow(double spacing) {
  const int half = std::clamp(int(std::floor(spacing * 0.4)), 2, 11);
  return {half, half};
}

double smallestCornerSpacing(const BoardSpec& board, const std::vector<cv::Point2f>& pixels) {
  double best = 1e30;
  const int nx = board.innerCornersX(), ny = board.innerCornersY();
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const cv::Point2f p = pixels[x + y * nx];
      if (x + 1 < nx) best = std::min(best, double(cv::norm(p - pixels[x + 1 + y * nx])));
      if (y + 1 < ny) best = std::min(best, double(cv::norm(p - pixels[x + (y + 1) * nx])));
    }
  return best;
}

void refineAtFullResolution(const cv::Mat& gray, const BoardSpec& board,
                            std::vector<cv::Point2f>& pixels) {
  const cv::Size window = subPixWindow(smallestCornerSpacing(board, pixels));
  cv::cornerSubPix(gray, pixels, window, {-1, -1},
                   {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001});
}

// Signed area of the image triangle corner(0,0) -> corner(1,0) -> corner(0,1): positive
// when the board is seen from its front (X then Y turn clockwise on screen, Z away).
double labellingHandedness(const BoardSpec& board, const std::vector<cv::Point2f>& pixels) {
  const int nx = board.innerCornersX(), ny = board.innerCornersY();
  const cv::Point2f o = pixels[0], ex = pixels[nx - 1], ey = pixels[(ny - 1) * nx];
  return (ex - o).cross(ey - o);
}

// Mean intensity of a small patch around board point (x, y) in corner-grid units, through
// the board-to-image homography H.
double sampleSquare(const cv::Mat& gray, const cv::Mat& H, double x, double y) {
  double sum = 0;
  int n = 0;
  for (double dy = -0.2; dy <= 0.201; dy += 0.1)
    for (double dx = -0.2; dx <= 0.201; dx += 0.1) {
      std::vector<cv::Point2d> in{{x + dx, y + dy}}, out;
      cv::perspectiveTransform(in, out, H);
      const int u = int(std::lround(out[0].x)), v = int(std::lround(out[0].y));
      if (u < 0 || v < 0 || u >= gray.cols || v >= gray.rows) continue;
      sum += gray.at<uchar>(v, u);
      ++n;
    }
  return n ? sum / n : -1;
}

// OpenCV's checkerboard detectors may return the grid mirrored or half-turned. Puts it in
// the board frame's labelling: seen from the front (right-handed, Z away from the camera)
// and, for a board whose half turn is distinguishable, origin at the end whose outer
// corner square is dark.
void canonicalLabelling(const BoardSpec& board, const cv::Mat& gray,
                        std::vector<cv::Point2f>& pixels) {
  const int nx = board.innerCornersX(), ny = board.innerCornersY();
  if (labellingHandedness(board, pixels) < 0) {
    for (int y = 0; y < ny; ++y)
      std::reverse(pixels.begin() + y * nx, pixels.begin() + (y + 1) * nx);
  }
  if (board.orientationAmbiguous()) return;
  std::vector<cv::Point2f> grid;
  for (int id = 0; id < nx * ny; ++id) grid.emplace_back(float(id % nx), float(id / nx));
  const cv::Mat H = cv::findHomography(grid, pixels, 0);
  if (H.empty()) return;
  const double at_origin = sampleSquare(gray, H, -0.5, -0.5);
  const double at_far_end = sampleSquare(gray, H, nx - 0.5, ny - 0.5);
  if (at_origin >= 0 && at_far_end >= 0 && at_far_end < at_origin)
    std::reverse(pixels.begin(), pixels.end());  // half turn: id -> count - 1 - id
}

BoardDetection detectChessboard(const BoardSpec& board, const cv::Mat& gray,
                                const DetectOptions& options) {
  const cv::Size pattern(board.cols, board.rows);
  const int longer = std::max(gray.cols, gray.rows);
  const double scale = options.detect_max_side > 0 && longer > options.detect_max_side
                           ? double(options.detect_max_side) / longer
                           : 1.0;
  std::vector<double> scales{scale};
  if (scale < 1.0 && options.full_resolution_retry) scales.push_back(1.0);
  if (options.upscale_retry > 1) scales.push_back(options.upscale_retry);
  for (double s : scales) {
    cv::Mat scaled = gray;
    if (s != 1.0) cv::resize(gray, scaled, {}, s, s, s < 1 ? cv::INTER_AREA : cv::INTER_CUBIC);
    std::vector<cv::Point2f> corners;
    // The classic detector with its fast check rejects frames without a board in a few ms;
    // the sector-based one finds blurred and foreshortened boards the classic one misses.
    bool found = cv::findChessboardCorners(
        scaled, pattern, corners,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
    if (!found && options.sector_based)
      found = cv::findChessboardCornersSB(scaled, pattern, corners,
                                          cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
    if (!found || int(corners.size()) != board.cornerCount()) continue;
    for (cv::Point2f& p : corners) p *= float(1.0 / s);
    refineAtFullResolution(gray, board, corners);
    canonicalLabelling(board, gray, corners);
    BoardDetection d;
    d.pixels = std::move(corners);
    for (int i = 0; i < board.cornerCount(); ++i) d.ids.push_back(i);
    return d;
  }
  return {};
}

BoardDetection detectCharuco(const BoardSpec& board, const cv::Mat& gray,
                             const DetectOptions& options) {
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(dictionaryId(board.dictionary));
  const cv::Ptr<cv::aruco::CharucoBoard> charuco = cv::aruco::CharucoBoard::create(
      board.cols, board.rows, float(board.square_m), float(board.marker_m), dictionary);
  std::vector<int> marker_ids;
  std::vector<std::vector<cv::Point2f>> marker_corners;
  cv::aruco::detectMarkers(gray, dictionary, marker_corners, marker_ids);
  if (marker_ids.empty()) return {};
  BoardDetection d;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, charuco, d.pixels, d.ids);
  if (int(d.ids.size()) < options.min_charuco_corners) return {};
  // interpolateCornersCharuco refines with a fixed small window; refine again with one
  // sized to the board as seen (well inside a square), as for checkerboards.
  double spacing = 1e30;
  for (std::size_t i = 0; i < d.pixels.size(); ++i)
    for (std::size_t j = i + 1; j < d.pixels.size(); ++j)
      spacing = std::min(spacing, double(cv::norm(d.pixels[i] - d.pixels[j])));
  cv::cornerSubPix(gray, d.pixels, subPixWindow(spacing), {-1, -1},
                   {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001});
  return d;
}

}  // namespace

// ---------------------------------------------------------------------------------------

BoardSpec BoardSpec::parse(const std::string& spec) {
  static const std::regex chess(R"(chess:(\d+)x(\d+):([0-9.eE+-]+))");
  static const std::regex charuco(
      R"(charuco:(\d+)x(\d+):([0-9.eE+-]+):([0-9.eE+-]+)(?::([0-9x_]+))?)");
  const std::string syntax =
      "expected \"chess:COLSxROWS:SQUARE_M\" (inner corners, metres) or "
      "\"charuco:COLSxROWS:SQUARE_M:MARKER_M[:DICT]\" (squares, metres)";
  std::smatch m;
  BoardSpec b;
  try {
    if (std::regex_match(spec, m, chess)) {
      b.kind = Kind::kChessboard;
      b.cols = std::stoi(m[1]);
      b.rows = std::stoi(m[2]);
      b.square_m = std::stod(m[3]);
      if (b.cols < 2 || b.rows < 2)
        throw Error("board '" + spec + "': a checkerboard needs at least 2x2 inner corners");
    } else if (std::regex_match(spec, m, charuco)) {
      b.kind = Kind::kCharuco;
      b.cols = std::stoi(m[1]);
      b.rows = std::stoi(m[2]);
      b.square_m = std::stod(m[3]);
      b.marker_m = std::stod(m[4]);
      b.dictionary = m[5].matched ? std::string(m[5]) : "4x4_50";
      dictionaryId(b.dictionary);  // validates the name
      if (b.cols < 3 || b.rows < 3)
        throw Error("board '" + spec + "': a ChArUco board needs at least 3x3 squares");
      if (!(b.marker_m > 0 && b.marker_m < b.square_m))
        throw Error("board '" + spec + "': the marker must be smaller than the square");
    } else {
      throw Error("board '" + spec + "': " + syntax);
    }
  } catch (const std::logic_error&) {  // stoi/stod out of range
    throw Error("board '" + spec + "': " + syntax);
  }
  if (!(b.square_m > 0 && b.square_m < 10))
    throw Error("board '" + spec + "': square size must be in metres (0 < size < 10)");
  return b;
}

std::string BoardSpec::describe() const {
  if (kind == Kind::kChessboard)
    return fmt::format("checkerboard {}x{} inner corners ({} corners), {:g} mm squares", cols, rows,
                       cornerCount(), square_m * 1e3);
  return fmt::format(
      "ChArUco {}x{} squares ({} inner corners), {:g} mm squares, {:g} mm {} markers", cols, rows,
      cornerCount(), square_m * 1e3, marker_m * 1e3, dictionary);
}

cv::Point3d BoardSpec::corner(int id) const {
  const int nx = innerCornersX();
  return {(id % nx) * square_m, (id / nx) * square_m, 0.0};
}

bool BoardSpec::orientationAmbiguous() const {
  return kind == Kind::kChessboard && (cols % 2) == (rows % 2);
}

BoardDetection detectBoard(const BoardSpec& board, const cv::Mat& image,
                           const DetectOptions& options) {
  const cv::Mat gray = toGray(image);
  return board.kind == BoardSpec::Kind::kChessboard ? detectChessboard(board, gray, options)
                                                    : detectCharuco(board, gray, options);
}

// ---------------------------------------------------------------------------------------
// Outline -> all corners.

namespace {

Eigen::Vector2d normalisedOf(const Camera& cam, const cv::Point2d& pixel) {
  return cam.undistort({(pixel.x - cam.cx) / cam.fx, (pixel.y - cam.cy) / cam.fy});
}

cv::Point2d pixelOf(const Camera& cam, const cv::Point2d& normalised) {
  const Eigen::Vector2d d = cam.distort({normalised.x, normalised.y});
  return {cam.fx * d.x() + cam.cx, cam.fy * d.y() + cam.cy};
}

// The board resampled fronto-parallel: rectified pixel (a, b) shows board point
// (a / ppu - 1, b / ppu - 1) in corner-grid units, mapped through the homography H (grid
// units -> undistorted normalised coordinates) and the lens distortion.
struct Rectification {
  double ppu = 0;  // rectified pixels per square
  cv::Mat H;       // 3x3, CV_64F
  cv::Mat image;

  cv::Point2d gridOf(const cv::Point2f& rect) const { return {rect.x / ppu - 1, rect.y / ppu - 1}; }
  cv::Point2f rectOf(double gx, double gy) const {
    return {float((gx + 1) * ppu), float((gy + 1) * ppu)};
  }
  cv::Point2d normalisedOfGrid(const cv::Point2d& g) const {
    std::vector<cv::Point2d> in{g}, out;
    cv::perspectiveTransform(in, out, H);
    return out[0];
  }
};

Rectification rectify(const cv::Mat& gray, const Camera& cam, const cv::Mat& H, int nx, int ny,
                      double ppu) {
  Rectification r;
  r.ppu = ppu;
  r.H = H;
  const int w = int(std::lround((nx + 1) * ppu)) + 1, h = int(std::lround((ny + 1) * ppu)) + 1;
  cv::Mat map_x(h, w, CV_32F), map_y(h, w, CV_32F);
  for (int b = 0; b < h; ++b)
    for (int a = 0; a < w; ++a) {
      const cv::Point2d p = pixelOf(cam, r.normalisedOfGrid(r.gridOf(cv::Point2f(a, b))));
      map_x.at<float>(b, a) = float(p.x);
      map_y.at<float>(b, a) = float(p.y);
    }
  cv::remap(gray, r.image, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_REPLICATE);
  return r;
}

}  // namespace

BoardDetection refineBoardFromOutline(const BoardSpec& board, const Camera& cam,
                                      const cv::Mat& image, const BoardOutline& outline) {
  if (board.kind != BoardSpec::Kind::kChessboard)
    throw Error("corners from an outline need a checkerboard, not " + board.describe());
  const cv::Mat gray = toGray(image);
  const int nx = board.innerCornersX(), ny = board.innerCornersY();
  for (const cv::Point2d& p : outline)
    if (!(p.x >= 0 && p.y >= 0 && p.x < gray.cols && p.y < gray.rows))
      throw Error(fmt::format("camera '{}': outline corner ({}, {}) lies outside the {}x{} image",
                              cam.name, p.x, p.y, gray.cols, gray.rows));
  const std::vector<cv::Point2f> grid_outline{
      {0, 0}, {float(nx - 1), 0}, {float(nx - 1), float(ny - 1)}, {0, float(ny - 1)}};
  std::vector<cv::Point2f> normalised_outline;
  for (const cv::Point2d& p : outline) {
    const Eigen::Vector2d n = normalisedOf(cam, p);
    normalised_outline.emplace_back(float(n.x()), float(n.y()));
  }
  double twice_area = 0;  // shoelace formula
  for (int k = 0; k < 4; ++k) twice_area += outline[k].cross(outline[(k + 1) % 4]);
  if (std::abs(twice_area) / 2 < 16)
    throw Error("camera '" + cam.name + "': the four outline corners enclose no area");
  // Seen from its front (the side a board frame with Z away from the camera faces), the
  // outline (0,0) -> (cols-1,0) -> ... runs clockwise on the image. Anticlockwise means a
  // mirrored labelling, whose pose would put the camera behind the board.
  if (twice_area < 0)
    throw Error(fmt::format(
        "camera '{}': the outline corners run anticlockwise on the image (a mirrored board); "
        "give them clockwise: (0,0), ({},0), ({},{}), (0,{})",
        cam.name, nx - 1, nx - 1, ny - 1, ny - 1));
  cv::Mat H = cv::getPerspectiveTransform(grid_outline, normalised_outline);
  H.convertTo(H, CV_64F);
  // Enough rectified pixels per square that no detail of the source image is lost along
  // the board's least foreshortened direction.
  double longest_square = 0;
  for (int i = 0; i < 4; ++i) {
    const int steps = (i % 2 == 0) ? nx - 1 : ny - 1;
    longest_square = std::max(longest_square, cv::norm(outline[i] - outline[(i + 1) % 4]) / steps);
  }
  const double ppu = std::clamp(2.0 * longest_square, 20.0, 48.0);
  // In the rectified image every square is ppu wide and the only edges within 0.6 squares
  // of a corner are the two lines through it, so the window can take in most of the four
  // squares around the corner: on the blurred, grazing views of utrecht4 this halves the
  // residual of a 0.4-square window (0.35 against 0.7-0.9 px) and stays clear of the next
  // grid lines (at 1 square) with room for blur.
  const int half_window = int(std::lround(0.6 * ppu));
  const cv::Size rectified_window(half_window, half_window);

  std::vector<cv::Point2f> grid(nx * ny);
  for (int id = 0; id < nx * ny; ++id) grid[id] = {float(id % nx), float(id / nx)};
  // Three passes, each in a board image rectified through the latest homography: the first
  // starts from the user's four corners, the later ones from the homography re-fitted to
  // all refined corners (closer to the truth, so the refinement cannot slip).
  std::vector<cv::Point2d> normalised(nx * ny);
  for (int pass = 0; pass < 3; ++pass) {
    const Rectification r = rectify(gray, cam, H, nx, ny, ppu);
    std::vector<cv::Point2f> start;
    for (const cv::Point2f& g : grid) start.push_back(r.rectOf(g.x, g.y));
    std::vector<cv::Point2f> rect_corners = start;
    cv::cornerSubPix(r.image, rect_corners, rectified_window, {-1, -1},
                     {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 60, 0.001});
    std::vector<cv::Point2f> for_homography;
    double worst_shift = 0;
    for (int id = 0; id < nx * ny; ++id) {
      const cv::Point2d g = r.gridOf(rect_corners[id]);
      worst_shift = std::max(worst_shift, cv::norm(g - cv::Point2d(grid[id])));
      normalised[id] = r.normalisedOfGrid(g);
      for_homography.emplace_back(float(normalised[id].x), float(normalised[id].y));
    }
    if (worst_shift > 0.45)
      throw Error(fmt::format(
          "camera '{}': the outline does not match the board ({}): a corner moved {:.2f} "
          "squares while refining; give the four outer INNER corners in the order "
          "(0,0), ({},0), ({},{}), (0,{})",
          cam.name, board.describe(), worst_shift, nx - 1, nx - 1, ny - 1, ny - 1));
    H = cv::findHomography(grid, for_homography, 0);
  }
  BoardDetection d;
  for (int id = 0; id < nx * ny; ++id) {
    const cv::Point2d p = pixelOf(cam, normalised[id]);
    d.pixels.emplace_back(float(p.x), float(p.y));
    d.ids.push_back(id);
  }
  return d;
}

// ---------------------------------------------------------------------------------------
// Poses.

BoardPose solveBoardPose(const BoardSpec& board, const Camera& intrinsics,
                         const BoardDetection& detection) {
  if (detection.pixels.size() < 4)
    throw Error(fmt::format("camera '{}': {} board corners, a pose needs at least 4",
                            intrinsics.name, detection.pixels.size()));
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (std::size_t i = 0; i < detection.pixels.size(); ++i) {
    object.push_back(board.corner(detection.ids[i]));
    image.emplace_back(detection.pixels[i]);
  }
  const cv::Mat K = internal::cameraMatrix(intrinsics), dist = internal::distortion(intrinsics);
  cv::Mat rvec, tvec;
  // IPPE gives the planar pose in closed form; Levenberg-Marquardt then minimises the
  // reprojection error through the full distortion model.
  cv::solvePnP(object, image, K, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE);
  cv::solvePnPRefineLM(object, image, K, dist, rvec, tvec);
  BoardPose pose;
  pose.camera = internal::withPose(intrinsics, rvec, tvec);
  pose.corners = int(object.size());
  pose.rms_px = boardReprojectionRms(board, pose.camera, detection);
  // The same residual on the board plane: each corner's ray meets z = 0 at some point,
  // compared with where the corner is.
  double sum_sq = 0;
  const Eigen::Vector3d centre = pose.camera.centre();
  for (std::size_t i = 0; i < object.size(); ++i) {
    const Eigen::Vector3d ray = pose.camera.rayDirection({image[i].x, image[i].y});
    const double s = -centre.z() / ray.z();
    const Eigen::Vector3d hit = centre + s * ray;
    sum_sq += (hit - Eigen::Vector3d(object[i].x, object[i].y, 0)).squaredNorm();
  }
  pose.rms_mm_at_board = std::sqrt(sum_sq / object.size()) * 1e3;
  return pose;
}

double boardReprojectionRms(const BoardSpec& board, const Camera& camera,
                            const BoardDetection& detection) {
  double sum_sq = 0;
  for (std::size_t i = 0; i < detection.pixels.size(); ++i) {
    const cv::Point3d c = board.corner(detection.ids[i]);
    const auto p = camera.project({c.x, c.y, c.z});
    if (!p) return std::numeric_limits<double>::infinity();
    sum_sq += (*p - Eigen::Vector2d(detection.pixels[i].x, detection.pixels[i].y)).squaredNorm();
  }
  return detection.pixels.empty() ? 0 : std::sqrt(sum_sq / detection.pixels.size());
}

BoardDetection orientLikePrior(const BoardSpec& board, const Camera& prior,
                               const BoardDetection& detection) {
  if (!board.orientationAmbiguous()) return detection;
  const int nx = board.innerCornersX(), ny = board.innerCornersY();
  // Relabellings that keep the board's face: the identity, the half turn and, for a square
  // grid, the quarter turns. id = x + y nx.
  std::vector<std::function<int(int, int)>> relabel{
      [&](int x, int y) { return x + y * nx; },
      [&](int x, int y) { return (nx - 1 - x) + (ny - 1 - y) * nx; }};
  if (nx == ny) {
    relabel.push_back([&](int x, int y) { return y + (nx - 1 - x) * nx; });
    relabel.push_back([&](int x, int y) { return (nx - 1 - y) + x * nx; });
  }
  BoardDetection best = detection;
  double best_angle = 1e30;
  for (const auto& f : relabel) {
    BoardDetection candidate = detection;
    for (int& id : candidate.ids) id = f(id % nx, id / nx);
    const BoardPose pose = solveBoardPose(board, prior, candidate);
    const Eigen::Matrix3d relative = pose.camera.R * prior.R.transpose();
    const double angle = std::acos(std::clamp((relative.trace() - 1) / 2, -1.0, 1.0));
    if (angle < best_angle) {
      best_angle = angle;
      best = candidate;
    }
  }
  return best;
}

Rig boardFrameToZUp(const Rig& rig) {
  // x_world' = M x_board with M = diag(1, -1, -1) (a half turn about X), so
  // x_cam = R x_board + t = (R M) x_world' + t.
  const Eigen::Matrix3d M = Eigen::Vector3d(1, -1, -1).asDiagonal();
  Rig out = rig;
  for (Camera& c : out.cameras) c.R = c.R * M;
  return out;
}

}  // namespace hulltrack
