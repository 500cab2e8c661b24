// One tracked frame: a walking body voxelised finely enough for 10,000 voxels, tracked
// from the previous frame's pose (1/30 s earlier in the walk). Target: <= 1 ms. The
// coupled force dynamics and Gauss-Newton frames are timed with and without the cameras,
// which add the silhouette coverage (track/coverage.hpp); the paper's force dynamics as
// written has none.
#include <benchmark/benchmark.h>

#include <cmath>

#include "hulltrack/rig.hpp"
#include "hulltrack/tracker.hpp"

namespace {

using namespace hulltrack;

Pose walk(const BodyModel& model, double t) {
  Pose pose;
  pose.torsoPosition = {0.4 * t, 0.0, 0.9 - 0.01 * std::cos(2 * t)};
  pose.torsoRotation = Eigen::AngleAxisd(0.08 * std::sin(t), Eigen::Vector3d::UnitZ());
  auto ry = [](double a) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()));
  };
  const double swing = 0.45 * std::sin(t);
  pose.jointRotation[int(Segment::RightThigh)] = ry(-swing);
  pose.jointRotation[int(Segment::LeftThigh)] = ry(swing);
  pose.hingeAngle[int(Segment::RightShin)] = 0.35 + 0.3 * std::sin(t + 1.2);
  pose.hingeAngle[int(Segment::LeftShin)] = 0.35 - 0.3 * std::sin(t + 1.2);
  pose.jointRotation[int(Segment::RightUpperArm)] = ry(0.8 * swing);
  pose.jointRotation[int(Segment::LeftUpperArm)] = ry(-0.8 * swing);
  pose.hingeAngle[int(Segment::RightForearm)] = 0.5;
  pose.hingeAngle[int(Segment::LeftForearm)] = 0.5;
  (void)model;
  return pose;
}

void trackFrame(benchmark::State& state, TrackerOptions::Solver solver, bool cameras = false) {
  const BodyModel model = defaultBodyModel(1.75);
  const double t = 1.0, dt = 2 * M_PI / 30;  // a 1 s gait cycle at 30 frames per second
  // 10,000 voxels: the body at ~1.9 cm voxels (at one inch it is ~4,100).
  const double voxel_size = 0.0189;
  const std::vector<Eigen::Vector3f> voxels = voxelizeBody(model, walk(model, t), voxel_size);
  TrackerOptions options;
  options.solver = solver;
  Tracker tracker(model, walk(model, t - dt), options);
  if (cameras) tracker.setCameras(makeBenchRig(4).cameras);
  TrackSummary summary;
  for (auto _ : state) {
    tracker.setPose(walk(model, t - dt));
    summary = tracker.track(voxels, voxel_size);
    benchmark::DoNotOptimize(summary);
  }
  state.counters["voxels"] = double(voxels.size());
  state.counters["surface_voxels"] = summary.surfaceVoxels;
  state.counters["iterations"] = summary.iterations;
  state.counters["residual_mm"] = summary.residual * 1e3;
  state.counters["bare_cells"] = summary.bareCells;
}

void BM_TrackFrameForceDynamics(benchmark::State& state) {
  trackFrame(state, TrackerOptions::Solver::ForceDynamics);
}
void BM_TrackFrameForceDynamicsWithCameras(benchmark::State& state) {
  trackFrame(state, TrackerOptions::Solver::ForceDynamics, true);
}
void BM_TrackFramePaperForceDynamics(benchmark::State& state) {
  trackFrame(state, TrackerOptions::Solver::PaperForceDynamics);
}
void BM_TrackFrameGaussNewton(benchmark::State& state) {
  trackFrame(state, TrackerOptions::Solver::GaussNewton);
}
void BM_TrackFrameGaussNewtonWithCameras(benchmark::State& state) {
  trackFrame(state, TrackerOptions::Solver::GaussNewton, true);
}
BENCHMARK(BM_TrackFrameForceDynamics)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackFrameForceDynamicsWithCameras)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackFramePaperForceDynamics)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackFrameGaussNewton)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackFrameGaussNewtonWithCameras)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
