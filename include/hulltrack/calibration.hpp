#pragma once
// Calibration: calibration boards, intrinsics from board views, extrinsics from one board
// on the floor seen by every camera, and the calibration file formats other tools use.
//
// Conventions: as camera.hpp (x_cam = R x_world + t, metres, pixel (0,0) = centre of the
// top-left pixel). A board's own frame has its origin at the first inner corner, X along
// the board's columns, Y along its rows and Z = X x Y; a board lying face up on the floor
// therefore has Z pointing DOWN (as the utrecht4 data set's config.xml files use).
// boardFrameToZUp() turns a rig in such a board frame into a Z-up world on the floor.
#include <array>
#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hulltrack/camera.hpp"
#include "hulltrack/frame_source.hpp"
#include "hulltrack/rig.hpp"

namespace hulltrack {

// ---------------------------------------------------------------------------------------
// Boards

// A calibration board, parsed from
//   "chess:COLSxROWS:SQUARE_M"                       checkerboard, COLS x ROWS INNER corners
//   "charuco:COLSxROWS:SQUARE_M:MARKER_M[:DICT]"     ChArUco, COLS x ROWS SQUARES,
//                                                     DICT = 4x4_50 (default) .. 7x7_1000
// Sizes in metres.
struct BoardSpec {
  enum class Kind { kChessboard, kCharuco };
  Kind kind = Kind::kChessboard;
  int cols = 0;            // inner corners along X (chess) / squares along X (ChArUco)
  int rows = 0;            // inner corners along Y (chess) / squares along Y (ChArUco)
  double square_m = 0;     // square side
  double marker_m = 0;     // ChArUco marker side
  std::string dictionary;  // ChArUco dictionary name, e.g. "4x4_50"

  // Throws hulltrack::Error quoting the spec and the expected syntax.
  static BoardSpec parse(const std::string& spec);
  std::string describe() const;  // e.g. "checkerboard 8x6 inner corners, 115 mm squares"
  int innerCornersX() const { return kind == Kind::kChessboard ? cols : cols - 1; }
  int innerCornersY() const { return kind == Kind::kChessboard ? rows : rows - 1; }
  int cornerCount() const { return innerCornersX() * innerCornersY(); }
  // Board-frame position (metres, z = 0) of inner corner `id` = x + y * innerCornersX().
  cv::Point3d corner(int id) const;
  // A checkerboard whose inner-corner counts have equal parity looks the same after a
  // half turn (and after a quarter turn when square), so its orientation is ambiguous.
  bool orientationAmbiguous() const;
};

// Inner corners found in one image, in full-resolution pixels. `ids` index
// BoardSpec::corner(); a checkerboard detection has all corners, ids 0..count-1 in order.
struct BoardDetection {
  std::vector<cv::Point2f> pixels;
  std::vector<int> ids;
  bool found() const { return !pixels.empty(); }
};

struct DetectOptions {
  // The first search runs on a copy scaled so its longer side is at most this many pixels
  // (0 = never downscale); corners are always refined at full resolution.
  int detect_max_side = 800;
  // When the first search fails on a downscaled copy, search the full-resolution image.
  bool full_resolution_retry = true;
  // Small, blurry boards are found more often on an enlarged image: when nothing is found
  // otherwise, the image is enlarged by this factor and searched again (1 = no such try).
  double upscale_retry = 2.0;
  // After OpenCV's classic detector fails, try its sector-based one
  // (findChessboardCornersSB), which finds blurred and foreshortened boards the classic one
  // misses but costs 0.1-1 s per image.
  bool sector_based = true;
  // Fewest ChArUco corners that make a usable view.
  int min_charuco_corners = 6;
};

// Finds the board in a grey or BGR image; empty detection when it is not there.
BoardDetection detectBoard(const BoardSpec& board, const cv::Mat& image,
                           const DetectOptions& options = {});

// ---------------------------------------------------------------------------------------
// Intrinsics

struct IntrinsicsOptions {
  int max_views = 40;  // views handed to cv::calibrateCamera, picked for spread
  // Then refine the intrinsics jointly over every usable view (not only max_views):
  // cv::calibrateCamera's cost grows faster than the square of the view count (100 views:
  // 10-20 s), this refinement's linearly (150 views: well under a second), and the
  // focal-length error shrinks as 1/sqrt(views) (0.04% at 40 views of 0.1 px noise,
  // 0.02% at 150: 1.7 mm against 0.8 mm of depth at 4 m).
  bool refine_all_views = true;
  int min_views = 6;        // fewer usable views than this is an error
  int frame_step = 0;       // examine every n-th frame; 0 = about 150 frames in all
  double max_rms_px = 1.0;  // a larger RMS reprojection error is reported as a warning
  // Many frames, so the fast searches only: a half-size first search, no enlarged or
  // sector-based one (0.1-1 s per frame; the views they would add are the small, blurred
  // ones that teach the calibration least).
  DetectOptions detect{.detect_max_side = 400, .upscale_retry = 1.0, .sector_based = false};
  // Called after each examined frame with (frames examined, frames to examine, views found).
  std::function<void(int, int, int)> progress;
};

struct IntrinsicsResult {
  Camera camera;      // intrinsics and 5-coefficient distortion; R = I, t = 0
  double rms_px = 0;  // RMS reprojection error over the views used
  int frames_examined = 0;
  int views_found = 0;                // frames in which the board was found
  int views_used = 0;                 // views in the final solution (refinement included)
  std::vector<std::string> warnings;  // ambiguous board, RMS above threshold, ...
};

// Calibrates from views already detected (pixels + board-corner ids per view). Picks up to
// options.max_views well-spread views. Throws hulltrack::Error when fewer than
// options.min_views views are given.
IntrinsicsResult calibrateIntrinsics(const BoardSpec& board, cv::Size image_size,
                                     const std::vector<BoardDetection>& views,
                                     const IntrinsicsOptions& options = {});
// Detects the board in the frames of `source` and calibrates. Errors say how many corners
// were looked for, in how many frames the board was found and how many are needed.
IntrinsicsResult calibrateIntrinsics(const BoardSpec& board, FrameSource& source,
                                     const std::string& camera_name,
                                     const IntrinsicsOptions& options = {});

// ---------------------------------------------------------------------------------------
// Extrinsics: one board seen by every camera; the world is the board's frame.

// The four outer inner corners of a checkerboard as a user reads them off an image, in
// pixels, in the order: corner (0,0) = the board frame's origin, (cols-1, 0), (cols-1,
// rows-1), (0, rows-1).
using BoardOutline = std::array<cv::Point2d, 4>;

// All inner corners of a checkerboard from its outline: the homography of the four given
// corners (in undistorted image coordinates, so the lens distortion is handled) predicts
// every corner; the board is resampled fronto-parallel through camera model and
// homography, corners are refined there, the homography re-fitted to all of them and the
// refinement repeated. Pixels come back in full-image coordinates, ids 0..count-1.
// Throws hulltrack::Error when the outline is degenerate or leaves the image.
BoardDetection refineBoardFromOutline(const BoardSpec& board, const Camera& intrinsics,
                                      const cv::Mat& image, const BoardOutline& outline);

struct BoardPose {
  Camera camera;               // the input intrinsics with R, t of the board frame
  double rms_px = 0;           // RMS reprojection error of the board corners
  double rms_mm_at_board = 0;  // the same error as a distance on the board plane (mm)
  int corners = 0;
};

// Camera pose in the board frame from detected corners (cv::solvePnP, iterative, on
// undistorted points). Throws hulltrack::Error for fewer than 4 corners.
BoardPose solveBoardPose(const BoardSpec& board, const Camera& intrinsics,
                         const BoardDetection& detection);

// Reprojection of the board corners through `camera` against detected pixels: RMS in px.
double boardReprojectionRms(const BoardSpec& board, const Camera& camera,
                            const BoardDetection& detection);

// For a board whose orientation is ambiguous: of the equivalent relabellings of the
// detected corners (half turn; quarter turns for square boards), the one whose pose
// lies nearest (smallest rotation angle) to `prior`'s. Returns the detection unchanged
// for an unambiguous board.
BoardDetection orientLikePrior(const BoardSpec& board, const Camera& prior,
                               const BoardDetection& detection);

// One camera's view of the floor board for calibrateExtrinsics().
struct ExtrinsicsView {
  std::string camera;                   // a camera of the rig
  cv::Mat image;                        // grey or BGR, the rig camera's image size
  std::optional<BoardOutline> outline;  // given corners: used instead of detection
};

struct ExtrinsicsOptions {
  DetectOptions detect;
  double max_rms_px = 1.0;  // a camera above this is named in a warning
};

struct CameraExtrinsics {
  BoardPose pose;
  std::string method;  // "detected" or "given corners"
  // RMS px of the same corners through the input rig's camera; NaN when it had no pose.
  double prior_rms_px = 0;
};

struct ExtrinsicsResult {
  Rig rig;                                // the input rig's intrinsics, poses in the board frame
  std::vector<CameraExtrinsics> cameras;  // in the order of the views
  std::vector<std::string> warnings;
};

// Poses of the rig's cameras in the board frame from one image per camera. The board
// must be a checkerboard or ChArUco board; a symmetric checkerboard's orientation is
// fixed by the prior rig's poses where it has them (or by given corners), and otherwise
// reported as a warning. Cameras without a view keep their input pose (with a warning).
ExtrinsicsResult calibrateExtrinsics(const BoardSpec& board, const Rig& rig,
                                     const std::vector<ExtrinsicsView>& views,
                                     const ExtrinsicsOptions& options = {});

// The mean of up to `max_frames` frames spread over a source, as 8-bit BGR: for a static
// board this averages away compression and sensor noise before corner refinement.
cv::Mat meanFrame(FrameSource& source, int max_frames);
// The same for corners: a static board detected in several frames of one camera, each
// corner the mean of its detections (only corners found in every frame are kept, in the
// first detection's order). Sensor noise is independent from frame to frame, so N frames
// leave 1/sqrt(N) of a single frame's corner noise. Throws hulltrack::Error for no
// detection.
BoardDetection meanDetection(const std::vector<BoardDetection>& frames);

// A rig in a board frame (Z down into a floor board) re-expressed in the world
// x' = (x, -y, -z): the same origin and X axis, Z up. Right-handed, metres.
Rig boardFrameToZUp(const Rig& rig);

// ---------------------------------------------------------------------------------------
// Calibration file formats. Units are stated per format and converted on read/write.

// OpenCV's calibration sample (samples/cpp/calibration.cpp) camera file: camera_matrix,
// distortion_coefficients, image_width, image_height (+ avg_reprojection_error when
// given). Intrinsics only: R, t come back as I, 0. Any FileStorage extension.
Camera loadOpenCvCamera(const std::filesystem::path& path, const std::string& name);
void saveOpenCvCamera(const Camera& camera, const std::filesystem::path& path,
                      double avg_reprojection_error = -1);

// EasyMocap intri.yml (names; K_<name>, dist_<name> 1x5; H_<name>, W_<name> image size,
// which EasyMocap's own writer may omit: then taken as 2 (cx, cy) + 1 and said so in a
// warning) and extri.yml (names; R_<name> Rodrigues 3x1, Rot_<name> 3x3, T_<name> 3x1 in
// METRES, as EasyMocap requires). Rot_ is preferred to R_ when both are present.
Rig loadEasyMocap(const std::filesystem::path& intri_yml, const std::filesystem::path& extri_yml,
                  std::vector<std::string>* warnings = nullptr);
void saveEasyMocap(const Rig& rig, const std::filesystem::path& intri_yml,
                   const std::filesystem::path& extri_yml);

// Anipose / Pose2Sim calibration.toml: one table per camera ([cam_N] or any name) with
// name, size = [width, height], matrix (3x3), distortions (k1 k2 p1 p2 [k3]),
// rotation (Rodrigues), translation; an optional [metadata] table. Pose2Sim's translation
// is in metres; Anipose's is in the unit of its board's square size (usually mm), so the
// unit is a parameter: translation_to_metres = 1 (metres) or 0.001 (millimetres).
Rig loadCalibrationToml(const std::filesystem::path& path, double translation_to_metres = 1.0);
void saveCalibrationToml(const Rig& rig, const std::filesystem::path& path,
                         double translation_to_metres = 1.0);

// Any of the formats above, chosen by `format` or, with kAuto, by the path: *.toml ->
// calibration.toml; a directory, intri.yml or extri.yml -> EasyMocap (both files in that
// directory); otherwise the file's keys decide on load ("cameras" -> rig file,
// "camera_matrix" -> OpenCV camera file named after the file's stem; a hulltrack dataset
// manifest, *.json with "hulltrack_dataset" -> the dataset's rig) and a rig file is
// written on save. An OpenCV camera file holds one camera: saving a larger rig in that
// format writes <stem>_<camera><ext> per camera.
enum class CalibrationFormat { kAuto, kRig, kOpenCvCamera, kEasyMocap, kToml };
// "auto", "rig", "opencv", "easymocap", "toml"; throws hulltrack::Error for anything else.
CalibrationFormat parseCalibrationFormat(const std::string& name);
Rig loadCalibration(const std::filesystem::path& path,
                    CalibrationFormat format = CalibrationFormat::kAuto,
                    double toml_translation_to_metres = 1.0,
                    std::vector<std::string>* warnings = nullptr);
void saveCalibration(const Rig& rig, const std::filesystem::path& path,
                     CalibrationFormat format = CalibrationFormat::kAuto,
                     double toml_translation_to_metres = 1.0);

}  // namespace hulltrack
