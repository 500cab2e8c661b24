// Extrinsics on real footage: utrecht4's floor checkerboard (8x6 inner corners, 115 mm),
// with the intrinsics of its config.xml files. OpenCV's detector finds the board in cam2
// and cam3; cam1 and cam4 see it at a grazing angle, so their four outer inner corners are
// given, as a user would read them off the image (read off frame 0 of each
// checkerboard.avi, rounded to whole pixels).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>

#include "hulltrack/background.hpp"
#include "hulltrack/calibration.hpp"
#include "hulltrack/dataset.hpp"
#include "hulltrack/dataset_reader.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/frame_source.hpp"
#include "hulltrack/hull.hpp"
#include "hulltrack/rig.hpp"
#include "test_support.hpp"

namespace hulltrack {
namespace {

const BoardOutline kCam1Outline{{{357, 302}, {428, 321}, {387, 340}, {313, 317}}};
const BoardOutline kCam4Outline{{{232, 350}, {297, 331}, {343, 343}, {278, 367}}};

std::filesystem::path utrecht() { return test::dataRoot() / "utrecht4"; }

Rig configRig() {
  Rig rig;
  for (int i = 1; i <= 4; ++i) {
    const std::string name = "cam" + std::to_string(i);
    rig.cameras.push_back(loadUtrechtCamera(utrecht() / name / "config.xml", name, 644, 486));
  }
  return rig;
}

cv::Mat boardImage(const std::string& camera) {
  auto source = FrameSource::open((utrecht() / camera / "checkerboard.avi").string());
  return meanFrame(*source, 10);
}

// The rig `hulltrack calibrate extrinsics` recovers: config.xml's intrinsics, every pose
// from the floor board (cam1 and cam4 from their given outlines).
ExtrinsicsResult recoverRig(const Rig& config) {
  const BoardSpec board = BoardSpec::parse("chess:8x6:0.115");
  std::vector<ExtrinsicsView> views;
  for (const Camera& c : config.cameras) views.push_back({c.name, boardImage(c.name), {}});
  views[0].outline = kCam1Outline;
  views[3].outline = kCam4Outline;
  return calibrateExtrinsics(board, config, views);
}

// One rig's hull on fixed masks: per camera the hull's projection (each voxel's cube
// footprint) and the image of the carvable volume.
struct Carved {
  std::vector<cv::Mat> projected, footprint;
  std::size_t voxels = 0;
  double top_z = 0;  // the hull's highest voxel centre (the most negative z: Z points down)
};

Carved carve(const Rig& rig, const VoxelGrid& grid, const std::vector<cv::Mat>& masks) {
  const VoxelLut lut(rig, grid);
  VoxelList hull;
  carveHull(lut, masks, hull);
  Carved out;
  out.voxels = hull.size();
  for (const Eigen::Vector3f& p : hull.positions) out.top_z = std::min(out.top_z, double(p.z()));
  for (const Camera& cam : rig.cameras) {
    out.projected.push_back(projectHull(hull, grid.voxel_size, cam));
    out.footprint.push_back(volumeFootprint(lut, cam));
  }
  return out;
}

// Silhouette/hull IoU per camera, three ways: inside the image of the rig's own volume
// (what `hulltrack hull` reports as "iou"), inside the part of the image both rigs'
// volumes cover (the very same silhouette pixels for both), and over the whole image
// ("iou_full_image").
enum Figure { kOwnVolume, kCommonVolume, kWholeImage, kFigures };
const char* const kFigureNames[kFigures] = {"own volume", "common volume", "whole image"};

double figure(Figure which, const Carved& carved, const Carved& other,
              const std::vector<cv::Mat>& masks, std::size_t c) {
  switch (which) {
    case kOwnVolume:
      return maskIoU(carved.projected[c], masks[c] & carved.footprint[c]);
    case kCommonVolume: {
      const cv::Mat common = carved.footprint[c] & other.footprint[c];
      return maskIoU(carved.projected[c] & common, masks[c] & common);
    }
    default:
      return maskIoU(carved.projected[c], masks[c]);
  }
}

// Mean and standard error of the mean.
struct Estimate {
  double mean = 0, error = 0;
};
Estimate estimate(const std::vector<double>& samples) {
  double sum = 0, sum_sq = 0;
  for (double s : samples) sum += s, sum_sq += s * s;
  const double n = double(samples.size());
  Estimate e;
  e.mean = sum / n;
  e.error = std::sqrt(std::max(0.0, sum_sq / n - e.mean * e.mean) / (n - 1));
  return e;
}

TEST(CalibUtrecht, ExtrinsicsReprojectUnderOnePixelInEveryCamera) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Rig config = configRig();
  const ExtrinsicsResult result = recoverRig(config);
  ASSERT_EQ(result.cameras.size(), 4u);
  EXPECT_EQ(result.cameras[1].method, "detected");
  EXPECT_EQ(result.cameras[2].method, "detected");
  for (const CameraExtrinsics& c : result.cameras) {
    SCOPED_TRACE(c.pose.camera.name);
    EXPECT_EQ(c.pose.corners, 48);
    EXPECT_LT(c.pose.rms_px, 1.0);
    // config.xml's own rig is 6-10 px off on the same corners: ours must be far better.
    EXPECT_GT(c.prior_rms_px, 4.0);
    EXPECT_LT(c.pose.rms_px, c.prior_rms_px / 4);
    // Same board frame as config.xml (origin and axes, not a half-turned board): the
    // orientations agree to a few degrees and the cameras stay above the floor (Z down).
    const Camera& prior = config.cameras[config.indexOf(c.pose.camera.name)];
    EXPECT_LT(Eigen::AngleAxisd(c.pose.camera.R * prior.R.transpose()).angle() * 180 / M_PI, 5.0);
    EXPECT_LT(c.pose.camera.centre().z(), -1.0);
  }
  EXPECT_TRUE(result.warnings.empty()) << result.warnings.front();
}

TEST(CalibUtrecht, OutlineRefinementAgreesWithTheDetector) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  // Where the detector works (cam2), an outline 1-2 px off refines to the detector's
  // corners: the refinement measures the corners and does not just follow the outline.
  const BoardSpec board = BoardSpec::parse("chess:8x6:0.115");
  const Rig config = configRig();
  const Camera& cam2 = config.cameras[1];
  const cv::Mat image = boardImage("cam2");
  const BoardDetection detected = orientLikePrior(board, cam2, detectBoard(board, image));
  ASSERT_TRUE(detected.found());
  const BoardOutline rough{{{detected.pixels[0].x + 1.5, detected.pixels[0].y - 1.0},
                            {detected.pixels[7].x - 1.2, detected.pixels[7].y + 1.2},
                            {detected.pixels[47].x + 0.8, detected.pixels[47].y + 1.4},
                            {detected.pixels[40].x - 1.5, detected.pixels[40].y - 0.6}}};
  const BoardDetection refined = refineBoardFromOutline(board, cam2, image, rough);
  double sum_sq = 0;
  for (int i = 0; i < 48; ++i)
    sum_sq += std::pow(cv::norm(refined.pixels[i] - detected.pixels[i]), 2);
  EXPECT_LT(std::sqrt(sum_sq / 48), 0.4);
}

TEST(CalibUtrecht, CommandLineWritesAZUpRig) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const auto dir = test::tempDir();
  saveRig(configRig(), dir / "config_rig.yml");
  const auto u = utrecht();
  std::string out;
  const int rc = test::runCli("calibrate extrinsics --board chess:8x6:0.115 --rig " +
                                  (dir / "config_rig.yml").string() +
                                  " --input cam1=" + (u / "cam1" / "checkerboard.avi").string() +
                                  " --input cam4=" + (u / "cam4" / "checkerboard.avi").string() +
                                  " --corners cam1=357,302,428,321,387,340,313,317"
                                  " --corners cam4=232,350,297,331,343,343,278,367 --z-up --out " +
                                  (dir / "rig.toml").string(),
                              &out);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("RMS mm@board"), std::string::npos) << out;
  EXPECT_NE(out.find("given corners"), std::string::npos) << out;
  // cam2 and cam3 had no view: said so, and their poses are config.xml's.
  EXPECT_NE(out.find("camera 'cam2': no view given"), std::string::npos) << out;
  const Rig rig = loadCalibrationToml(dir / "rig.toml");
  ASSERT_EQ(rig.size(), 4u);
  EXPECT_GT(rig.cameras[0].centre().z(), 1.0);  // Z up: cameras above the floor
  EXPECT_GT(rig.cameras[3].centre().z(), 1.0);
}

TEST(CalibUtrecht, DatasetManifestLoadsAsItsRig) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  // `--rig tests/data/utrecht4.json` (or `calibrate convert --from` it): the dataset's rig.
  const auto out = test::tempDir() / "config_rig.yml";
  std::string log;
  ASSERT_EQ(test::runCli(std::string("calibrate convert --from ") + HULLTRACK_SOURCE_DIR +
                             "/tests/data/utrecht4.json --to " + out.string(),
                         &log),
            0)
      << log;
  const Rig loaded = loadRig(out), config = configRig();
  ASSERT_EQ(loaded.size(), 4u);
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_EQ(loaded.cameras[c].name, config.cameras[c].name);
    EXPECT_LT((loaded.cameras[c].R - config.cameras[c].R).norm(), 1e-9);
    EXPECT_LT((loaded.cameras[c].t - config.cameras[c].t).norm(), 1e-9);
    EXPECT_NEAR(loaded.cameras[c].fx, config.cameras[c].fx, 1e-9);
  }
}

TEST(CalibUtrecht, BadOutlineIsRefused) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const BoardSpec board = BoardSpec::parse("chess:8x6:0.115");
  const Rig config = configRig();
  // The outline of cam1 given in the wrong order (a mirrored board).
  const BoardOutline mirrored{kCam1Outline[1], kCam1Outline[0], kCam1Outline[3], kCam1Outline[2]};
  EXPECT_THROW(refineBoardFromOutline(board, config.cameras[0], boardImage("cam1"), mirrored),
               Error);
}

// Why config.xml's cameras sit 1.7-2.1 m above the floor and the recovered ones 1.35-1.45 m:
// config.xml's world is not the 115 mm board's. The board's detected corners, traced back through
// config.xml's cameras onto its floor plane, lie on a grid of about 145 mm x 159 mm, not
// 115 mm x 115 mm, in all four cameras alike: config.xml's world is stretched 1.26 times
// along X and 1.38 times along Y, and its cameras stand correspondingly farther out and
// higher. The board itself has square cells: a pose fitted with cells 10% longer along
// either axis reprojects worse in every camera.
TEST(CalibUtrecht, ConfigXmlWorldIsStretched) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const BoardSpec board = BoardSpec::parse("chess:8x6:0.115");
  const Rig config = configRig();
  std::vector<BoardDetection> seen;
  for (const Camera& cam : config.cameras) {
    const cv::Mat image = boardImage(cam.name);
    seen.push_back(cam.name == "cam1"   ? refineBoardFromOutline(board, cam, image, kCam1Outline)
                   : cam.name == "cam4" ? refineBoardFromOutline(board, cam, image, kCam4Outline)
                                        : orientLikePrior(board, cam, detectBoard(board, image)));
    ASSERT_EQ(seen.back().pixels.size(), 48u) << cam.name;
  }
  for (std::size_t c = 0; c < config.size(); ++c) {
    SCOPED_TRACE(config.cameras[c].name);
    // Least squares: config-world (x, y) = [gx gy 1] * X, grid coordinates in squares.
    Eigen::MatrixXd A(board.cornerCount(), 3), B(board.cornerCount(), 2);
    for (int id = 0; id < board.cornerCount(); ++id) {
      const cv::Point3d p = board.corner(id);
      const Eigen::Vector2d pixel(seen[c].pixels[id].x, seen[c].pixels[id].y);
      const Eigen::Vector3d centre = config.cameras[c].centre();
      const Eigen::Vector3d ray = config.cameras[c].rayDirection(pixel);
      const Eigen::Vector3d on_floor = centre - centre.z() / ray.z() * ray;
      A.row(id) << p.x / board.square_m, p.y / board.square_m, 1;
      B.row(id) << on_floor.x(), on_floor.y();
    }
    const Eigen::MatrixXd X = A.colPivHouseholderQr().solve(B);
    // Row k of X: where one square along grid axis k takes a point in config.xml's world.
    const double along_x = X.row(0).norm(), along_y = X.row(1).norm();
    std::printf("%s: config.xml puts the 115 mm squares at %.1f mm x %.1f mm\n",
                config.cameras[c].name.c_str(), along_x * 1e3, along_y * 1e3);
    EXPECT_NEAR(along_x / board.square_m, 1.26, 0.05);
    EXPECT_NEAR(along_y / board.square_m, 1.38, 0.05);

    // Reprojection RMS of a pose fitted to the detected corners with board cells
    // y_over_x times as long along Y as along X.
    const Camera& cam = config.cameras[c];
    const auto rmsWithCells = [&](double y_over_x) {
      std::vector<cv::Point3d> object;
      std::vector<cv::Point2d> image;
      for (int id = 0; id < board.cornerCount(); ++id) {
        const cv::Point3d p = board.corner(id);
        object.emplace_back(p.x, p.y * y_over_x, 0);
        image.emplace_back(seen[c].pixels[id]);
      }
      const cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
      const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(cam.distortion.data()));
      cv::Mat rvec, tvec;
      cv::solvePnP(object, image, K, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE);
      cv::solvePnPRefineLM(object, image, K, dist, rvec, tvec);
      std::vector<cv::Point2d> projected;
      cv::projectPoints(object, rvec, tvec, K, dist, projected);
      return cv::norm(projected, image, cv::NORM_L2) / std::sqrt(double(object.size()));
    };
    EXPECT_LT(rmsWithCells(1.0), rmsWithCells(1.1));
    EXPECT_LT(rmsWithCells(1.0), rmsWithCells(1.0 / 1.1));
  }
}

// The real-data bar: the recovered rig carves the seated person at least as well
// as config.xml's rig, on the same masks (frame 0, background subtraction and cleanup as
// the sensor runs them, on the whole image; the masks do not depend on the rig).
//
// The two rigs do not share a scale: config.xml's world is stretched about 1.3 times
// (ConfigXmlWorldIsStretched), so the manifest's box and one-inch voxels in config.xml's
// numbers are a smaller piece of the room, cut finer, than the same numbers in the
// recovered, metric world. Both worlds have their origin at the board's first inner
// corner and axes along it (orientations agree to 3 degrees), so the recovered rig gets
// the manifest's grid scaled about that origin by the ratio of the two rigs' sizes (the
// scale of the similarity taking config.xml's camera centres onto the recovered ones,
// Umeyama): the same region of the room, cut as finely.
//
// Where a grid's voxel boundaries fall moves a camera's IoU by up to 0.008, so each figure
// is the mean over the eight grid offsets {0, 1/2}^3 of a voxel, and "at least as well"
// means, per camera, no lower than twice the standard error of the difference of those
// means (0.001-0.003), and higher in the mean over the cameras.
TEST(CalibUtrecht, RecoveredRigCarvesAtLeastAsWellAsConfigXml) {
  HULLTRACK_SKIP_WITHOUT_DATA();
  const Dataset dataset =
      loadDataset(std::filesystem::path(HULLTRACK_SOURCE_DIR) / "tests/data/utrecht4.json");
  const Rig& config = dataset.rig;
  const Rig recovered = recoverRig(config).rig;
  const VoxelGrid config_grid =
      VoxelGrid::fromBox(*dataset.volume_min, *dataset.volume_max, kOneInch);

  std::vector<cv::Mat> masks;
  {
    DatasetReader reader(dataset);
    std::vector<cv::Mat> frames;
    ASSERT_TRUE(reader.read(0, frames));
    for (std::size_t c = 0; c < config.size(); ++c) {
      BackgroundModel model;
      model.learn(reader.emptyScene(c, 0));
      cv::Mat mask;
      model.classify(frames[c], mask);
      cleanupSilhouette(mask);
      masks.push_back(mask);
    }
  }

  Eigen::Matrix3Xd from(3, config.size()), to(3, config.size());
  for (std::size_t c = 0; c < config.size(); ++c) {
    from.col(c) = config.cameras[c].centre();
    to.col(c) = recovered.cameras[c].centre();
  }
  const double scale = Eigen::umeyama(from, to, true).block<3, 3>(0, 0).col(0).norm();
  EXPECT_NEAR(scale, 0.78, 0.03);
  const VoxelGrid recovered_grid = VoxelGrid::fromBox(
      scale * *dataset.volume_min, scale * *dataset.volume_max, scale * kOneInch);

  // samples[rig][figure][camera]: one value per grid offset; rig 0 = config.xml,
  // 1 = recovered, 2 = recovered on the manifest's numbers taken literally (a box 1.28
  // times larger and voxels 1.28 times coarser than config.xml's, in the room; printed only).
  constexpr int kPhases = 8;
  const std::size_t n = config.size();
  std::vector<std::vector<std::vector<std::vector<double>>>> samples(
      3,
      std::vector<std::vector<std::vector<double>>>(kFigures, std::vector<std::vector<double>>(n)));
  double top_z[2] = {0, 0};
  for (int k = 0; k < kPhases; ++k) {
    const Eigen::Vector3d offset(k & 1, (k >> 1) & 1, (k >> 2) & 1);
    VoxelGrid theirs_grid = config_grid, ours_grid = recovered_grid;
    theirs_grid.origin += 0.5 * theirs_grid.voxel_size * offset;
    ours_grid.origin += 0.5 * ours_grid.voxel_size * offset;
    const Carved theirs = carve(config, theirs_grid, masks);
    const Carved ours = carve(recovered, ours_grid, masks);
    const Carved literal = carve(recovered, theirs_grid, masks);
    top_z[0] += theirs.top_z / kPhases;
    top_z[1] += ours.top_z / kPhases;
    for (int f = 0; f < kFigures; ++f)
      for (std::size_t c = 0; c < n; ++c) {
        samples[0][f][c].push_back(figure(Figure(f), theirs, ours, masks, c));
        samples[1][f][c].push_back(figure(Figure(f), ours, theirs, masks, c));
        samples[2][f][c].push_back(figure(Figure(f), literal, theirs, masks, c));
      }
  }
  std::printf("scale config.xml -> recovered %.3f; recovered grid %dx%dx%d of %.4f m\n", scale,
              recovered_grid.nx, recovered_grid.ny, recovered_grid.nz, recovered_grid.voxel_size);
  for (int f = 0; f < kFigures; ++f) {
    double sum_theirs = 0, sum_ours = 0;
    for (std::size_t c = 0; c < n; ++c) {
      SCOPED_TRACE(config.cameras[c].name + ", " + kFigureNames[f]);
      const Estimate theirs = estimate(samples[0][f][c]), ours = estimate(samples[1][f][c]);
      const double error = std::hypot(theirs.error, ours.error);
      std::printf("%s IoU, %s: config.xml %.3f, recovered %.3f (+-%.4f)",
                  config.cameras[c].name.c_str(), kFigureNames[f], theirs.mean, ours.mean, error);
      if (f != kCommonVolume)
        std::printf(" (manifest grid taken literally: %.3f)", estimate(samples[2][f][c]).mean);
      std::printf("\n");
      // Per camera on the same silhouette pixels (the common volume, the whole image). Each
      // rig's own volume covers slightly different pixels (in cam2 config.xml's 5% more), so
      // there only the mean over the cameras is held to the bar.
      if (f != kOwnVolume) EXPECT_GE(ours.mean, theirs.mean - 2 * error);
      sum_theirs += theirs.mean;
      sum_ours += ours.mean;
    }
    std::printf("mean IoU, %s: config.xml %.3f, recovered %.3f\n", kFigureNames[f], sum_theirs / n,
                sum_ours / n);
    EXPECT_GT(sum_ours, sum_theirs) << kFigureNames[f];
  }
  // The seated person (horse mask included) reaches 1.4 m above the floor in the metric
  // world; config.xml's stretched world makes it 1.8 m.
  std::printf("top of the hull: config.xml %.2f m, recovered %.2f m above the floor\n", -top_z[0],
              -top_z[1]);
  EXPECT_NEAR(-top_z[1], 1.4, 0.1);
}

}  // namespace
}  // namespace hulltrack
