#include "common/synth/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/geometry/random.h"
#include "common/util/error.h"
#include "common/util/options.h"

namespace dpba {
namespace synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kRoomSurfaces = 6;
constexpr int kBoxSurfaces = 6;
constexpr int kFloorSurface = 4;  // axis z, negative side
// Rays closer to parallel with a box slab than this are treated as parallel.
constexpr double kParallelEpsilon = 1e-12;
// A box is placed at most this many times its requested count of tries.
constexpr int kPlacementTriesPerBox = 200;
// Boxes keep this gap to the walls and to each other, m.
constexpr double kBoxGap = 0.1;
// Octaves fade out between these ratios of wavelength to footprint.
constexpr double kOctaveFadeStart = 1.5;
constexpr double kOctaveFadeEnd = 3.0;
// Soft edges are at least this many footprints wide, so that bilinear
// interpolation of the image follows them.
constexpr double kEdgeFootprints = 2.0;
// Features fade out between these ratios of their size to the footprint.
constexpr double kFeatureFadeStart = 0.5;
constexpr double kFeatureFadeEnd = 2.0;
// Soft edges are at most this wide, in cell units, so features stay inside
// their cell.
constexpr double kMaxEdgeInCell = 0.1;
// rad, rotation between successive noise octaves.
constexpr double kOctaveRotation = 0.9;
// Seam value between radiance_min (0) and radiance_max (1).
constexpr double kSeamLevel = 0.3;
// Grout lines are this fraction of the feature contrast.
constexpr double kGroutContrast = 0.7;

// Low-bias 32-bit integer hash (lowbias32).
inline uint32_t Hash32(uint32_t h) {
  h ^= h >> 16;
  h *= 0x7feb352dU;
  h ^= h >> 15;
  h *= 0x846ca68bU;
  h ^= h >> 16;
  return h;
}

inline uint32_t LatticeHash(uint32_t key, int32_t x, int32_t y) {
  return Hash32(key + static_cast<uint32_t>(x) * 0x8da6b343U +
                static_cast<uint32_t>(y) * 0xd8163841U);
}

// floor() without a libm call (x86-64 baseline has no rounding instruction).
inline int32_t FastFloor(double x) {
  const int32_t i = static_cast<int32_t>(x);
  return x < i ? i - 1 : i;
}

inline double Unit(uint32_t h) { return (h >> 8) * (1.0 / 16777216.0); }

inline double SmoothStep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

struct Gradient {
  double x;
  double y;
};

// 16 unit gradients, evenly spaced in angle.
const Gradient* GradientTable() {
  static const Gradient* table = [] {
    static Gradient g[16];
    for (int i = 0; i < 16; ++i) {
      const double angle = 2.0 * kPi * (i + 0.5) / 16.0;
      g[i] = {std::cos(angle), std::sin(angle)};
    }
    return g;
  }();
  return table;
}

// 2D gradient (Perlin) noise, about [-1, 1].
double GradientNoise(uint32_t key, double x, double y) {
  const Gradient* table = GradientTable();
  const int32_t ix = FastFloor(x);
  const int32_t iy = FastFloor(y);
  const double dx = x - ix;
  const double dy = y - iy;
  const auto corner = [&](int32_t cx, int32_t cy, double ox, double oy) {
    const Gradient& g = table[LatticeHash(key, ix + cx, iy + cy) & 15U];
    return g.x * ox + g.y * oy;
  };
  const double n00 = corner(0, 0, dx, dy);
  const double n10 = corner(1, 0, dx - 1.0, dy);
  const double n01 = corner(0, 1, dx, dy - 1.0);
  const double n11 = corner(1, 1, dx - 1.0, dy - 1.0);
  const double u = dx * dx * dx * (dx * (dx * 6.0 - 15.0) + 10.0);
  const double v = dy * dy * dy * (dy * (dy * 6.0 - 15.0) + 10.0);
  const double nx0 = n00 + u * (n10 - n00);
  const double nx1 = n01 + u * (n11 - n01);
  return 1.4 * (nx0 + v * (nx1 - nx0));
}

// Cubic soft clip of x to [-1, 1], smooth at +-1.5.
inline double SoftClip(double x) {
  if (x >= 1.5) return 1.0;
  if (x <= -1.5) return -1.0;
  return x - (4.0 / 27.0) * x * x * x;
}

// Distance from p to the segment a-b.
double SegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - a - t * ab).norm();
}

}  // namespace

bool TextureOptions::Check(std::string* why) const {
  const auto in_unit_interval = [](double x) { return x >= 0.0 && x <= 1.0; };
  return CheckFields(min_wavelength > 0.0 && max_wavelength >= min_wavelength,
                     {{"min_wavelength", min_wavelength},
                      {"max_wavelength", max_wavelength}},
                     "0 < min_wavelength <= max_wavelength", why) &&
         CheckFields(!(max_wavelength / min_wavelength > 1e4),
                     {{"min_wavelength", min_wavelength},
                      {"max_wavelength", max_wavelength}},
                     "max_wavelength / min_wavelength <= 1e4", why) &&
         CheckField(persistence > 0.0 && persistence <= 1.0, "persistence",
                    "in (0, 1]", persistence, why) &&
         CheckField(noise_contrast >= 0.0, "noise_contrast", ">= 0",
                    noise_contrast, why) &&
         CheckField(feature_contrast >= 0.0, "feature_contrast", ">= 0",
                    feature_contrast, why) &&
         CheckField(blob_cell > 0.0, "blob_cell", "> 0", blob_cell, why) &&
         CheckField(detail_cell > 0.0, "detail_cell", "> 0", detail_cell,
                    why) &&
         CheckField(in_unit_interval(blob_density), "blob_density", "in [0, 1]",
                    blob_density, why) &&
         CheckField(in_unit_interval(detail_density), "detail_density",
                    "in [0, 1]", detail_density, why) &&
         CheckField(edge_width > 0.0, "edge_width", "> 0", edge_width, why) &&
         CheckField(line_width > 0.0, "line_width", "> 0", line_width, why) &&
         CheckField(tile_size >= 0.0, "tile_size", ">= 0", tile_size, why) &&
         CheckField(seam_width >= 0.0, "seam_width", ">= 0", seam_width, why) &&
         CheckFields(
             radiance_min >= 0.0 && radiance_min < radiance_max &&
                 radiance_max <= 255.0,
             {{"radiance_min", radiance_min}, {"radiance_max", radiance_max}},
             "0 <= radiance_min < radiance_max <= 255", why);
}

bool SceneOptions::Check(std::string* why) const {
  return CheckField(room_size.size() == 3, "room_size",
                    "a list of 3 entries (x, y, z)", room_size, why) &&
         CheckField(std::all_of(room_size.begin(), room_size.end(),
                                [](double s) { return s > 0.5; }),
                    "room_size", "> 0.5 m in every entry", room_size, why) &&
         CheckField(num_boxes >= 0 && num_boxes <= 1000, "num_boxes",
                    "in [0, 1000]", num_boxes, why) &&
         CheckFields(
             box_size_min > 0.0 && box_size_min <= box_size_max,
             {{"box_size_min", box_size_min}, {"box_size_max", box_size_max}},
             "0 < box_size_min <= box_size_max", why) &&
         CheckFields(box_height_min > 0.0 && box_height_min <= box_height_max,
                     {{"box_height_min", box_height_min},
                      {"box_height_max", box_height_max}},
                     "0 < box_height_min <= box_height_max", why) &&
         CheckField(clearance >= 0.0, "clearance", ">= 0", clearance, why) &&
         texture.Check(why);
}

Scene::Scene(const SceneOptions& options, uint64_t seed,
             const std::vector<Vec3>& keep_clear_world)
    : options_(options) {
  std::string why;
  if (!options_.Check(&why)) ThrowInputError("scene options", 0, "scene", why);
  const Vec3 size(options_.room_size[0], options_.room_size[1],
                  options_.room_size[2]);
  room_min_ = Vec3(-0.5 * size.x(), -0.5 * size.y(), 0.0);
  room_max_ = Vec3(0.5 * size.x(), 0.5 * size.y(), size.z());

  Rng rng(seed, Stream::kScene, 0);
  const int max_tries = kPlacementTriesPerBox * std::max(1, options_.num_boxes);
  for (int attempt = 0; attempt < max_tries &&
                        static_cast<int>(boxes_.size()) < options_.num_boxes;
       ++attempt) {
    Box box;
    const double sx = rng.Uniform(options_.box_size_min, options_.box_size_max);
    const double sy = rng.Uniform(options_.box_size_min, options_.box_size_max);
    const double sz =
        std::min(rng.Uniform(options_.box_height_min, options_.box_height_max),
                 size.z() - kBoxGap);
    box.half_size = 0.5 * Vec3(sx, sy, sz);
    box.yaw = rng.Uniform(0.0, 0.5 * kPi);
    const double radius = box.half_size.head<2>().norm();
    const double x_lo = room_min_.x() + radius + kBoxGap;
    const double y_lo = room_min_.y() + radius + kBoxGap;
    const double x_hi = room_max_.x() - radius - kBoxGap;
    const double y_hi = room_max_.y() - radius - kBoxGap;
    const double x = rng.Uniform(x_lo, x_hi);
    const double y = rng.Uniform(y_lo, y_hi);
    if (!(x_lo < x_hi) || !(y_lo < y_hi)) continue;
    box.center = Vec3(x, y, box.half_size.z());

    bool free = true;
    for (const Box& other : boxes_) {
      const double other_radius = other.half_size.head<2>().norm();
      if ((other.center.head<2>() - box.center.head<2>()).norm() <
          radius + other_radius + kBoxGap) {
        free = false;
        break;
      }
    }
    const Mat3 world_from_box =
        Eigen::AngleAxisd(box.yaw, Vec3::UnitZ()).toRotationMatrix();
    for (size_t i = 0; free && i < keep_clear_world.size(); ++i) {
      const Vec3 local =
          world_from_box.transpose() * (keep_clear_world[i] - box.center);
      const Vec3 outside =
          (local.cwiseAbs() - box.half_size).cwiseMax(Vec3::Zero());
      if (outside.norm() < options_.clearance) free = false;
    }
    if (!free) continue;
    boxes_.push_back(box);
    placed_.push_back(
        {box, std::cos(box.yaw), std::sin(box.yaw), radius, radius * radius});
  }

  const TextureOptions& texture = options_.texture;
  double norm2 = 0.0;
  double amplitude = 1.0;
  for (double wavelength = texture.max_wavelength;
       wavelength >= texture.min_wavelength * (1.0 - 1e-9);
       wavelength *= 0.5, amplitude *= texture.persistence) {
    // Each octave is rotated against the last to hide the lattice.
    const double angle = kOctaveRotation * static_cast<double>(octaves_.size());
    Octave octave;
    octave.wavelength = wavelength;
    octave.amplitude = amplitude;
    octave.frequency_x = Vec2(std::cos(angle), -std::sin(angle)) / wavelength;
    octave.frequency_y = Vec2(std::sin(angle), std::cos(angle)) / wavelength;
    octaves_.push_back(octave);
    norm2 += amplitude * amplitude;
  }
  for (Octave& octave : octaves_) octave.amplitude /= std::sqrt(norm2);

  const double mid = 0.5 * (texture.radiance_min + texture.radiance_max);
  const double half = 0.5 * (texture.radiance_max - texture.radiance_min);
  const int num_surfaces =
      kRoomSurfaces + kBoxSurfaces * static_cast<int>(boxes_.size());
  surfaces_.resize(num_surfaces);
  for (int i = 0; i < num_surfaces; ++i) {
    Rng surface_rng(seed, Stream::kScene, 1 + static_cast<uint64_t>(i));
    Surface& surface = surfaces_[i];
    surface.key =
        static_cast<uint32_t>(StreamSeed(seed, Stream::kScene, 1000000 + i));
    surface.base = mid + half * surface_rng.Uniform(-0.35, 0.35);
    surface.contrast = surface_rng.Uniform(0.7, 1.3);
    surface.offset =
        Vec2(surface_rng.Uniform(0.0, 100.0), surface_rng.Uniform(0.0, 100.0));
    surface.tiled = i == kFloorSurface && texture.tile_size > 0.0;
    const int face = i < kRoomSurfaces ? i : (i - kRoomSurfaces) % kBoxSurfaces;
    const int axis = face / 2;
    const Vec3 extent =
        i < kRoomSurfaces
            ? size
            : Vec3(2.0 * boxes_[(i - kRoomSurfaces) / kBoxSurfaces].half_size);
    surface.extent = Vec2(extent[axis == 0 ? 1 : 0], extent[axis == 2 ? 1 : 2]);
  }
}

bool Scene::CastRay(const Vec3& origin, const Vec3& direction,
                    RayHit* hit) const {
  // The room, from inside: the nearest exit face.
  double t_best = std::numeric_limits<double>::infinity();
  int axis_best = -1;
  bool positive_best = false;
  for (int k = 0; k < 3; ++k) {
    if (origin[k] < room_min_[k] || origin[k] > room_max_[k]) return false;
    if (direction[k] > kParallelEpsilon) {
      const double t = (room_max_[k] - origin[k]) / direction[k];
      if (t < t_best) {
        t_best = t;
        axis_best = k;
        positive_best = true;
      }
    } else if (direction[k] < -kParallelEpsilon) {
      const double t = (room_min_[k] - origin[k]) / direction[k];
      if (t < t_best) {
        t_best = t;
        axis_best = k;
        positive_best = false;
      }
    }
  }
  if (axis_best < 0) return false;
  int box_best = -1;

  // The boxes, by slab intersection in each box's frame, after a cull by
  // the distance of the ray's ground-plane line to the box's circumcircle.
  const double xy_norm2 = direction.head<2>().squaredNorm();
  for (size_t b = 0; b < placed_.size(); ++b) {
    const PlacedBox& placed = placed_[b];
    const double cx = placed.box.center.x() - origin.x();
    const double cy = placed.box.center.y() - origin.y();
    const double cross = cx * direction.y() - cy * direction.x();
    if (cross * cross > placed.radius2 * xy_norm2 ||
        cx * direction.x() + cy * direction.y() < -placed.radius) {
      continue;
    }
    const Vec3 o = placed.ToBox(origin - placed.box.center);
    const Vec3 d = placed.ToBox(direction);
    const Vec3& h = placed.box.half_size;
    double t_near = -std::numeric_limits<double>::infinity();
    double t_far = std::numeric_limits<double>::infinity();
    int axis_near = -1;
    bool positive_near = false;
    bool miss = false;
    for (int k = 0; k < 3 && !miss; ++k) {
      if (std::abs(d[k]) < kParallelEpsilon) {
        miss = std::abs(o[k]) > h[k];
        continue;
      }
      const double inv = 1.0 / d[k];
      double t1 = (-h[k] - o[k]) * inv;
      double t2 = (h[k] - o[k]) * inv;
      // Entering through the face whose normal opposes the ray.
      const bool positive = d[k] < 0.0;
      if (t1 > t2) std::swap(t1, t2);
      if (t1 > t_near) {
        t_near = t1;
        axis_near = k;
        positive_near = positive;
      }
      t_far = std::min(t_far, t2);
      miss = t_near > t_far;
    }
    if (miss || axis_near < 0 || !(t_near > 0.0) || !(t_near < t_best)) {
      continue;
    }
    t_best = t_near;
    axis_best = axis_near;
    positive_best = positive_near;
    box_best = static_cast<int>(b);
  }

  hit->distance = t_best;
  const int i = axis_best == 0 ? 1 : 0;
  const int j = axis_best == 2 ? 1 : 2;
  const int side = positive_best ? 1 : 0;
  if (box_best < 0) {
    const Vec3 p = origin + t_best * direction;
    hit->surface = 2 * axis_best + side;
    hit->surface_coords = Vec2(p[i] - room_min_[i], p[j] - room_min_[j]);
  } else {
    const PlacedBox& placed = placed_[box_best];
    const Vec3 p = placed.ToBox(origin - placed.box.center) +
                   t_best * placed.ToBox(direction);
    const Vec3& h = placed.box.half_size;
    hit->surface =
        kRoomSurfaces + kBoxSurfaces * box_best + 2 * axis_best + side;
    hit->surface_coords = Vec2(p[i] + h[i], p[j] + h[j]);
  }
  return true;
}

double Scene::FeatureLayer(const Surface& surface, const Vec2& st, double cell,
                           double density, uint32_t layer, double edge) const {
  const double gx = st.x() / cell;
  const double gy = st.y() / cell;
  const int32_t fx = FastFloor(gx);
  const int32_t fy = FastFloor(gy);
  uint32_t h = LatticeHash(surface.key ^ (layer * 0x5bd1e995U), fx, fy);
  if (Unit(h) >= density) return 0.0;
  const auto next = [&h] {
    h = Hash32(h + 0x68e31da4U);
    return Unit(h);
  };
  const Vec2 p(gx - fx, gy - fy);
  const double sign = next() < 0.5 ? -1.0 : 1.0;
  const double amplitude = sign * (0.5 + 0.5 * next());
  const double e = std::min(edge / cell, kMaxEdgeInCell);
  const int type = static_cast<int>(next() * 3.0);
  double sdf = 0.0;
  double size = 0.0;  // cell units, for the footprint fade
  if (type == 0) {    // disc
    const Vec2 c(0.3 + 0.4 * next(), 0.3 + 0.4 * next());
    const double r = 0.1 + 0.15 * next();
    sdf = (p - c).norm() - r;
    size = 2.0 * r;
  } else if (type == 1) {  // rotated rectangle
    const Vec2 c(0.35 + 0.3 * next(), 0.35 + 0.3 * next());
    const Vec2 half(0.06 + 0.14 * next(), 0.06 + 0.14 * next());
    h = Hash32(h + 0x68e31da4U);
    const Gradient& axis = GradientTable()[h & 15U];
    const double ca = axis.x;
    const double sa = axis.y;
    const Vec2 q = p - c;
    const Vec2 local(std::abs(ca * q.x() + sa * q.y()),
                     std::abs(-sa * q.x() + ca * q.y()));
    const Vec2 d = local - half;
    sdf =
        d.cwiseMax(Vec2::Zero()).norm() + std::min(std::max(d.x(), d.y()), 0.0);
    size = 2.0 * half.minCoeff();
  } else {  // line segment
    const Vec2 a(0.1 + 0.8 * next(), 0.1 + 0.8 * next());
    const Vec2 b(0.1 + 0.8 * next(), 0.1 + 0.8 * next());
    const double half_width = 0.5 * options_.texture.line_width / cell;
    sdf = SegmentDistance(p, a, b) - half_width;
    size = 2.0 * half_width;
  }
  const double fade =
      SmoothStep(kFeatureFadeStart, kFeatureFadeEnd, size * cell / edge);
  return amplitude * fade * (1.0 - SmoothStep(-0.5 * e, 0.5 * e, sdf));
}

double Scene::Radiance(const RayHit& hit, double footprint) const {
  const TextureOptions& texture = options_.texture;
  const Surface& surface = surfaces_[hit.surface];
  const Vec2 st = hit.surface_coords + surface.offset;

  // Multi-scale gradient noise, each octave rotated against the last.
  double noise = 0.0;
  for (size_t o = 0; o < octaves_.size(); ++o) {
    const Octave& octave = octaves_[o];
    const double weight = footprint > 0.0
                              ? SmoothStep(kOctaveFadeStart, kOctaveFadeEnd,
                                           octave.wavelength / footprint)
                              : 1.0;
    if (weight <= 0.0) break;
    const double x = octave.frequency_x.dot(st);
    const double y = octave.frequency_y.dot(st);
    noise += weight * octave.amplitude *
             GradientNoise(surface.key + static_cast<uint32_t>(o) * 0x9e3779b9U,
                           x, y);
  }

  const double edge = std::max(texture.edge_width, kEdgeFootprints * footprint);
  double features = FeatureLayer(surface, st, texture.blob_cell,
                                 texture.blob_density, 1, edge) +
                    FeatureLayer(surface, st, texture.detail_cell,
                                 texture.detail_density, 2, edge);
  if (surface.tiled) {
    const double tile = texture.tile_size;
    const auto grout = [tile](double c) {
      return std::abs(c / tile - std::floor(c / tile + 0.5)) * tile;
    };
    const Vec2 floor_st = hit.surface_coords;  // tiles align with the walls
    const double d = std::min(grout(floor_st.x()), grout(floor_st.y()));
    const double half_width = 0.5 * texture.line_width;
    const double fade = SmoothStep(kFeatureFadeStart, kFeatureFadeEnd,
                                   texture.line_width / edge);
    features -=
        kGroutContrast * fade *
        (1.0 - SmoothStep(half_width - 0.5 * edge, half_width + 0.5 * edge, d));
  }

  double value =
      surface.base + surface.contrast * (texture.noise_contrast * noise +
                                         texture.feature_contrast * features);
  if (texture.seam_width > 0.0) {
    // All surfaces blend into one seam value at their borders, so that the
    // radiance is continuous across the room's and the boxes' edges.
    const Vec2& c = hit.surface_coords;
    const double border = std::min(std::min(c.x(), surface.extent.x() - c.x()),
                                   std::min(c.y(), surface.extent.y() - c.y()));
    const double blend = 1.0 - SmoothStep(0.0, texture.seam_width, border);
    const double seam =
        texture.radiance_min +
        kSeamLevel * (texture.radiance_max - texture.radiance_min);
    value += blend * (seam - value);
  }
  const double mid = 0.5 * (texture.radiance_min + texture.radiance_max);
  const double half = 0.5 * (texture.radiance_max - texture.radiance_min);
  return mid + half * SoftClip((value - mid) / half);
}

Renderer::Renderer(const Camera& camera, int supersampling, double blur)
    : camera_(camera), supersampling_(std::max(1, supersampling)) {
  const int s = supersampling_;
  const int w = camera_.width();
  const int h = camera_.height();
  filter_angle_ =
      2.0 * blur / (camera_.intrinsics()[0] + camera_.intrinsics()[1]);
  bearings_.resize(static_cast<size_t>(w) * h * s * s);
  bearing_valid_.assign(bearings_.size(), 0);
  valid_.assign(static_cast<size_t>(w) * h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int j = 0; j < s; ++j) {
        for (int i = 0; i < s; ++i) {
          const Vec2 uv(x + (i + 0.5) / s - 0.5, y + (j + 0.5) / s - 0.5);
          const size_t index =
              ((static_cast<size_t>(y) * w + x) * s + j) * s + i;
          Vec3 bearing;
          if (camera_.Unproject(uv, &bearing)) {
            bearings_[index] = bearing;
            bearing_valid_[index] = 1;
          } else {
            valid_[static_cast<size_t>(y) * w + x] = 0;
          }
        }
      }
    }
  }
}

void Renderer::Render(const Scene& scene, const SE3& world_from_cam,
                      std::vector<float>* radiance) const {
  const int s = supersampling_;
  const int w = camera_.width();
  const int h = camera_.height();
  const Mat3 rotation = world_from_cam.RotationMatrix();
  const Vec3& origin = world_from_cam.translation;
  radiance->assign(static_cast<size_t>(w) * h, 0.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t pixel = static_cast<size_t>(y) * w + x;
      double sum = 0.0;
      int count = 0;
      for (int k = 0; k < s * s; ++k) {
        const size_t index = pixel * s * s + k;
        if (!bearing_valid_[index]) continue;
        const Vec3 direction = rotation * bearings_[index];
        RayHit hit;
        if (!scene.CastRay(origin, direction, &hit)) continue;
        // An isotropic footprint: widening it at grazing incidence would
        // make the filtered radiance differ more between views.
        sum += scene.Radiance(hit, hit.distance * filter_angle_);
        ++count;
      }
      if (count > 0) (*radiance)[pixel] = static_cast<float>(sum / count);
    }
  }
}

}  // namespace synth
}  // namespace dpba
