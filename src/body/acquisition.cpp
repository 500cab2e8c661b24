// Model acquisition from the initialisation pose (Luck et al. 2002, 3.1): segment the
// voxels of a person standing erect with arms out to the sides and legs apart into
// torso, head, arms and legs by growing out from the centre, fit principal axes to each
// part, and measure the segments.
//
// Measurements use moments and voxel counts rather than extreme voxels, because a
// count (a volume) or a second moment resolves a curved boundary to well below a voxel,
// while the outermost voxel centre is only known to within one voxel.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "hulltrack/tracker.hpp"

namespace hulltrack {

bool AcquisitionOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (facing && (!facing->allFinite() || Eigen::Vector2d(facing->x(), facing->y()).norm() < 1e-6))
    return fail("facing needs a horizontal component");
  if (!(minStature > 0 && maxStature > minStature)) return fail("stature range is empty");
  if (!(maxArmElevation > 0 && maxArmElevation < M_PI / 2) ||
      !(maxLegTilt > 0 && maxLegTilt < M_PI / 2))
    return fail("angle limits must be in (0, pi/2)");
  return true;
}

namespace {

// Fractions of a straight limb taken by its upper segment (Winter's table: upper arm
// 0.186 H, forearm 0.146 H; thigh 0.245 H, shank 0.246 H), as in defaultBodyModel().
constexpr double kUpperArmFraction = 0.186 / (0.186 + 0.146);
constexpr double kThighFraction = 0.245 / (0.245 + 0.246);
// Heights above the floor, fractions of stature (Winter): the ankle joint centre (the
// malleoli) 0.039 H; the top of the foot below 0.1 H.
constexpr double kAnkleHeight = 0.039;
constexpr double kFootTop = 0.1;
// The trunk's core, from the hip joints to the shoulders' top less the trunk's depth
// radius, as a fraction of stature: defaultBodyModel()'s (Winter), and the longest taken as
// measured (a tenth more).
constexpr double kTrunkCore = 0.2514;
constexpr double kLongestTrunk = 0.28;
// The range of heights, fractions of stature, in which the shoulders' top (the acromion
// stands at 0.82 H, Winter, and the trapezius a few centimetres above it) and the hips (the
// trunk core's lower edge) are taken as measured. A top measured higher is the head or a
// raised arm's root, which at coarse voxels fill the columns beside the neck; hips measured
// lower are the hull's bridge between joined thighs.
constexpr double kLowestShoulderTop = 0.80, kHighestShoulderTop = 0.93;
constexpr double kLowestHip = 0.45, kHighestHip = 0.65;
// The radii a measured limb or head is kept within, as multiples of the default model's.
constexpr double kRadiusRange[2] = {0.6, 1.6};
// defaultBodyModel()'s hips above the floor (shin radius, shin and thigh, Winter).
constexpr double kDefaultHipHeight = 0.0286 + 0.246 + 0.245;

using Points = std::vector<Eigen::Vector3d>;

// Largest 26-connected component of the voxel grid: removes ghost blobs and specks.
Points largestComponent(const std::vector<Eigen::Vector3f>& voxels, double voxel_size) {
  const Eigen::Vector3d origin = voxels[0].cast<double>();
  auto key = [](const Eigen::Vector3i& c) {
    return (std::int64_t(c.x() + (1 << 20)) << 42) | (std::int64_t(c.y() + (1 << 20)) << 21) |
           std::int64_t(c.z() + (1 << 20));
  };
  std::vector<Eigen::Vector3i> cells(voxels.size());
  std::unordered_map<std::int64_t, int> index;
  index.reserve(voxels.size() * 2);
  for (size_t i = 0; i < voxels.size(); ++i) {
    cells[i] = ((voxels[i].cast<double>() - origin) / voxel_size).array().round().cast<int>();
    index.emplace(key(cells[i]), int(i));
  }
  std::vector<int> label(voxels.size(), -1), stack;
  int best_label = -1, best_size = 0;
  for (size_t seed = 0; seed < voxels.size(); ++seed) {
    if (label[seed] >= 0) continue;
    const int current = int(seed);
    int size = 0;
    stack.assign(1, int(seed));
    label[seed] = current;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      ++size;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            auto it = index.find(key(cells[i] + Eigen::Vector3i(dx, dy, dz)));
            if (it != index.end() && label[it->second] < 0) {
              label[it->second] = current;
              stack.push_back(it->second);
            }
          }
    }
    if (size > best_size) {
      best_size = size;
      best_label = current;
    }
  }
  // In grid order (z, then y, then x), whatever order the list came in, so that the
  // measurements, sums over these points, do not depend on it.
  std::vector<int> kept;
  kept.reserve(best_size);
  for (size_t i = 0; i < voxels.size(); ++i)
    if (label[i] == best_label) kept.push_back(int(i));
  std::sort(kept.begin(), kept.end(), [&](int a, int b) {
    const Eigen::Vector3i& p = cells[a];
    const Eigen::Vector3i& q = cells[b];
    return std::tie(p.z(), p.y(), p.x()) < std::tie(q.z(), q.y(), q.x());
  });
  Points out;
  out.reserve(best_size);
  for (const int i : kept) out.push_back(voxels[i].cast<double>());
  return out;
}

struct Axis {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // unit, major principal axis
};

// The ellipsoid of the paper's 3.1: centroid and principal axes of a part's voxels.
Axis principalAxis(const Points& points) {
  Axis a;
  for (const auto& p : points) a.centroid += p;
  a.centroid /= double(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - a.centroid) * (p - a.centroid).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  a.direction = eig.eigenvectors().col(2);
  return a;
}

// Axis of a near-vertical part cut out of the body by two horizontal planes (the legs:
// 0.1 H to 0.45 H; the torso band): the regression line of the horizontal position on the height,
// whose direction is the covariance's z column (cov(x, z), cov(y, z), var(z)). Not the major
// principal axis: a limb tilted by theta and cut horizontally has horizontal layers that
// are ellipses r / cos(theta) long in the tilt's direction, and their spread about each
// layer's centre (r^2 / 4 across the limb, which no axis through the layer centres
// removes) enters the full covariance off the limb's axis, turning its major axis away
// from the limb towards the horizontal by about (r^2 / 4) tan(theta) / var(along) radians.
// For the splayed legs of the initialisation pose that over-states the splay by about half
// a degree, and the hip, found where the axis reaches pelvis height 0.4 m above the legs'
// centroid, lands inwards by a few millimetres. The layer centres themselves lie on the
// limb's centre line, so a line fitted through them (what the regression is: within a
// layer z is constant, only the layers' means enter cov(x, z)) has no such bias.
Axis verticalAxis(const Points& points) {
  Axis a;
  for (const auto& p : points) a.centroid += p;
  a.centroid /= double(points.size());
  Eigen::Vector3d cov_z = Eigen::Vector3d::Zero();
  for (const auto& p : points) cov_z += (p - a.centroid) * (p.z() - a.centroid.z());
  a.direction = cov_z.normalized();
  return a;
}

// A voxel covers [t - vs/2, t + vs/2] along a limb's axis; counting the fraction of
// that interval inside a band (rather than whole voxels) keeps counts from jumping by
// a whole layer when the limb is aligned with the grid.
double overlapFraction(double t, double vs, double t0, double t1) {
  const double lo = std::max(t - 0.5 * vs, t0), hi = std::min(t + 0.5 * vs, t1);
  return std::max(hi - lo, 0.0) / vs;
}

// Cross-section area of a limb (m^2) from the voxel volume in the axial band [t0, t1].
double bandArea(const Points& points, const Eigen::Vector3d& from, const Eigen::Vector3d& dir,
                double t0, double t1, double vs) {
  double count = 0;
  for (const auto& p : points) count += overlapFraction((p - from).dot(dir), vs, t0, t1);
  return count * vs * vs * vs / std::max(t1 - t0, 1e-9);
}

// Radius of a limb from its voxels in the axial band [t0, t1]: twice the square root of
// the smaller second moment of the cross-section (a disc of radius r has r^2 / 4 about
// every diameter), with Sheppard's correction. The smaller one because a hull only adds
// volume: where the cameras see a limb nearly end-on (the arms of the initialisation
// pose, pointing at the side cameras of a four-camera ring) its hull is a wide lozenge
// in one direction across the limb, and the area overstates the radius. The narrow
// direction is closer but not exact: an arm's comes out thin (a lozenge's spread is below
// its inscribed disc's), a leg's somewhat thick (docs/benchmarks.md, "Why the tracker's
// defaults are what they are").
double bandRadius(const Points& points, const Eigen::Vector3d& from, const Eigen::Vector3d& dir,
                  double t0, double t1, double vs) {
  const Eigen::Vector3d u = dir.unitOrthogonal(), v = dir.cross(u);
  double w = 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d second = Eigen::Matrix2d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d d = p - from;
    const double f = overlapFraction(d.dot(dir), vs, t0, t1);
    if (f <= 0) continue;
    const Eigen::Vector2d q(d.dot(u), d.dot(v));
    w += f;
    mean += f * q;
    second += f * q * q.transpose();
  }
  if (w <= 0) return 0;
  mean /= w;
  const Eigen::Matrix2d cov = second / w - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  return 2 * std::sqrt(std::max(eig.eigenvalues()(0) - vs * vs / 12, 1e-8));
}

// Distal end of a capsule limb along dir from `from`: the voxel volume beyond t_ref
// equals a cylinder of area A up to the end minus the cap, plus the cap's half sphere.
double distalEnd(const Points& points, const Eigen::Vector3d& from, const Eigen::Vector3d& dir,
                 double t_ref, double area, double vs) {
  double beyond = 0;
  for (const auto& p : points) beyond += overlapFraction((p - from).dot(dir), vs, t_ref, 1e9);
  const double r = std::sqrt(area / M_PI);
  return t_ref + (beyond * vs * vs * vs - 2.0 / 3.0 * M_PI * r * r * r) / area;
}

// Median of per-column estimates of where a rounded slab's core edge is: each column's
// extreme voxel (plus half a voxel) minus the rounding height sqrt(r^2 - x^2 - u^2) at
// the column's offsets from the core edge. Many columns cut the rounded edge at many
// heights, so their median resolves it below a voxel.
double medianOf(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
// The q-quantile (0 <= q < 1) of v, the element at rank floor(q n); NaN for none.
double quantileOf(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  const auto k = v.begin() + std::ptrdiff_t(q * double(v.size()));
  std::nth_element(v.begin(), k, v.end());
  return *k;
}

// The two arms of the initialisation pose, seen from above, before front is told from back:
// the voxels above 0.6 H and more than 0.2 H out from the legs' centre (beyond the torso
// and the phantom wedges the hull grows on its sides), split in two by their mean axial
// direction (the doubled-angle mean, which holds for any heading: the whole body's
// principal axes do not, the hull's phantom wedges following the cameras turn them). Each
// arm's outward direction is its principal axis; `lateral` is their horizontal mean, from
// arm `out[1]` to arm `out[0]`. False when either side holds no arm.
bool findArmSpan(const Points& body, const Eigen::Vector2d& centre, double floor_z, double h,
                 Eigen::Vector2d* lateral, Eigen::Vector3d out[2]) {
  Points far;
  Eigen::Vector2d doubled = Eigen::Vector2d::Zero();
  for (const auto& p : body) {
    const Eigen::Vector2d d = p.head<2>() - centre;
    if (p.z() - floor_z < 0.6 * h || d.norm() < 0.2 * h) continue;
    far.push_back(p);
    const double a = 2 * std::atan2(d.y(), d.x());
    doubled += Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  if (far.empty()) return false;
  const double angle = 0.5 * std::atan2(doubled.y(), doubled.x());
  const Eigen::Vector2d axis(std::cos(angle), std::sin(angle));
  Points side[2];
  for (const auto& p : far) side[(p.head<2>() - centre).dot(axis) > 0 ? 0 : 1].push_back(p);
  for (int s = 0; s < 2; ++s) {
    if (side[s].size() < 10) return false;
    out[s] = principalAxis(side[s]).direction;
    if (out[s].head<2>().dot(axis) * (s == 0 ? 1 : -1) < 0) out[s] = -out[s];
  }
  *lateral = out[0].head<2>() - out[1].head<2>();
  if (!(lateral->norm() > 1e-9)) return false;
  lateral->normalize();
  return true;
}

// How far forwards the feet reach (m, along the body frame's x): per foot, the middle of
// the foot's extent in x below 0.06 H (under the ankle, where the foot runs forwards from
// the heel to the toes and the shin is not), less the mean x of its shin (0.1-0.2 H of that
// leg's voxels in the layers that show the legs apart, `legs`: 0 right, 1 left), averaged
// over both feet. A foot's voxels are those nearer its shin than the midline, where the
// hull's ghosts of two feet lie, or within a voxel of it. The middle of the extent, not the
// mean x of the foot's voxels: the mean is diluted by the ankle and the shin's end, which
// stand over the heel, and comes out about two thirds as far forwards. Feet point
// forwards, so a person faces +x where this is positive. NaN when a foot or shin shows
// too few voxels. `local` is in a body frame whose y runs across the legs.
double feetReach(const Points& local, const Points legs[2], double mid_y, double h, double vs) {
  constexpr double kSoleTop = 0.06;  // fraction of stature: below the ankle joint's top
  double reach = 0;
  for (int s = 0; s < 2; ++s) {
    double shin_x = 0, shin_y = 0;
    int shin_n = 0;
    for (const auto& p : legs[s])
      if (p.z() > 0.1 * h && p.z() < 0.2 * h) {
        shin_x += p.x();
        shin_y += p.y() - mid_y;
        ++shin_n;
      }
    if (shin_n < 2) return std::nan("");
    shin_x /= shin_n;
    shin_y /= shin_n;
    double lo = 1e9, hi = -1e9;
    for (const auto& p : local)
      if (p.z() < kSoleTop * h &&
          std::abs(p.y() - mid_y - shin_y) < std::max(0.5 * std::abs(shin_y), vs)) {
        lo = std::min(lo, p.x());
        hi = std::max(hi, p.x());
      }
    if (lo > hi) return std::nan("");
    reach += 0.5 * (0.5 * (lo + hi) - shin_x);
  }
  return reach;
}

// The legs where the hull shows them apart. Per voxel layer between 0.1 H (above the feet)
// and 0.45 H, the layer's voxels near the legs fall into 8-connected components; the layer
// has the legs apart when its rightmost and leftmost voxels lie in different components,
// and those two components are then the legs' (the hull's ghosts, which two legs seen by
// cameras across them raise in front of and behind the gap, are components of their own,
// or join both legs where the gap closes). `sides[s]` receives the legs' voxels of those
// layers (0 right, -y; 1 left); returns the number of layers with the legs apart. `local`
// is in a body frame with y across the legs; `cells` are the voxels' lattice cells.
int separatedLegs(const Points& local, const std::vector<Eigen::Vector3i>& cells, double mid_x,
                  double h, Points sides[2]) {
  auto key = [](int x, int y) { return (std::int64_t(x + (1 << 20)) << 21) | (y + (1 << 20)); };
  std::unordered_map<int, std::vector<int>> layers;
  for (size_t i = 0; i < local.size(); ++i) {
    const Eigen::Vector3d& p = local[i];
    if (p.z() > 0.1 * h && p.z() < 0.45 * h && std::abs(p.x() - mid_x) < 0.3 * h)
      layers[cells[i].z()].push_back(int(i));
  }
  sides[0].clear();
  sides[1].clear();
  int apart = 0;
  std::unordered_map<std::int64_t, int> index;
  std::vector<int> label, stack;
  for (auto& [z, members] : layers) {
    index.clear();
    for (size_t k = 0; k < members.size(); ++k)
      index.emplace(key(cells[members[k]].x(), cells[members[k]].y()), int(k));
    label.assign(members.size(), -1);
    int extreme[2] = {0, 0};
    for (size_t k = 0; k < members.size(); ++k) {
      if (local[members[k]].y() < local[members[extreme[0]]].y()) extreme[0] = int(k);
      if (local[members[k]].y() > local[members[extreme[1]]].y()) extreme[1] = int(k);
    }
    for (int s = 0; s < 2; ++s) {
      if (label[extreme[s]] >= 0) break;  // one component holds both extremes
      stack.assign(1, extreme[s]);
      label[extreme[s]] = s;
      while (!stack.empty()) {
        const int k = stack.back();
        stack.pop_back();
        const Eigen::Vector3i& c = cells[members[k]];
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            auto it = index.find(key(c.x() + dx, c.y() + dy));
            if (it != index.end() && label[it->second] < 0) {
              label[it->second] = s;
              stack.push_back(it->second);
            }
          }
      }
    }
    if (label[extreme[1]] != 1) continue;  // the legs are joined in this layer
    ++apart;
    for (size_t k = 0; k < members.size(); ++k)
      if (label[k] >= 0) sides[label[k]].push_back(local[members[k]]);
  }
  // In grid order, so that the fits do not depend on the hash map's.
  for (int s = 0; s < 2; ++s)
    std::sort(sides[s].begin(), sides[s].end(), [](const auto& a, const auto& b) {
      return std::tie(a.z(), a.y(), a.x()) < std::tie(b.z(), b.y(), b.x());
    });
  return apart;
}

// Rotation taking the hanging direction -Z to `d` with no twist.
Eigen::Quaterniond swingTo(const Eigen::Vector3d& d) {
  return Eigen::Quaterniond::FromTwoVectors(-Eigen::Vector3d::UnitZ(), d.normalized());
}

AcquisitionResult refuse(const std::string& reason) {
  AcquisitionResult r;
  r.reason = reason;
  return r;
}

}  // namespace

AcquisitionResult acquireBody(const std::vector<Eigen::Vector3f>& voxels, double voxel_size,
                              const AcquisitionOptions& options) {
  std::string why;
  if (!options.isValid(&why)) return refuse("invalid options: " + why);
  if (!(voxel_size > 0)) return refuse("voxel size must be positive");
  // A voxel with a NaN or infinite coordinate says nothing about the body (and would put
  // every other voxel in one lattice cell, were it the first): the others are measured.
  std::vector<Eigen::Vector3f> scratch;
  const std::vector<Eigen::Vector3f>& used = finiteVoxels(voxels, scratch);
  if (used.size() < 200) return refuse("too few voxels for a person");
  const double vs = voxel_size;
  const Points body = largestComponent(used, vs);
  if (body.size() < 200) return refuse("too few connected voxels for a person");
  std::vector<Eigen::Vector3i> cells(body.size());
  for (size_t i = 0; i < body.size(); ++i)
    cells[i] = ((body[i] - body[0]) / vs).array().round().cast<int>();
  std::string front_note;

  // Body frame: arm span along y (to the person's left), x forward, z up, origin on the
  // floor under the body's mean.
  double z_min = 1e9, z_max = -1e9;
  Eigen::Vector2d mean_xy = Eigen::Vector2d::Zero();
  for (const auto& p : body) {
    z_min = std::min(z_min, p.z());
    z_max = std::max(z_max, p.z());
    mean_xy += p.head<2>();
  }
  mean_xy /= double(body.size());
  const double floor_z = z_min - 0.5 * vs;
  // Stature: the top of the head, the highest voxel within 0.25 m of the legs' centre (the
  // mean of the layers of the hips and thighs, 30-50% of the way up), since raised arms
  // reach above the head.
  Eigen::Vector2d legs_xy = Eigen::Vector2d::Zero();
  int legs_n = 0;
  for (const auto& p : body)
    if (p.z() > floor_z + 0.3 * (z_max - floor_z) && p.z() < floor_z + 0.5 * (z_max - floor_z)) {
      legs_xy += p.head<2>();
      ++legs_n;
    }
  if (legs_n == 0) return refuse("no legs under the body");
  legs_xy /= double(legs_n);
  double crown = -1e9;
  for (const auto& p : body)
    if ((p.head<2>() - legs_xy).norm() < 0.25) crown = std::max(crown, p.z());
  const double stature = crown - z_min + vs;
  if (stature < options.minStature || stature > options.maxStature) {
    char m[192];
    std::snprintf(m, sizeof m,
                  "height %.2f m is not a person standing erect (%.2f-%.2f m): stand up "
                  "straight, the whole body inside the capture volume",
                  stature, options.minStature, options.maxStature);
    return refuse(m);
  }
  const double h = stature;
  // The arms' span sets the frame's y; then the feet, which point forwards, tell front from
  // back (the facing hint where they do not show it). The second pass below turns the
  // frame to the mean of the two arms' outward directions as grown from the torso's sides.
  Eigen::Vector2d lateral;
  Eigen::Vector3d arm_out[2];
  if (!findArmSpan(body, legs_xy, floor_z, h, &lateral, arm_out))
    return refuse(
        "arms are not extended to the sides (one side shows no arm): raise both arms out to "
        "the sides, at shoulder height, standing where every camera sees both hands");
  if (arm_out[0].head<2>().normalized().dot(-arm_out[1].head<2>().normalized()) < std::cos(0.8))
    return refuse(
        "arms are not extended to the sides (they do not point away from each other): stretch "
        "both arms straight out to the sides");
  // Taking arm 0 as the left one: forward = left x up.
  Eigen::Vector2d forward2(lateral.y(), -lateral.x());
  const Eigen::Vector3d body_origin(mean_xy.x(), mean_xy.y(), floor_z);
  Points local(body.size()), band;
  auto toLocal = [&](const Eigen::Vector2d& fwd) {
    const Eigen::Vector3d fx(fwd.x(), fwd.y(), 0);
    Eigen::Matrix3d m;
    m << fx, Eigen::Vector3d::UnitZ().cross(fx), Eigen::Vector3d::UnitZ();
    for (size_t i = 0; i < body.size(); ++i) local[i] = m.transpose() * (body[i] - body_origin);
    return m;
  };
  Points leg_apart[2];   // the legs' voxels in the layers that show them apart
  int apart_layers = 0;  // how many layers show them apart
  auto legsApart = [&](double mid_x) {
    const int apart = apart_layers = separatedLegs(local, cells, mid_x, h, leg_apart);
    if (apart * vs >= 0.1 * h) return std::string();
    char m[224];
    std::snprintf(m, sizeof m,
                  "legs are not apart (the hull joins them in all but %d of the layers between "
                  "the shins and the hips): step the feet apart, about shoulder width",
                  apart);
    return std::string(m);
  };
  {
    const Eigen::Vector3d mid = toLocal(forward2).transpose() *
                                (Eigen::Vector3d(legs_xy.x(), legs_xy.y(), floor_z) - body_origin);
    if (const std::string why_not = legsApart(mid.x()); !why_not.empty()) return refuse(why_not);
    const double reach = feetReach(local, leg_apart, mid.y(), h, vs);
    constexpr double kClearReach = 0.01;  // m: feet this far ahead of the shins show front
    const std::optional<Eigen::Vector2d> hint =
        options.facing ? std::optional<Eigen::Vector2d>(options.facing->head<2>().normalized())
                       : std::nullopt;
    const bool clear = std::abs(reach) >= kClearReach;
    int sign = reach > 0 ? 1 : -1;
    if (!clear) {
      if (!hint)
        return refuse(
            "cannot tell front from back: the feet do not show which way they point (give the "
            "direction the person faces, --facing x,y,z)");
      sign = hint->dot(forward2) >= 0 ? 1 : -1;
    } else if (hint && hint->dot(sign * forward2) < -0.5) {
      char m[192];
      std::snprintf(m, sizeof m,
                    "the feet point %.0f degrees away from the facing hint; the body faces "
                    "where the feet point",
                    std::acos(std::clamp(hint->dot(sign * forward2), -1.0, 1.0)) * 180 / M_PI);
      front_note = m;
    }
    forward2 *= sign;
  }
  Eigen::Matrix3d world_from_body;
  // Torso: the band between hips and armpits holds only the torso in this pose. Its
  // horizontal section is a stadium (the model's rounded slab): from its two second
  // moments solve for the half depth r and the flat half width w.
  const double band_lo = 0.57 * h, band_hi = 0.70 * h;
  Eigen::Vector2d torso_xy = Eigen::Vector2d::Zero();
  double torso_r = 0, torso_w = 0;
  Points arm[2], leg[2], head;
  const char* side_name[2] = {"right", "left"};
  Axis arm_axis[2], leg_axis[2];
  for (int pass = 0; pass < 2; ++pass) {
    world_from_body = toLocal(forward2);
    band.clear();
    for (const auto& p : local)
      if (p.z() >= band_lo && p.z() < band_hi) band.push_back(p);
    if (band.size() < 20) return refuse("no torso between hips and shoulders");
    torso_xy.setZero();
    for (const auto& p : band) torso_xy += p.head<2>();
    torso_xy /= double(band.size());
    double var_x = 0, y_extent = 0;
    for (const auto& p : band) {
      var_x += std::pow(p.x() - torso_xy.x(), 2);
      y_extent = std::max(y_extent, std::abs(p.y() - torso_xy.y()));
    }
    // Both second moments, with Sheppard's correction for the grid. Moments rather than
    // the area, because a carving that loses some voxels shrinks the area but not these.
    double var_y = 0;
    for (const auto& p : band) var_y += std::pow(p.y() - torso_xy.y(), 2);
    var_x = var_x / band.size() - vs * vs / 12;
    var_y = var_y / band.size() - vs * vs / 12;
    // Stadium of flat half-width w and radius r: rectangle 2w x 2r plus two half discs.
    auto stadiumVar = [](double w, double r, double* vx, double* vy) {
      const double area = 4 * w * r + M_PI * r * r;
      *vx = (4.0 / 3.0 * w * r * r * r + M_PI * r * r * r * r / 4) / area;
      *vy = (4.0 / 3.0 * w * w * w * r + M_PI * r * r * w * w + 8.0 / 3.0 * w * r * r * r +
             M_PI * r * r * r * r / 4) /
            area;
    };
    double flat_w = 0;
    torso_r = std::sqrt(std::max(3 * var_x, 1e-6));
    for (int outer = 0; outer < 20; ++outer) {
      double lo = 0, hi = 1.0, vx = 0, vy = 0;
      for (int it = 0; it < 50; ++it) {  // var_y grows with w
        const double mid = 0.5 * (lo + hi);
        stadiumVar(mid, torso_r, &vx, &vy);
        (vy < var_y ? lo : hi) = mid;
      }
      flat_w = 0.5 * (lo + hi);
      lo = 0.01;
      hi = 0.5;
      for (int it = 0; it < 50; ++it) {  // var_x grows with r
        const double mid = 0.5 * (lo + hi);
        stadiumVar(flat_w, mid, &vx, &vy);
        (vx < var_x ? lo : hi) = mid;
      }
      torso_r = 0.5 * (lo + hi);
    }
    torso_w = flat_w + torso_r;
    if (y_extent > 0.35 * h)
      return refuse(
          "arms are not extended to the sides (the torso's layers reach too wide): hold the "
          "arms out straight, away from the body");

    // Grow out from the torso: beyond its sides at chest height are the arms, below the
    // crotch the legs, above the shoulders the head. The feet, which point forwards and
    // are no part of the model's shins, are left out of the legs (below 0.1 H).
    for (int s = 0; s < 2; ++s) {
      arm[s].clear();
      leg[s].clear();
    }
    for (const auto& p : local) {
      const double dy = p.y() - torso_xy.y();
      const int side = dy < 0 ? 0 : 1;  // 0 = right (-y)
      if (p.z() > 0.6 * h && std::abs(dy) > torso_w + vs)
        arm[side].push_back(p);
      else if (p.z() < 0.45 * h && p.z() > kFootTop * h)
        leg[side].push_back(p);
    }
    // The legs' axes from the layers where the hull shows them apart (separatedLegs).
    if (const std::string why_not = legsApart(torso_xy.x()); !why_not.empty())
      return refuse(why_not);
    // An arm's fewest voxels: 30 one-inch voxels' volume, and never fewer than 10.
    const double min_arm_voxels = std::max(10.0, 30 * std::pow(0.0254 / vs, 3));
    for (int s = 0; s < 2; ++s) {
      char m[224];
      if (double(arm[s].size()) < min_arm_voxels) {
        std::snprintf(m, sizeof m,
                      "arms are not extended to the sides (no %s arm beside the torso): raise "
                      "the %s arm out to the side, at shoulder height",
                      side_name[s], side_name[s]);
        return refuse(m);
      }
      arm_axis[s] = principalAxis(arm[s]);
      Eigen::Vector3d& d = arm_axis[s].direction;
      if (d.y() * (s == 0 ? -1 : 1) < 0) d = -d;  // outwards
      const double elevation = std::asin(std::clamp(d.z(), -1.0, 1.0));
      if (std::abs(elevation) > options.maxArmElevation) {
        std::snprintf(m, sizeof m,
                      "arms are not extended to the sides (the %s arm is %.0f degrees %s the "
                      "horizontal, at most %.0f): %s the %s arm to shoulder height",
                      side_name[s], std::abs(elevation) * 180 / M_PI,
                      elevation > 0 ? "above" : "below", options.maxArmElevation * 180 / M_PI,
                      elevation > 0 ? "lower" : "raise", side_name[s]);
        return refuse(m);
      }
      if (std::abs(d.y()) < std::cos(0.7)) {
        std::snprintf(m, sizeof m,
                      "arms are not extended to the sides (the %s arm points forwards or "
                      "backwards): stretch the %s arm straight out to the side",
                      side_name[s], side_name[s]);
        return refuse(m);
      }
      if (leg_apart[s].size() < 10) return refuse("legs are not apart: step the feet apart");
      leg_axis[s] = verticalAxis(leg_apart[s]);
      if (leg_axis[s].direction.z() > 0) leg_axis[s].direction = -leg_axis[s].direction;
      const double tilt = std::acos(std::min(1.0, -leg_axis[s].direction.z()));
      if (tilt > options.maxLegTilt && apart_layers * vs < 0.2 * h) {
        std::snprintf(m, sizeof m,
                      "legs are not apart (the hull separates them over only %.0f cm, too little "
                      "to measure the %s leg's direction): step the feet farther apart",
                      100 * apart_layers * vs, side_name[s]);
        return refuse(m);
      }
      if (tilt > options.maxLegTilt) {
        std::snprintf(m, sizeof m,
                      "legs are not upright (the %s leg is %.0f degrees from the vertical, at "
                      "most %.0f): stand on both feet with the legs straight",
                      side_name[s], tilt * 180 / M_PI, options.maxLegTilt * 180 / M_PI);
        return refuse(m);
      }
    }
    if (pass == 1) break;
    // Lateral = the horizontal part of the mean outward arm direction.
    Eigen::Vector2d lateral = (arm_axis[1].direction - arm_axis[0].direction).head<2>();
    if (!(lateral.norm() > 0.5) || lateral.y() < std::cos(0.35) * lateral.norm()) break;
    lateral.normalize();  // in the first body frame; forward = lateral turned by -90 deg
    const Eigen::Vector2d forward_local(lateral.y(), -lateral.x());
    forward2 = (forward_local.x() * forward2 +
                forward_local.y() * Eigen::Vector2d(-forward2.y(), forward2.x()))
                   .normalized();
  }

  // Columns of the torso, keyed by (x, y) cell: lowest and highest voxel.
  struct Column {
    double x, y, low, high;
  };
  std::unordered_map<std::int64_t, Column> columns;
  for (const auto& p : local) {
    if (p.z() < 0.3 * h) continue;
    const std::int64_t key = (std::int64_t(std::lround(p.x() / vs) + (1 << 20)) << 32) |
                             std::int64_t(std::lround(p.y() / vs) + (1 << 20));
    auto [it, fresh] = columns.emplace(key, Column{p.x(), p.y(), p.z(), p.z()});
    if (!fresh) {
      it->second.low = std::min(it->second.low, p.z());
      it->second.high = std::max(it->second.high, p.z());
    }
  }
  const double flat_half = std::max(torso_w - torso_r, 0.0);
  auto rounding = [&](const Column& c) {
    const double u = std::max(std::abs(c.y - torso_xy.y()) - flat_half, 0.0);
    const double x = c.x - torso_xy.x();
    const double q = torso_r * torso_r - x * x - u * u;
    return q > 0.25 * torso_r * torso_r ? std::sqrt(q) : std::nan("");
  };
  // Pelvis height: between the legs the torso's bottom edge shows; the hips sit on its
  // core's lower edge (the model's convention). Shoulders: between the head and the
  // arms the top edge shows.
  std::vector<double> bottoms, tops;
  // The shoulders' columns: from 0.65 of the torso's half width to a voxel inside its side,
  // at least 1.5 voxels wide (at coarse voxels the band starts half a voxel inside).
  double top_hi = torso_w - vs, top_lo = 0.65 * torso_w;
  if (top_hi - top_lo < 1.5 * vs) {
    top_hi = torso_w - 0.5 * vs;
    top_lo = top_hi - 1.5 * vs;
  }
  for (const auto& [key, c] : columns) {
    const double dy = std::abs(c.y - torso_xy.y());
    const double round = rounding(c);
    if (std::isnan(round)) continue;
    // Only near the torso's middle, where the rounding is flat: at its front and back
    // the rounding height changes by centimetres per voxel and the median turns noisy.
    if (dy < 0.75 * vs && c.low < 0.6 * h && std::abs(c.x - torso_xy.x()) < 0.6 * torso_r)
      bottoms.push_back(c.low - 0.5 * vs + round);
    if (dy > top_lo && dy < top_hi && c.high > 0.6 * h) tops.push_back(c.high + 0.5 * vs - round);
  }
  if (bottoms.empty()) return refuse("no torso bottom between the legs");
  if (tops.empty()) return refuse("no shoulders beside the head");
  // The median of the columns no more than 1.5 voxels above the lowest third: the band's
  // columns beyond the shoulders' tops are only ever higher (a raised arm's root, the head
  // at coarse voxels).
  const double tops_low = quantileOf(tops, 1.0 / 3);
  std::vector<double> shoulder_tops;
  for (const double t : tops)
    if (t <= tops_low + 1.5 * vs) shoulder_tops.push_back(t);
  double torso_top = medianOf(shoulder_tops) + torso_r;
  // Either edge can be lost. Where the hull joins the thighs below the crotch (legs close
  // together, or a ring of cameras none of which looks between them: four in the room's
  // corners and a person facing a wall) the column between the legs reaches down past the
  // hips, and the trunk from there to the shoulders comes out longer than any person's
  // (kLongestTrunk). At coarse voxels beside a small head the shoulders' columns hold the
  // head and neck, and their top comes out above any person's (kHighestShoulderTop). The
  // edge that is plausible places the other the default proportion's trunk away; where
  // neither is, both follow the default model's proportions of the stature.
  double pelvis_z = medianOf(bottoms);
  const bool top_plausible = torso_top > kLowestShoulderTop * h && torso_top < kHighestShoulderTop * h;
  const bool hips_plausible = pelvis_z > kLowestHip * h && pelvis_z < kHighestHip * h;
  auto note = [&](const char* what) {
    front_note += std::string(front_note.empty() ? "" : "; ") + what;
  };
  if (!top_plausible && !hips_plausible) {
    pelvis_z = kDefaultHipHeight * h;
    torso_top = pelvis_z + kTrunkCore * h + torso_r;
    note("the hull shows neither the hips nor the shoulders' top clearly (finer voxels, or the "
         "feet farther apart, measure them): both are placed by the usual proportions");
  } else if (!top_plausible) {
    torso_top = pelvis_z + kTrunkCore * h + torso_r;
    note("the hull does not show the shoulders' top beside the head (finer voxels measure it): "
         "it is placed by the trunk's usual length");
  } else if (!hips_plausible || torso_top - torso_r - pelvis_z > kLongestTrunk * h) {
    pelvis_z = torso_top - torso_r - kTrunkCore * h;
    note("the hull joins the thighs below the crotch (step the feet farther apart for a measured "
         "hip height): the hips are placed by the trunk's usual length");
  }

  std::array<SegmentDescription, kSegmentCount> seg = defaultBodyModel(h).segments();
  // Arms: the shoulder (glenohumeral) joint centre is the centre of the humeral head,
  // which sits in the glenoid at the chest wall: on the arm's axis, about one humeral
  // head radius (half the upper arm's radius) beyond the torso's side. Wrist from the
  // forearm's volume; the elbow splits the straight arm by proportion. Each shoulder is
  // placed at its own arm's axis sideways; height and depth are the mean of both arms',
  // whose positions the hull shifts in opposite directions (see the body frame above).
  // Each arm keeps its own length (people's arms differ by a centimetre or two, which the
  // hull resolves); the radii, which the hull's lozenges bias, are the mean of both.
  double upper_len[2] = {0, 0}, fore_len[2] = {0, 0}, r_upper = 0, r_fore = 0;
  Eigen::Vector3d shoulder_point[2], arm_dir[2];
  for (int s = 0; s < 2; ++s) {
    const Axis& a = arm_axis[s];
    const double sign = s == 0 ? -1 : 1;
    double r_ua = 0.05 * h / 1.75;
    Eigen::Vector3d shoulder = a.centroid;
    double length = 0, ra = 0, rf = 0;
    for (int pass = 0; pass < 3; ++pass) {
      const double target_y = torso_xy.y() + sign * (torso_w + 0.5 * r_ua);
      const double t = (target_y - a.centroid.y()) / a.direction.y();
      shoulder = a.centroid + t * a.direction;
      double t_far = 0;
      for (const auto& p : arm[s]) t_far = std::max(t_far, (p - shoulder).dot(a.direction));
      const double fore_area =
          bandArea(arm[s], shoulder, a.direction, 0.65 * t_far, 0.85 * t_far, vs);
      length = distalEnd(arm[s], shoulder, a.direction, 0.85 * t_far, fore_area, vs);
      ra = bandRadius(arm[s], shoulder, a.direction, 0.3 * length, 0.5 * length, vs);
      rf = bandRadius(arm[s], shoulder, a.direction, 0.65 * t_far, 0.85 * t_far, vs);
      r_ua = ra;
    }
    upper_len[s] = kUpperArmFraction * length;
    fore_len[s] = (1 - kUpperArmFraction) * length;
    r_upper += 0.5 * ra;
    r_fore += 0.5 * rf;
    shoulder_point[s] = shoulder;
    arm_dir[s] = a.direction;
  }
  // Legs: hip on the leg's axis at pelvis height; the ankle joint centre where the axis is
  // at the malleoli's height above the floor.
  double thigh_len = 0, shin_len = 0, r_thigh = 0, r_shin = 0;
  Eigen::Vector3d hip_point[2];
  for (int s = 0; s < 2; ++s) {
    const Axis& a = leg_axis[s];
    const double t = (pelvis_z - a.centroid.z()) / a.direction.z();
    const Eigen::Vector3d hip = a.centroid + t * a.direction;
    const double length = (kAnkleHeight * h - pelvis_z) / a.direction.z();
    const double t_far = length;

    thigh_len += 0.5 * kThighFraction * length;
    shin_len += 0.5 * (1 - kThighFraction) * length;
    // From the layers that show the legs apart where the band has them: elsewhere the
    // hull's bridge between joined legs and its ghosts beside them widen the section.
    auto legRadius = [&](double t0, double t1) {
      const double apart = bandRadius(leg_apart[s], hip, a.direction, t0, t1, vs);
      return apart > 0 ? apart : bandRadius(leg[s], hip, a.direction, t0, t1, vs);
    };
    r_thigh += 0.5 * legRadius(0.25 * length, 0.42 * length);
    r_shin += 0.5 * legRadius(0.65 * t_far, 0.85 * t_far);
    hip_point[s] = hip;
  }
  // Head: the voxels above the shoulders; its radius from its widest layers' area.
  double head_top = -1e9;
  std::vector<int> layer_count(64, 0);
  for (const auto& p : local) {
    if (p.z() <= torso_top + vs || std::abs(p.y() - torso_xy.y()) > torso_w) continue;
    head.push_back(p);
    head_top = std::max(head_top, p.z());
  }
  // Ten one-inch voxels' volume, and never fewer than four.
  if (double(head.size()) < std::max(4.0, 10 * std::pow(0.0254 / vs, 3)))
    return refuse(
        "no head above the shoulders (the hull shows too little of it): stand upright, the "
        "head inside the capture volume");
  head_top += 0.5 * vs;
  for (const auto& p : head) {
    const int layer = int((head_top - p.z()) / vs);
    if (layer >= 0 && layer < 64) ++layer_count[layer];
  }
  const int widest = *std::max_element(layer_count.begin(), layer_count.end());
  double r_head = std::sqrt(widest * vs * vs / M_PI);
  // A hull is never thinner than the body, but where few cameras see a part, or a shadow or
  // a ghost joins it, it is far fatter: each radius is kept within kRadiusRange of the
  // default model's for this stature, beyond which no person's limbs go and a model that
  // fat would be pulled by voxels that are not the limb's.
  auto plausibleRadius = [&](double measured, Segment segment) {
    const double d = seg[int(segment)].shape.radius;
    return std::clamp(measured, kRadiusRange[0] * d, kRadiusRange[1] * d);
  };
  r_upper = plausibleRadius(r_upper, Segment::RightUpperArm);
  r_fore = plausibleRadius(r_fore, Segment::RightForearm);
  r_thigh = plausibleRadius(r_thigh, Segment::RightThigh);
  r_shin = plausibleRadius(r_shin, Segment::RightShin);
  r_head = plausibleRadius(r_head, Segment::Head);

  const double plausible_lo = 0.05 * h, plausible_hi = 0.4 * h;
  for (double len : {upper_len[0], upper_len[1], fore_len[0], fore_len[1], thigh_len, shin_len})
    if (!(len > plausible_lo && len < plausible_hi))
      return refuse("limb lengths are implausible for an initialisation pose");

  // Fill the model: limits and topology from the default, geometry measured. The torso
  // frame has its origin midway between the two measured hip centres; hips, shoulders,
  // neck and the trunk's shape sit where they were measured relative to it (a person's
  // shoulders are rarely right above the hips, nor the chest centred on them); then
  // the trunk is cut at the waist into torso and chest.
  const double core_height = torso_top - torso_r - pelvis_z;
  if (!(core_height > 0.1 * h)) return refuse("torso is implausibly short");
  const Eigen::Vector3d pelvis_local = 0.5 * (hip_point[0] + hip_point[1]);
  // The trunk's lean: the line through the torso band's section centres (verticalAxis),
  // seen from the side. A person standing at ease leans by several degrees, and an upright
  // slab around a leaning trunk is fitted by tilting the whole model, which carries the
  // shoulders and neck off the places measured for them (docs/benchmarks.md, "End to
  // end"). So the torso frame is the body frame turned about y by the lean:
  // its z runs along the trunk.
  const Axis trunk = verticalAxis(band);
  const double lean = std::atan(std::clamp(trunk.direction.x() / trunk.direction.z(), -0.35, 0.35));
  const Eigen::Matrix3d body_from_torso =
      Eigen::AngleAxisd(lean, Eigen::Vector3d::UnitY()).toRotationMatrix();
  // Body-frame point -> torso frame.
  auto inTorso = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3d(body_from_torso.transpose() * (p - pelvis_local));
  };
  auto trunkAxisAt = [&](double z) {
    return Eigen::Vector3d(trunk.centroid.x() + std::tan(lean) * (z - trunk.centroid.z()),
                           torso_xy.y(), z);
  };
  SegmentDescription& torso = seg[int(Segment::Torso)];
  const Eigen::Vector3d core_bottom = inTorso(trunkAxisAt(pelvis_z));
  const Eigen::Vector3d core_top = inTorso(trunkAxisAt(pelvis_z + core_height));
  torso.shape.coreCentre = 0.5 * (core_bottom + core_top);
  torso.shape.coreHalfExtent = {0, std::max(torso_w - torso_r, 0.0),
                                0.5 * (core_top - core_bottom).norm()};
  torso.shape.radius = torso_r;
  // Neck: the head and neck turn about the cervicothoracic junction (C7/T1), at the
  // height of the shoulder joints; the head's core is measured from there.
  Eigen::Vector2d head_xy = Eigen::Vector2d::Zero();
  for (const auto& p : head) head_xy += p.head<2>();
  head_xy /= double(head.size());
  const double neck_z = 0.5 * (shoulder_point[0].z() + shoulder_point[1].z());
  SegmentDescription& hd = seg[int(Segment::Head)];
  hd.placement = inTorso({head_xy.x(), head_xy.y(), neck_z});
  const double head_core_top = head_top - r_head - neck_z;
  const double head_core_bottom = std::min(torso_top - neck_z + 0.5 * r_head, head_core_top);
  hd.shape.coreCentre = {0, 0, 0.5 * (head_core_top + head_core_bottom)};
  hd.shape.coreHalfExtent = {0, 0, 0.5 * (head_core_top - head_core_bottom)};
  hd.shape.radius = r_head;
  auto limb = [&](Segment sgm, double len, double radius) {
    SegmentDescription& d = seg[int(sgm)];
    d.length = len;
    d.shape.coreCentre = {0, 0, -len / 2};
    d.shape.coreHalfExtent = {0, 0, len / 2};
    d.shape.radius = radius;
  };
  for (int s = 0; s < 2; ++s) {
    const Segment ua = s == 0 ? Segment::RightUpperArm : Segment::LeftUpperArm;
    const Segment fa = s == 0 ? Segment::RightForearm : Segment::LeftForearm;
    const Segment th = s == 0 ? Segment::RightThigh : Segment::LeftThigh;
    const Segment sh = s == 0 ? Segment::RightShin : Segment::LeftShin;
    limb(ua, upper_len[s], r_upper);
    // Left and right joints share depth (and the shoulders height): see above.
    Eigen::Vector3d shoulder = shoulder_point[s], hip = hip_point[s];
    shoulder.x() = 0.5 * (shoulder_point[0].x() + shoulder_point[1].x());
    shoulder.z() = 0.5 * (shoulder_point[0].z() + shoulder_point[1].z());
    hip.x() = pelvis_local.x();
    limb(fa, fore_len[s], r_fore);
    limb(th, thigh_len, r_thigh);
    limb(sh, shin_len, r_shin);
    seg[int(ua)].placement = inTorso(shoulder);
    seg[int(fa)].placement = {0, 0, -upper_len[s]};
    seg[int(th)].placement = inTorso(hip);
    seg[int(sh)].placement = {0, 0, -thigh_len};
  }
  splitTrunk(seg, kWaistFraction, options.rigidTorso);
  AcquisitionResult result;
  try {
    result.model.emplace(seg);
  } catch (const std::exception& e) {
    return refuse(std::string("measured body is inconsistent: ") + e.what());
  }

  // Initial pose: torso at the pelvis, leaning with the trunk; limbs along their axes,
  // the head upright.
  Pose& pose = result.pose;
  const Eigen::Matrix3d torso_from_body = body_from_torso.transpose();
  pose.torsoPosition = body_origin + world_from_body * pelvis_local;
  pose.torsoRotation = Eigen::Quaterniond(world_from_body * body_from_torso);
  pose.jointRotation[int(Segment::Head)] = Eigen::Quaterniond(torso_from_body);
  pose.jointRotation[int(Segment::RightUpperArm)] = swingTo(torso_from_body * arm_dir[0]);
  pose.jointRotation[int(Segment::LeftUpperArm)] = swingTo(torso_from_body * arm_dir[1]);
  pose.jointRotation[int(Segment::RightThigh)] = swingTo(torso_from_body * leg_axis[0].direction);
  pose.jointRotation[int(Segment::LeftThigh)] = swingTo(torso_from_body * leg_axis[1].direction);
  clampToLimits(*result.model, &pose);
  result.note = front_note;
  return result;
}

}  // namespace hulltrack
