// `hulltrack hull DATASET --voxel SIZE --frame N --out DIR`: background learning,
// silhouettes and carving on one frame; writes masks, voxels.ply and hull.json.
#include <fmt/core.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/output.hpp"
#include "hulltrack/calibration.hpp"
#include "hulltrack/dataset_reader.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/ply.hpp"
#include "hulltrack/sensor.hpp"

namespace hulltrack::cli {
namespace {

struct HullArgs {
  std::string dataset, voxel = "one-inch", out, device, box, rig;
  int frame = 0;
  int min_cameras = 0;
  int background_frames = 0;
  bool cpu = false, force = false;
};

void runHull(const HullArgs& a) {
  OutputDir output(a.out, a.force, "hull");  // checked before any work
  Dataset dataset = loadDataset(a.dataset);
  if (!a.rig.empty()) {
    // Another calibration of the same cameras (e.g. from `hulltrack calibrate
    // extrinsics`): each dataset camera takes the camera of that name, same image size.
    const Rig rig = loadCalibration(a.rig);
    for (Camera& cam : dataset.rig.cameras) {
      const Camera& other = rig.cameras[rig.indexOf(cam.name)];
      if (other.width != cam.width || other.height != cam.height)
        throw Error(fmt::format("{}: camera '{}' is {}x{}, the dataset's images are {}x{}", a.rig,
                                cam.name, other.width, other.height, cam.width, cam.height));
      cam = other;
    }
    fmt::print("rig: {} (instead of the dataset's)\n", a.rig);
  }
  const double size = parseVoxelSize(a.voxel);
  Eigen::Vector3d lo(-1, -1, 0), hi(1, 1, 2);
  if (!a.box.empty()) {
    std::tie(lo, hi) = parseBox(a.box);
  } else if (dataset.volume_min) {
    lo = *dataset.volume_min;
    hi = *dataset.volume_max;
  } else {
    fmt::print("note: the dataset gives no volume; using the bench box [-1,1]x[-1,1]x[0,2] m\n");
  }
  const VoxelGrid grid = VoxelGrid::fromBox(lo, hi, size);
  SensorOptions options;
  options.min_cameras = a.min_cameras;
  options.restrict_to_volume = false;  // the masks are written and scored whole
  std::shared_ptr<GpuContext> gpu;
  if (!a.cpu) gpu = GpuContext::create({a.device, false});
  Sensor sensor(dataset.rig, grid, options, gpu);
  fmt::print("device: {}\ngrid: {}x{}x{} voxels of {} ({} carvable)\n", sensor.deviceName(),
             grid.nx, grid.ny, grid.nz, voxelSizeName(size), sensor.lut().candidates().size());

  DatasetReader reader(dataset);
  for (std::size_t c = 0; c < dataset.rig.size(); ++c) {
    const auto empty = reader.emptyScene(c, a.background_frames);
    sensor.learnBackground(c, empty);
    fmt::print("learnt background of {} from {} frames\n", dataset.rig.cameras[c].name,
               empty.size());
  }
  std::vector<cv::Mat> frames;
  if (!reader.read(a.frame, frames))
    throw Error(fmt::format("frame {} is past the end of the dataset's videos", a.frame));
  const SensorFrame& result = sensor.process(frames);

  const std::filesystem::path& out = output.dir();
  nlohmann::json report;
  report["dataset"] = a.dataset;
  if (!a.rig.empty()) report["rig"] = a.rig;
  report["frame"] = a.frame;
  report["device"] = sensor.deviceName();
  report["voxel_size_m"] = size;
  report["grid"] = {grid.nx, grid.ny, grid.nz};
  report["voxels"] = result.voxels.size();
  double iou_sum = 0;
  for (std::size_t c = 0; c < dataset.rig.size(); ++c) {
    const Camera& cam = dataset.rig.cameras[c];
    const auto mask_path = out / fmt::format("{}_{:06d}.png", cam.name, a.frame);
    if (!cv::imwrite(mask_path.string(), result.masks[c]))
      throw Error(mask_path.string() + ": cannot be written");
    // IoU inside the image of the capture volume (what a hull can explain), and over the
    // whole image (which also counts silhouette pixels of things outside the volume).
    const cv::Mat hull = projectHull(result.voxels, size, cam);
    const cv::Mat inside = result.masks[c] & volumeFootprint(sensor.lut(), cam);
    const double iou = maskIoU(hull, inside);
    const double iou_full = maskIoU(hull, result.masks[c]);
    iou_sum += iou;
    report["cameras"].push_back({{"name", cam.name},
                                 {"iou", iou},
                                 {"iou_full_image", iou_full},
                                 {"silhouette_pixels", cv::countNonZero(result.masks[c])}});
    fmt::print("{}: silhouette/hull IoU {:.3f} inside the volume, {:.3f} over the whole image\n",
               cam.name, iou, iou_full);
  }
  report["mean_iou"] = iou_sum / double(dataset.rig.size());
  const SensorTimings& t = result.timings;
  report["timings_ms"] = {{"upload", t.upload_ms},     {"background", t.background_ms},
                          {"cleanup", t.cleanup_ms},   {"carve", t.carve_ms},
                          {"readback", t.readback_ms}, {"total", t.total_ms}};
  writePly(out / "voxels.ply", result.voxels.positions);
  std::ofstream(out / "hull.json") << report.dump(2) << "\n";
  output.commit();
  fmt::print("{} voxels, mean IoU {:.3f}; wrote the masks, voxels.ply and hull.json to {}\n",
             result.voxels.size(), report["mean_iou"].get<double>(), output.name());
}

}  // namespace

void addHullCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "hull",
      "Silhouettes and visual hull of one frame of a dataset (masks, voxels.ply, hull.json)");
  auto a = std::make_shared<HullArgs>();
  // (Checked by loadDataset, after CLI11 has refused unknown flags.)
  cmd->add_option("dataset", a->dataset, "Dataset directory or its manifest (JSON)")->required();
  cmd->add_option("--voxel", a->voxel, "Voxel size: two-inch, one-inch, half-inch or metres")
      ->capture_default_str();
  cmd->add_option("--frame", a->frame, "Frame to carve")->capture_default_str()->check(atLeast(0));
  cmd->add_option("--out", a->out, "Output directory, new or empty")->required();
  cmd->add_flag("--force", a->force,
                "Replace the outputs of an earlier hulltrack command in a non-empty --out");
  cmd->add_option("--device", a->device, "Vulkan device: name substring or index");
  cmd->add_flag("--cpu", a->cpu, "Run the CPU twins instead of the GPU shaders");
  cmd->add_option("--min-cameras", a->min_cameras,
                  "Carve only voxels seen by at least this many cameras (0 = all)")
      ->check(atLeast(0))
      ->capture_default_str();
  cmd->add_option("--background-frames", a->background_frames,
                  "Empty-scene frames to learn from (0 = all)")
      ->check(atLeast(0))
      ->capture_default_str();
  cmd->add_option("--rig", a->rig,
                  "Calibration to use instead of the dataset's (any format of `calibrate "
                  "convert`; cameras matched by name)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--box", a->box,
                  "Capture volume x0,y0,z0,x1,y1,z1 in metres (default: the dataset's)");
  cmd->callback([a] { runHull(*a); });
}

}  // namespace hulltrack::cli
