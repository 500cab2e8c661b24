#include "track/association.hpp"

#include <algorithm>
#include <cmath>

namespace hulltrack::detail {

void Associator::reserve(int voxel_count) {
  const int n = std::max(voxel_count, 1);
  capacity_ = n;
  best_.resize(n);
  owner_.resize(n);
  for (Eigen::ArrayXf* a :
       {&gx_, &gy_, &gz_, &t0_, &t1_, &t2_, &t3_, &t4_, &t5_, &t6_, &t7_, &t8_, &t9_})
    a->resize(n);
}

void Associator::run(const BodyModel& model, const BodyData& data, const VoxelFrame& frame,
                     float max_distance, float surface_inset, bool second_order,
                     AllSegmentSums& sums) {
  const int n = frame.size();
  if (n > capacity_) reserve(n);
  for (SegmentSums& s : sums) s = SegmentSums();
  if (n == 0) return;
  using Map = Eigen::Map<const Eigen::ArrayXf>;
  const Map X(frame.x(), n), Y(frame.y(), n), Z(frame.z(), n);
  best_.head(n).setConstant(max_distance);
  owner_.head(n).setConstant(-1);

  // 1. Nearest surface: each segment visits only the height band its shape (grown by
  // the pull distance) can reach.
  for (int s = 0; s < kSegmentCount; ++s) {
    const SegmentShape& shape = model.segment(s).shape;
    rotation_[s] = data.rotation[s].cast<float>();
    origin_[s] = data.origin[s].cast<float>();
    const Eigen::Vector3d centre = toWorld(data, s, shape.coreCentre);
    const double reach = (data.rotation[s].row(2).cwiseAbs() * shape.coreHalfExtent).value() +
                         shape.radius + max_distance;
    int begin = 0, end = 0;
    frame.zRange(float(centre.z() - reach), float(centre.z() + reach), &begin, &end);
    const int m = end - begin;
    if (m <= 0) continue;
    // q = R^T (p - o) - core centre, the point relative to the core's centre.
    const Eigen::Matrix3f rt = rotation_[s].transpose();
    const Eigen::Vector3f shift = -(rt * origin_[s]) - shape.coreCentre.cast<float>();
    const Eigen::Vector3f half = shape.coreHalfExtent.cast<float>();
    auto qx = t0_.head(m), qy = t1_.head(m), qz = t2_.head(m), d = t3_.head(m);
    qx = rt(0, 0) * X.segment(begin, m) + rt(0, 1) * Y.segment(begin, m) +
         rt(0, 2) * Z.segment(begin, m) + shift.x();
    qy = rt(1, 0) * X.segment(begin, m) + rt(1, 1) * Y.segment(begin, m) +
         rt(1, 2) * Z.segment(begin, m) + shift.y();
    qz = rt(2, 0) * X.segment(begin, m) + rt(2, 1) * Y.segment(begin, m) +
         rt(2, 2) * Z.segment(begin, m) + shift.z();
    d = ((qx - qx.max(-half.x()).min(half.x())).square() +
         (qy - qy.max(-half.y()).min(half.y())).square() +
         (qz - qz.max(-half.z()).min(half.z())).square())
            .sqrt() -
        (float(shape.radius) - surface_inset);
    float* best = best_.data() + begin;
    int* owner = owner_.data() + begin;
    const float* dist = d.data();
    for (int i = 0; i < m; ++i) {
      const bool closer = dist[i] < best[i];
      best[i] = closer ? dist[i] : best[i];
      owner[i] = closer ? s : owner[i];
    }
  }

  // 2. Group the voxels by owner (counting sort), in world coordinates.
  std::array<int, kSegmentCount + 1> start{};
  for (int i = 0; i < n; ++i)
    if (owner_[i] >= 0) ++start[owner_[i] + 1];
  for (int s = 0; s < kSegmentCount; ++s) start[s + 1] += start[s];
  std::array<int, kSegmentCount> fill;
  std::copy(start.begin(), start.end() - 1, fill.begin());
  for (int i = 0; i < n; ++i) {
    const int s = owner_[i];
    if (s < 0) continue;
    const int slot = fill[s]++;
    gx_[slot] = X[i];
    gy_[slot] = Y[i];
    gz_[slot] = Z[i];
  }

  // 3. Per segment sums over its own voxels.
  for (int s = 0; s < kSegmentCount; ++s) {
    const int count = start[s + 1] - start[s];
    if (count > 0)
      accumulate(s, model.segment(s).shape, surface_inset, start[s], count, second_order, sums[s]);
  }
}

void Associator::accumulate(int segment, const SegmentShape& shape, float inset, int begin,
                            int count, bool second_order, SegmentSums& out) {
  const int m = count;
  // Segment-local voxel positions p (relative to the segment origin).
  const Eigen::Matrix3f rt = rotation_[segment].transpose();
  const Eigen::Vector3f shift = -(rt * origin_[segment]);
  auto gx = gx_.segment(begin, m), gy = gy_.segment(begin, m), gz = gz_.segment(begin, m);
  auto px = t0_.head(m), py = t1_.head(m), pz = t2_.head(m);
  px = rt(0, 0) * gx + rt(0, 1) * gy + rt(0, 2) * gz + shift.x();
  py = rt(1, 0) * gx + rt(1, 1) * gy + rt(1, 2) * gz + shift.y();
  pz = rt(2, 0) * gx + rt(2, 1) * gy + rt(2, 2) * gz + shift.z();
  // Offset from the nearest core point: o = q - clamp(q), q = p - core centre.
  const Eigen::Vector3f c = shape.coreCentre.cast<float>();
  const Eigen::Vector3f half = shape.coreHalfExtent.cast<float>();
  auto nx = t3_.head(m), ny = t4_.head(m), nz = t5_.head(m), d = t6_.head(m);
  nx = (px - c.x()) - (px - c.x()).max(-half.x()).min(half.x());
  ny = (py - c.y()) - (py - c.y()).max(-half.y()).min(half.y());
  nz = (pz - c.z()) - (pz - c.z()).max(-half.z()).min(half.z());
  d = (nx.square() + ny.square() + nz.square()).sqrt();  // |o| for now
  // Outward unit normal; zero on the core itself, where the pull has no direction.
  auto inv = t7_.head(m);
  inv = (d > 1e-6f).select(d.max(1e-6f).inverse(), 0.0f);
  nx *= inv;
  ny *= inv;
  nz *= inv;
  d -= float(shape.radius) - inset;  // signed distance to the (inset) surface
  // p x n: the torque arm of the pull (a = p - d n, and n x n = 0).
  auto cx = t7_.head(m), cy = t8_.head(m), cz = t9_.head(m);
  cx = py * nz - pz * ny;
  cy = pz * nx - px * nz;
  cz = px * ny - py * nx;

  out.count = m;
  out.pointSum = Eigen::Vector3d(px.sum(), py.sum(), pz.sum());
  out.force = Eigen::Vector3d((d * nx).sum(), (d * ny).sum(), (d * nz).sum());
  out.moment = Eigen::Vector3d((d * cx).sum(), (d * cy).sum(), (d * cz).sum());
  out.squaredDistance = d.square().sum();
  if (!second_order) return;
  const std::array<const Eigen::ArrayXf*, 6> g = {&t3_, &t4_, &t5_, &t7_, &t8_, &t9_};
  for (int r = 0; r < 6; ++r) {
    const auto gr = g[r]->head(m);
    out.gradient[r] = (d * gr).sum();
    for (int k = r; k < 6; ++k) {
      out.hessian(r, k) = (gr * g[k]->head(m)).sum();
      out.hessian(k, r) = out.hessian(r, k);
    }
  }
}

}  // namespace hulltrack::detail
