#include "track/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hulltrack::detail {

void CoverageTerm::setCameras(const std::vector<Camera>& cameras) {
  views_.clear();
  for (const Camera& camera : cameras) {
    camera.validate();
    View view;
    view.rotation = camera.R.cast<float>();
    view.translation = camera.t.cast<float>();
    // The largest box of normalised coordinates inside the undistorted image border: the
    // border's points, undistorted, bound it from each side.
    const double w = camera.width - 0.5, h = camera.height - 0.5;
    double left = -1e9, right = 1e9, top = -1e9, bottom = 1e9;
    auto normalised = [&](double u, double v) {
      return camera.undistort({(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy});
    };
    constexpr int kSteps = 64;
    for (int k = 0; k <= kSteps; ++k) {
      const double a = double(k) / kSteps;
      left = std::max(left, normalised(-0.5, -0.5 + a * camera.height).x());
      right = std::min(right, normalised(w, -0.5 + a * camera.height).x());
      top = std::max(top, normalised(-0.5 + a * camera.width, -0.5).y());
      bottom = std::min(bottom, normalised(-0.5 + a * camera.width, h).y());
    }
    view.low = Eigen::Vector2f(float(left), float(top));
    view.high = Eigen::Vector2f(float(right), float(bottom));
    views_.push_back(std::move(view));
  }
}

void CoverageTerm::prepare(const VoxelFrame& frame) {
  const int n = frame.size();
  voxels_ = n;
  if (n == 0) return;
  using Map = Eigen::Map<const Eigen::ArrayXf>;
  const Map X(frame.x(), n), Y(frame.y(), n), Z(frame.z(), n);
  const Eigen::Vector3f centroid(X.mean(), Y.mean(), Z.mean());
  if (x_.size() < n) {  // grown once, as the frame's own buffers
    x_.resize(n);
    y_.resize(n);
    z_.resize(n);
  }
  auto x = x_.head(n), y = y_.head(n), z = z_.head(n);
  for (View& view : views_) {
    view.cell.assign(n, -1);
    const Eigen::Matrix3f& r = view.rotation;
    const Eigen::Vector3f& t = view.translation;
    const float depth = (r.row(2) * centroid).value() + t.z();
    if (!(depth > 1e-3f)) continue;
    // Cells of about one voxel's image at the body's distance from the camera.
    const float size = float(frame.voxelSize()) / depth;
    z = r(2, 0) * X + r(2, 1) * Y + r(2, 2) * Z + t.z();
    x = (r(0, 0) * X + r(0, 1) * Y + r(0, 2) * Z + t.x()) / z;
    y = (r(1, 0) * X + r(1, 1) * Y + r(1, 2) * Z + t.y()) / z;
    const int columns = int(std::ceil((view.high.x() - view.low.x()) / size)) + 1;
    const int rows = int(std::ceil((view.high.y() - view.low.y()) / size)) + 1;
    for (int i = 0; i < n; ++i) {
      if (!(z[i] > 1e-3f) || !(x[i] >= view.low.x() && x[i] <= view.high.x()) ||
          !(y[i] >= view.low.y() && y[i] <= view.high.y()))
        continue;
      const int u = std::min(columns - 1, int((x[i] - view.low.x()) / size));
      const int v = std::min(rows - 1, int((y[i] - view.low.y()) / size));
      view.cell[i] = u + columns * v;
    }
    const size_t cells = size_t(columns) * rows;
    if (view.stamp.size() < cells) {
      view.nearest.resize(cells);
      view.argmin.resize(cells);
      view.stamp.assign(cells, 0);
      iteration_ = 0;
    }
  }
  if (iteration_ == 0)
    for (View& view : views_) std::fill(view.stamp.begin(), view.stamp.end(), 0u);
}

int CoverageTerm::accumulate(const BodyModel& model, const BodyData& data, const VoxelFrame& frame,
                             const Associator& association,
                             const std::array<double, kSegmentCount>& weight, double tolerance,
                             AllSegmentSums& sums) {
  const int n = voxels_;
  if (n == 0 || frame.size() != n) return 0;
  const float* distance = association.distance();
  const int* owner = association.owner();
  constexpr float kFar = std::numeric_limits<float>::infinity();
  int bare = 0;
  for (View& view : views_) {
    if (view.cell.size() != size_t(n)) continue;
    if (++iteration_ == 0) {  // the stamps wrapped around
      for (View& v : views_) std::fill(v.stamp.begin(), v.stamp.end(), 0u);
      iteration_ = 1;
    }
    touched_.clear();
    for (int i = 0; i < n; ++i) {
      const int c = view.cell[i];
      if (c < 0) continue;
      // A voxel that pulls no segment (beyond the reach) is far from the model.
      const float d = owner[i] >= 0 ? distance[i] : kFar;
      if (view.stamp[c] != iteration_) {
        view.stamp[c] = iteration_;
        view.nearest[c] = d;
        view.argmin[c] = i;
        touched_.push_back(c);
      } else if (d < view.nearest[c]) {
        view.nearest[c] = d;
        view.argmin[c] = i;
      }
    }
    for (const int c : touched_) {
      const float d = view.nearest[c];
      if (!(d > tolerance) || d == kFar) continue;
      ++bare;
      const int i = view.argmin[c];
      const int s = owner[i];
      if (!(weight[s] > 0)) continue;
      const Eigen::Vector3d p(frame.x()[i], frame.y()[i], frame.z()[i]);
      Eigen::Vector3d surface, normal;
      signedDistance(model.segment(s).shape, data.rotation[s].transpose() * (p - data.origin[s]),
                     &surface, &normal);
      if (normal.squaredNorm() < 0.5) continue;  // on the core: no direction
      // As a voxel spring's (association.hpp), in the segment's local twist.
      Eigen::Matrix<double, 6, 1> g;
      g << normal, surface.cross(normal);
      sums[s].hessian.noalias() += weight[s] * g * g.transpose();
      sums[s].gradient.noalias() += weight[s] * (d - tolerance) * g;
    }
  }
  return bare;
}

}  // namespace hulltrack::detail
