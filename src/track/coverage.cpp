#include "track/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hulltrack::detail {

void CoverageTerm::setCameras(const std::vector<Camera>& cameras) {
  for (const Camera& camera : cameras) camera.validate();  // all before any is taken
  views_.clear();
  for (const Camera& camera : cameras) {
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

void CoverageTerm::setMissing(const std::vector<std::size_t>& missing) {
  for (View& view : views_) view.missing = false;
  for (std::size_t c : missing)
    if (c < views_.size()) views_[c].missing = true;
}

void CoverageTerm::prepare(const VoxelFrame& frame, double min_cell) {
  const int n = frame.size();
  voxels_ = n;
  for (View& view : views_) {
    view.order.clear();
    view.runs.assign(1, 0);
  }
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
  cell_.resize(n);
  for (View& view : views_) {
    if (view.missing) continue;
    const Eigen::Matrix3f& r = view.rotation;
    const Eigen::Vector3f& t = view.translation;
    const float depth = (r.row(2) * centroid).value() + t.z();
    if (!(depth > 1e-3f)) continue;
    // Cells of about one voxel's image (or min_cell's) at the body's distance from the camera, on a
    // grid fixed to the image's corner, at most kMaxCells along a side of the image (a tiny voxel
    // far away would otherwise make the cell table huge).
    constexpr float kMaxCells = 4096;
    const float size = std::max(float(std::max(frame.voxelSize(), min_cell)) / depth,
                                (view.high - view.low).maxCoeff() / kMaxCells);
    z = r(2, 0) * X + r(2, 1) * Y + r(2, 2) * Z + t.z();
    x = (r(0, 0) * X + r(0, 1) * Y + r(0, 2) * Z + t.x()) / z;
    y = (r(1, 0) * X + r(1, 1) * Y + r(1, 2) * Z + t.y()) / z;
    int u_lo = 1 << 30, u_hi = -1, v_lo = 1 << 30, v_hi = -1;
    for (int i = 0; i < n; ++i) {
      cell_[i] = -1;
      if (!(z[i] > 1e-3f) || !(x[i] >= view.low.x() && x[i] <= view.high.x()) ||
          !(y[i] >= view.low.y() && y[i] <= view.high.y()))
        continue;
      const int u = int((x[i] - view.low.x()) / size), v = int((y[i] - view.low.y()) / size);
      u_lo = std::min(u_lo, u);
      u_hi = std::max(u_hi, u);
      v_lo = std::min(v_lo, v);
      v_hi = std::max(v_hi, v);
      cell_[i] = u + (1 << 15) * v;  // unpacked below, once the box is known
    }
    if (u_hi < 0) continue;
    const int columns = u_hi - u_lo + 1;
    const size_t cells = size_t(columns) * (v_hi - v_lo + 1);
    count_.assign(cells + 1, 0);
    for (int i = 0; i < n; ++i) {
      if (cell_[i] < 0) continue;
      const int u = cell_[i] & ((1 << 15) - 1), v = cell_[i] >> 15;
      cell_[i] = (u - u_lo) + columns * (v - v_lo);
      ++count_[cell_[i] + 1];
    }
    for (size_t k = 0; k < cells; ++k) {
      if (count_[k + 1] > 0) view.runs.push_back(view.runs.back() + count_[k + 1]);
      count_[k + 1] += count_[k];
    }
    view.order.resize(count_[cells]);
    for (int i = 0; i < n; ++i)
      if (cell_[i] >= 0) view.order[count_[cell_[i]]++] = i;
  }
}

int CoverageTerm::accumulate(const BodyModel& model, const BodyData& data, const VoxelFrame& frame,
                             const Associator& association,
                             const std::array<double, kSegmentCount>& weight, double tolerance,
                             AllSegmentSums& sums, double* energy) {
  if (energy) *energy = 0;
  const int n = voxels_;
  if (n == 0 || frame.size() != n) return 0;
  const float* distance = association.distance();
  const int* owner = association.owner();
  // A voxel that pulls no segment (beyond the reach) is far from the model: one array read
  // per voxel and camera below, in the order of the cells.
  constexpr float kFar = std::numeric_limits<float>::infinity();
  far_.resize(n);
  for (int i = 0; i < n; ++i) far_[i] = owner[i] >= 0 ? distance[i] : kFar;
  int bare = 0;
  for (const View& view : views_) {
    for (size_t k = 0; k + 1 < view.runs.size(); ++k) {
      // The cell's voxel nearest to the model. Most cells are covered, and their first
      // close voxel says so.
      int nearest = -1;
      float d = kFar;
      for (int r = view.runs[k]; r < view.runs[k + 1]; ++r) {
        const int i = view.order[r];
        if (far_[i] < d) {
          nearest = i;
          d = far_[i];
          if (!(d > tolerance)) break;
        }
      }
      if (nearest < 0 || !(d > tolerance)) continue;
      ++bare;
      const int s = owner[nearest];
      if (!(weight[s] > 0)) continue;
      const Eigen::Vector3d p(frame.x()[nearest], frame.y()[nearest], frame.z()[nearest]);
      Eigen::Vector3d surface, normal;
      signedDistance(model.segment(s).shape, data.rotation[s].transpose() * (p - data.origin[s]),
                     &surface, &normal);
      if (normal.squaredNorm() < 0.5) continue;  // on the core: no direction
      // As a voxel spring's (association.hpp), in the segment's local twist.
      Eigen::Matrix<double, 6, 1> g;
      g << normal, surface.cross(normal);
      sums[s].hessian.noalias() += weight[s] * g * g.transpose();
      sums[s].gradient.noalias() += weight[s] * (d - tolerance) * g;
      if (energy) *energy += 0.5 * weight[s] * double(d - tolerance) * double(d - tolerance);
    }
  }
  return bare;
}

}  // namespace hulltrack::detail
