// The force-dynamics tracker on voxel sets sampled from the model itself.
#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "hulltrack/error.hpp"
#include "hulltrack/tracker.hpp"
#include "test_track_voxels.hpp"
#include "track/constraints.hpp"

namespace hulltrack {
namespace {

using test::kOneInch;

// Up to 10 cm of torso translation and 20 degrees about a random axis at every joint.
Pose perturbed(const BodyModel& model, const Pose& truth, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  auto randomVector = [&](double max_norm) {
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    do v = Eigen::Vector3d(u(rng), u(rng), u(rng));
    while (v.norm() > 1 || v.norm() < 0.3);
    return v * max_norm;
  };
  PoseTangent dq = PoseTangent::Zero();
  const double deg20 = 20 * M_PI / 180;
  dq.segment<3>(0) = randomVector(0.10);
  for (int s = 0; s < kSegmentCount; ++s) {
    const SegmentDescription& d = model.segment(s);
    if (d.dofCount == 3) dq.segment<3>(d.dofOffset + (s == 0 ? 3 : 0)) = randomVector(deg20);
    if (d.dofCount == 1) dq[d.dofOffset] = deg20 * u(rng);
  }
  Pose out = integrate(model, truth, dq);
  clampToLimits(model, &out);
  return out;
}

double trackToConvergence(const BodyModel& model, const Pose& truth, const Pose& start,
                          const std::vector<Eigen::Vector3f>& voxels, TrackerOptions options,
                          int frames) {
  Tracker tracker(model, start, options);
  for (int f = 0; f < frames; ++f) tracker.track(voxels, kOneInch);
  return test::meanJointError(model, tracker.pose(), truth);
}

TEST(TrackOptions, InvalidOptionsAreRefusedOnce) {
  TrackerOptions options;
  std::string why;
  EXPECT_TRUE(options.isValid(&why)) << why;
  options.stepGain = 2.5;
  EXPECT_FALSE(options.isValid(&why));
  EXPECT_NE(why.find("stepGain"), std::string::npos);
  EXPECT_THROW(Tracker(defaultBodyModel(), Pose(), options), Error);
  options = TrackerOptions();
  options.maxAssociationDistance = 0;
  EXPECT_THROW(Tracker(defaultBodyModel(), Pose(), options), Error);
}

TEST(TrackForceDynamics, ReturnsFromPerturbationToUnderOneCentimetre) {
  const BodyModel model = defaultBodyModel(1.75);
  std::mt19937 rng(1);
  double worst = 0, total = 0;
  const int trials = 6;
  for (int trial = 0; trial < trials; ++trial) {
    const Pose truth = test::walkingPose(model, 0.9 * trial);
    const auto voxels = test::sampledVoxels(model, truth, rng);
    const Pose start = perturbed(model, truth, rng);
    const double before = test::meanJointError(model, start, truth);
    const double after = trackToConvergence(model, truth, start, voxels, {}, 4);
    EXPECT_GT(before, 3 * after);
    worst = std::max(worst, after);
    total += after;
  }
  EXPECT_LT(total / trials, 0.01);
  EXPECT_LT(worst, 0.015);
  RecordProperty("mean_error_mm", int(1000 * total / trials));
  std::printf("force dynamics: mean %.2f mm, worst %.2f mm\n", 1e3 * total / trials, 1e3 * worst);
}

TEST(TrackGaussNewton, ReturnsFromPerturbationToUnderOneCentimetre) {
  const BodyModel model = defaultBodyModel(1.75);
  std::mt19937 rng(1);
  TrackerOptions options;
  options.solver = TrackerOptions::Solver::GaussNewton;
  double worst = 0, total = 0;
  const int trials = 6;
  for (int trial = 0; trial < trials; ++trial) {
    const Pose truth = test::walkingPose(model, 0.9 * trial);
    const auto voxels = test::sampledVoxels(model, truth, rng);
    const Pose start = perturbed(model, truth, rng);
    const double after = trackToConvergence(model, truth, start, voxels, options, 4);
    worst = std::max(worst, after);
    total += after;
  }
  EXPECT_LT(total / trials, 0.01);
  std::printf("gauss-newton: mean %.2f mm, worst %.2f mm\n", 1e3 * total / trials, 1e3 * worst);
}

}  // namespace
}  // namespace hulltrack
