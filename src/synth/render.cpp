// CPU ray casting of body primitives through each camera's full model (see synth.hpp).
//
// Why ray casting rather than rasterising triangles: every pixel's ray comes from
// Camera::rayDirection, i.e. through the inverse of the exact distortion, so a rendered
// image agrees with cv::projectPoints wherever the body is (a rasteriser would bend only
// its vertices). Why tiles with ray cones rather than projected bounding boxes: under
// strong distortion the projection of a box is not bounded by its projected corners; the
// cone of a tile's rays against a primitive's bounding sphere is exact for any lens.
#include <fmt/core.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/core/utility.hpp>
#include <random>

#include "hulltrack/error.hpp"
#include "hulltrack/synth.hpp"

namespace hulltrack {
namespace {

constexpr int kTile = 16;
constexpr int kNoiseTableBits = 20;
constexpr std::size_t kNoiseTableMask = (std::size_t{1} << kNoiseTableBits) - 1;

// One colour per body part (BGR), saturated so that none is near a grey background.
const std::array<cv::Vec3b, kBodyPartCount> kPartColours = {
    cv::Vec3b(60, 60, 200),   cv::Vec3b(40, 40, 150),  cv::Vec3b(120, 160, 220),
    cv::Vec3b(110, 170, 235), cv::Vec3b(200, 120, 40), cv::Vec3b(40, 180, 60),
    cv::Vec3b(230, 160, 60),  cv::Vec3b(60, 220, 90),  cv::Vec3b(120, 170, 230),
    cv::Vec3b(120, 170, 230), cv::Vec3b(180, 60, 160), cv::Vec3b(40, 200, 200),
    cv::Vec3b(220, 90, 200),  cv::Vec3b(70, 230, 230), cv::Vec3b(50, 50, 50),
    cv::Vec3b(90, 90, 90)};

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// A primitive prepared for intersection, single precision (enough for sub-micron hits at a
// few metres), with its bounding sphere.
struct Solid {
  bool capsule;
  int part;
  Eigen::Vector3f a, ba;  // capsule: start and (end - start)
  float baba, radius;
  Eigen::Vector3f centre;   // ellipsoid centre
  Eigen::Matrix3f to_unit;  // world offset -> unit-sphere coordinates (diag(1/semi) axes^T)
  Eigen::Vector3f bound_centre;
  float bound_radius;
};

Solid prepare(const BodyPrimitive& p) {
  Solid s{};
  s.part = static_cast<int>(p.part);
  if (p.shape == BodyPrimitive::Shape::Capsule && (p.b - p.a).norm() > 1e-9) {
    s.capsule = true;
    s.a = p.a.cast<float>();
    s.ba = (p.b - p.a).cast<float>();
    s.baba = s.ba.squaredNorm();
    s.radius = static_cast<float>(p.radius);
    s.bound_centre = (0.5 * (p.a + p.b)).cast<float>();
    s.bound_radius = static_cast<float>(0.5 * (p.b - p.a).norm() + p.radius);
  } else {
    // A degenerate capsule is a sphere.
    const bool sphere_from_capsule = p.shape == BodyPrimitive::Shape::Capsule;
    const Eigen::Vector3d centre = sphere_from_capsule ? p.a : p.centre;
    const Eigen::Vector3d semi =
        sphere_from_capsule ? Eigen::Vector3d::Constant(p.radius) : p.semi_axes;
    if ((semi.array() <= 0).any()) throw Error("body primitive with a non-positive size");
    s.capsule = false;
    s.centre = centre.cast<float>();
    const Eigen::Matrix3d axes = sphere_from_capsule ? Eigen::Matrix3d::Identity() : p.axes;
    s.to_unit = (semi.cwiseInverse().asDiagonal() * axes.transpose()).cast<float>();
    s.bound_centre = s.centre;
    s.bound_radius = static_cast<float>(semi.maxCoeff());
  }
  return s;
}

// Nearest ray parameter t > 0 where origin + t * dir enters the solid (dir unit), or -1;
// `normal` receives the outward unit normal there.
float intersect(const Solid& s, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                Eigen::Vector3f* normal) {
  if (s.capsule) {
    // Capsule = cylinder + two hemispherical caps (after I. Quilez' closed form).
    const Eigen::Vector3f oa = origin - s.a;
    const float bard = s.ba.dot(dir), baoa = s.ba.dot(oa), rdoa = dir.dot(oa), oaoa = oa.dot(oa);
    const float qa = s.baba - bard * bard;
    const float qb = s.baba * rdoa - baoa * bard;
    const float qc = s.baba * oaoa - baoa * baoa - s.radius * s.radius * s.baba;
    const float h = qb * qb - qa * qc;
    if (h < 0) return -1;
    if (qa > 1e-9f * s.baba) {  // not parallel to the axis: try the cylinder first
      const float t = (-qb - std::sqrt(h)) / qa;
      const float y = baoa + t * bard;
      if (y > 0 && y < s.baba) {
        if (t <= 0) return -1;
        if (normal) *normal = (oa + t * dir - s.ba * (y / s.baba)) / s.radius;
        return t;
      }
    }
    // Otherwise the nearer of the two end spheres.
    float best = -1;
    for (int end = 0; end < 2; ++end) {
      const Eigen::Vector3f oc = end == 0 ? oa : Eigen::Vector3f(oa - s.ba);
      const float b = dir.dot(oc), c = oc.dot(oc) - s.radius * s.radius;
      const float disc = b * b - c;
      if (disc <= 0) continue;
      const float t = -b - std::sqrt(disc);
      if (t > 0 && (best < 0 || t < best)) {
        best = t;
        if (normal) *normal = (oc + t * dir) / s.radius;
      }
    }
    return best;
  }
  const Eigen::Vector3f o = s.to_unit * (origin - s.centre);
  const Eigen::Vector3f d = s.to_unit * dir;
  const float a = d.dot(d), b = o.dot(d), c = o.dot(o) - 1;
  const float h = b * b - a * c;
  if (h < 0) return -1;
  const float t = (-b - std::sqrt(h)) / a;
  if (t <= 0) return -1;
  if (normal) *normal = (s.to_unit.transpose() * (o + t * d)).normalized();
  return t;
}

struct CameraTables {
  int width = 0, height = 0, tiles_x = 0, tiles_y = 0;
  Eigen::Vector3f origin;
  std::vector<Eigen::Vector3f> rays;       // per pixel, row-major, unit, world frame
  std::vector<Eigen::Vector3f> tile_axis;  // per tile, unit
  std::vector<float> tile_half_angle;      // per tile, radians, covers every pixel ray
};

// Whether a sphere can meet any ray of a cone (apex `origin`).
bool coneMeetsSphere(const Eigen::Vector3f& origin, const Eigen::Vector3f& axis, float half_angle,
                     const Eigen::Vector3f& centre, float radius) {
  const Eigen::Vector3f v = centre - origin;
  const float distance = v.norm();
  if (distance <= radius) return true;
  const float angle = std::acos(std::clamp(v.dot(axis) / distance, -1.0f, 1.0f));
  return angle <= half_angle + std::asin(radius / distance) + 1e-4f;
}

}  // namespace

struct BodyRenderer::Impl {
  Rig rig;
  RenderOptions options;
  std::vector<CameraTables> cameras;
  std::vector<std::int16_t> noise;  // round(sigma * N(0,1)), indexed with per-row offsets
  int total_tiles = 0;
  std::vector<int> first_tile;  // per camera

  void paint(const std::vector<Solid>& solids, const std::vector<Solid>& shadow_casters,
             const std::vector<Solid>& shadow_bounds, const std::vector<cv::Mat>& backgrounds,
             std::uint64_t frame_key, std::vector<cv::Mat>& images, std::vector<cv::Mat>* masks,
             bool empty) const;
};

BodyRenderer::BodyRenderer(const Rig& rig, const RenderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  rig.validate();
  if (!(options.noise_sigma >= 0) || options.noise_sigma > 100)
    throw Error(fmt::format("render options: noise sigma {} must be in [0, 100] grey levels",
                            options.noise_sigma));
  if (!(std::abs(options.up.norm() - 1) < 1e-6))
    throw Error("render options: 'up' must be a unit vector");
  if (!(options.up.dot(options.light_direction.normalized()) > 0.05))
    throw Error("render options: the light must be above the floor (up . light_direction > 0.05)");
  if (!(options.shadow_factor >= 0 && options.shadow_factor <= 1))
    throw Error("render options: shadow_factor must be in [0, 1]");
  impl_->rig = rig;
  impl_->options = options;
  impl_->options.light_direction.normalize();
  for (const Camera& cam : rig.cameras) {
    CameraTables t;
    t.width = cam.width;
    t.height = cam.height;
    t.tiles_x = (cam.width + kTile - 1) / kTile;
    t.tiles_y = (cam.height + kTile - 1) / kTile;
    t.origin = cam.centre().cast<float>();
    t.rays.resize(static_cast<std::size_t>(cam.width) * cam.height);
    impl_->first_tile.push_back(impl_->total_tiles);
    impl_->cameras.push_back(std::move(t));
    impl_->total_tiles += impl_->cameras.back().tiles_x * impl_->cameras.back().tiles_y;
  }
  // Ray tables: one undistortion per pixel, once per rig; rows in parallel.
  for (std::size_t c = 0; c < rig.size(); ++c) {
    CameraTables& t = impl_->cameras[c];
    const Camera& cam = rig.cameras[c];
    cv::parallel_for_(cv::Range(0, cam.height), [&](const cv::Range& rows) {
      for (int v = rows.start; v < rows.end; ++v)
        for (int u = 0; u < cam.width; ++u)
          t.rays[static_cast<std::size_t>(v) * cam.width + u] =
              cam.rayDirection(Eigen::Vector2d(u, v)).cast<float>();
    });
    t.tile_axis.resize(t.tiles_x * t.tiles_y);
    t.tile_half_angle.resize(t.tiles_x * t.tiles_y);
    for (int ty = 0; ty < t.tiles_y; ++ty)
      for (int tx = 0; tx < t.tiles_x; ++tx) {
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        const int u1 = std::min(cam.width, (tx + 1) * kTile),
                  v1 = std::min(cam.height, (ty + 1) * kTile);
        for (int v = ty * kTile; v < v1; ++v)
          for (int u = tx * kTile; u < u1; ++u) sum += t.rays[v * cam.width + u];
        const Eigen::Vector3f axis = sum.normalized();
        float min_cos = 1;
        for (int v = ty * kTile; v < v1; ++v)
          for (int u = tx * kTile; u < u1; ++u)
            min_cos = std::min(min_cos, axis.dot(t.rays[v * cam.width + u]));
        t.tile_axis[ty * t.tiles_x + tx] = axis;
        t.tile_half_angle[ty * t.tiles_x + tx] = std::acos(std::clamp(min_cos, -1.0f, 1.0f));
      }
  }
  if (options.noise_sigma > 0) {
    std::mt19937_64 rng(options.seed);
    std::normal_distribution<double> gauss(0.0, options.noise_sigma);
    impl_->noise.resize(kNoiseTableMask + 1);
    for (auto& n : impl_->noise)
      n = static_cast<std::int16_t>(std::lround(std::clamp(gauss(rng), -255.0, 255.0)));
  }
}

BodyRenderer::~BodyRenderer() = default;

const Rig& BodyRenderer::rig() const { return impl_->rig; }

void BodyRenderer::Impl::paint(const std::vector<Solid>& solids,
                               const std::vector<Solid>& shadow_casters,
                               const std::vector<Solid>& shadow_bounds,
                               const std::vector<cv::Mat>& backgrounds, std::uint64_t frame_key,
                               std::vector<cv::Mat>& images, std::vector<cv::Mat>* masks,
                               bool empty) const {
  if (backgrounds.size() != rig.size())
    throw Error(
        fmt::format("render: {} background images for {} cameras", backgrounds.size(), rig.size()));
  images.resize(rig.size());
  if (masks) masks->resize(rig.size());
  for (std::size_t c = 0; c < rig.size(); ++c) {
    const Camera& cam = rig.cameras[c];
    const cv::Mat& bg = backgrounds[c];
    if (bg.type() != CV_8UC3 || bg.cols != cam.width || bg.rows != cam.height)
      throw Error(
          fmt::format("render: background of camera '{}' is {}x{} type {}, the camera is "
                      "{}x{} (BGR8 needed)",
                      cam.name, bg.cols, bg.rows, bg.type(), cam.width, cam.height));
    images[c].create(cam.height, cam.width, CV_8UC3);
    if (masks) (*masks)[c].create(cam.height, cam.width, CV_8UC1);
  }
  const Eigen::Vector3f light = options.light_direction.cast<float>();
  const Eigen::Vector3f up = options.up.cast<float>();
  const float shade_floor = static_cast<float>(options.shadow_factor);
  const int camouflaged =
      options.camouflaged_part ? static_cast<int>(*options.camouflaged_part) : -1;
  const int camouflage = static_cast<int>(std::lround(options.camouflage_offset));
  const bool noisy = !noise.empty();

  cv::parallel_for_(cv::Range(0, total_tiles), [&](const cv::Range& range) {
    std::vector<int> hits, shadows;
    for (int tile = range.start; tile < range.end; ++tile) {
      std::size_t c = 0;
      while (c + 1 < rig.size() && tile >= first_tile[c + 1]) ++c;
      const CameraTables& t = cameras[c];
      const int local = tile - first_tile[c];
      const int tx = local % t.tiles_x, ty = local / t.tiles_x;
      hits.clear();
      shadows.clear();
      if (!empty) {
        for (std::size_t s = 0; s < solids.size(); ++s)
          if (coneMeetsSphere(t.origin, t.tile_axis[local], t.tile_half_angle[local],
                              solids[s].bound_centre, solids[s].bound_radius))
            hits.push_back(static_cast<int>(s));
        for (std::size_t s = 0; s < shadow_bounds.size(); ++s)
          if (coneMeetsSphere(t.origin, t.tile_axis[local], t.tile_half_angle[local],
                              shadow_bounds[s].bound_centre, shadow_bounds[s].bound_radius))
            shadows.push_back(static_cast<int>(s));
      }
      const cv::Mat& bg = backgrounds[c];
      cv::Mat& image = images[c];
      const int u0 = tx * kTile, u1 = std::min(t.width, u0 + kTile);
      const int v0 = ty * kTile, v1 = std::min(t.height, v0 + kTile);
      for (int v = v0; v < v1; ++v) {
        const cv::Vec3b* bg_row = bg.ptr<cv::Vec3b>(v);
        cv::Vec3b* out_row = image.ptr<cv::Vec3b>(v);
        std::uint8_t* mask_row = masks ? (*masks)[c].ptr<std::uint8_t>(v) : nullptr;
        const std::size_t noise_row =
            noisy ? splitmix(splitmix(options.seed ^ frame_key * 0x100000001B3ull) ^ (c << 20) ^
                             std::uint64_t(v))
                  : 0;
        for (int u = u0; u < u1; ++u) {
          int colour[3] = {bg_row[u][0], bg_row[u][1], bg_row[u][2]};
          bool foreground = false;
          if (!hits.empty() || !shadows.empty()) {
            const Eigen::Vector3f& dir = t.rays[static_cast<std::size_t>(v) * t.width + u];
            float nearest = std::numeric_limits<float>::max();
            int part = -1;
            Eigen::Vector3f normal, n;
            for (int s : hits) {
              const float hit = intersect(solids[s], t.origin, dir, &n);
              if (hit > 0 && hit < nearest) nearest = hit, part = solids[s].part, normal = n;
            }
            if (part >= 0) {
              foreground = true;
              if (part == camouflaged) {
                for (int k = 0; k < 3; ++k) colour[k] += camouflage;
              } else {
                // Flat colour per segment under a headlight, as Open Inventor's default
                // viewer lit the paper's synthetic views.
                const float light_amount = 0.55f + 0.45f * std::abs(normal.dot(dir));
                for (int k = 0; k < 3; ++k)
                  colour[k] = static_cast<int>(kPartColours[part][k] * light_amount + 0.5f);
              }
            } else if (!shadows.empty() && up.dot(dir) < 0 && up.dot(t.origin) > 0) {
              const Eigen::Vector3f floor_point =
                  t.origin + dir * (-up.dot(t.origin) / up.dot(dir));
              for (int s : shadows)
                if ((floor_point - shadow_bounds[s].bound_centre).squaredNorm() <=
                        shadow_bounds[s].bound_radius * shadow_bounds[s].bound_radius &&
                    intersect(shadow_casters[s], floor_point, light, nullptr) > 0) {
                  for (int k = 0; k < 3; ++k)
                    colour[k] = static_cast<int>(colour[k] * shade_floor + 0.5f);
                  break;
                }
            }
          }
          if (noisy)
            for (int k = 0; k < 3; ++k)
              colour[k] += noise[(noise_row + std::size_t(u) * 3 + k) & kNoiseTableMask];
          for (int k = 0; k < 3; ++k) out_row[u][k] = cv::saturate_cast<std::uint8_t>(colour[k]);
          if (mask_row) mask_row[u] = foreground ? 255 : 0;
        }
      }
    }
  });
}

void BodyRenderer::render(const std::vector<BodyPrimitive>& body,
                          const std::vector<cv::Mat>& backgrounds, std::uint64_t frame_key,
                          std::vector<cv::Mat>& images, std::vector<cv::Mat>* masks) const {
  std::vector<Solid> solids, shadow_bounds;
  solids.reserve(body.size());
  for (const BodyPrimitive& p : body) solids.push_back(prepare(p));
  if (impl_->options.shadows) {
    // The shadow of a bounding sphere on the floor lies in the sphere of radius
    // r / cos(light angle from the vertical) about the centre's shadow.
    const Eigen::Vector3f light = impl_->options.light_direction.cast<float>();
    const Eigen::Vector3f up = impl_->options.up.cast<float>();
    for (const Solid& s : solids) {
      Solid bound = s;
      bound.bound_centre = s.bound_centre - light * (up.dot(s.bound_centre) / up.dot(light));
      bound.bound_radius = s.bound_radius / up.dot(light);
      shadow_bounds.push_back(bound);
    }
  }
  impl_->paint(solids, solids, shadow_bounds, backgrounds, frame_key, images, masks, false);
}

void BodyRenderer::renderEmpty(const std::vector<cv::Mat>& backgrounds, std::uint64_t frame_key,
                               std::vector<cv::Mat>& images) const {
  impl_->paint({}, {}, {}, backgrounds, frame_key, images, nullptr, true);
}

}  // namespace hulltrack
