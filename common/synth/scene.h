// A procedural indoor scene for synthetic maps: a closed room with textured
// walls, floor and ceiling and axis-aligned (up to a yaw) boxes standing on
// the floor, ray cast analytically.
//
// World frame: z up, the floor at z = 0, the room centred on x = y = 0.
// Every surface (six room faces, six faces per box) has 2D surface
// coordinates in metres and a texture that is a pure function of the seed,
// the surface and those coordinates, so every view of a surface point sees the
// same radiance. Textures mix multi-scale gradient noise with soft-edged
// blobs, rectangles and line segments, plus grout lines on the floor, giving
// DSO-like gradients. Near its edges every surface blends into one common
// seam value, so radiance is continuous across corners. Radiance is in grey
// levels (0..255 scale).
//
// Rendering prefilters the texture with the pixel footprint (noise octaves
// finer than a few footprints fade out, edges soften to at least two
// footprints), as a camera's optics and pixel area do, so that bilinear
// interpolation of the images follows the texture; the radiance of an
// unfiltered point is the limit of a vanishing footprint.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"

namespace dpba {
namespace synth {

struct TextureOptions {
  double max_wavelength = 1.2;     // m, coarsest noise octave; > min_wavelength
  double min_wavelength = 0.04;    // m, finest noise octave; > 0
  double persistence = 0.6;        // amplitude ratio between octaves, (0, 1]
  double noise_contrast = 45.0;    // grey levels, amplitude of the noise, >= 0
  double feature_contrast = 55.0;  // grey levels, of blobs/lines, >= 0
  double blob_cell = 0.5;          // m, cell of the coarse feature layer, > 0
  double blob_density = 0.6;       // fraction of coarse cells with a feature
  double detail_cell = 0.15;       // m, cell of the fine feature layer, > 0
  double detail_density = 0.4;     // fraction of fine cells with a feature
  double edge_width = 0.01;        // m, smallest width of a feature edge, > 0
  double line_width = 0.02;        // m, width of line segments, > 0
  double tile_size = 0.6;          // m, floor grout grid; 0 = none
  double seam_width = 0.05;        // m, blend into a common seam at edges
  double radiance_min = 16.0;      // grey levels, the darkest radiance, >= 0
  double radiance_max = 190.0;     // grey levels, the brightest, <= 255

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("max_wavelength", &max_wavelength, "m, coarsest noise octave");
    v("min_wavelength", &min_wavelength, "m, finest noise octave, > 0");
    v("persistence", &persistence, "amplitude ratio between octaves, (0, 1]");
    v("noise_contrast", &noise_contrast, "grey levels, noise amplitude, >= 0");
    v("feature_contrast", &feature_contrast,
      "grey levels, amplitude of blobs, rectangles and lines, >= 0");
    v("blob_cell", &blob_cell, "m, cell size of the coarse feature layer");
    v("blob_density", &blob_density,
      "fraction of coarse cells holding a feature, [0, 1]");
    v("detail_cell", &detail_cell, "m, cell size of the fine feature layer");
    v("detail_density", &detail_density,
      "fraction of fine cells holding a feature, [0, 1]");
    v("edge_width", &edge_width,
      "m, smallest width of a feature edge (widened to the pixel footprint)");
    v("line_width", &line_width, "m, width of line segments");
    v("tile_size", &tile_size, "m, floor tile grout grid, 0 = none");
    v("seam_width", &seam_width,
      "m, surfaces blend into a common dark seam within this distance of "
      "their edges, so radiance is continuous across corners; 0 = none");
    v("radiance_min", &radiance_min, "grey levels, darkest radiance");
    v("radiance_max", &radiance_max, "grey levels, brightest radiance, <= 255");
  }
  bool Check(std::string* why) const;
};

struct SceneOptions {
  std::vector<double> room_size = {8.0, 6.0, 3.0};  // m, x y z extents, > 0
  int num_boxes = 10;           // boxes to place (fewer if they do not fit)
  double box_size_min = 0.3;    // m, smallest horizontal box side, > 0
  double box_size_max = 1.2;    // m, largest horizontal box side
  double box_height_min = 0.3;  // m, lowest box
  double box_height_max = 2.0;  // m, highest box
  double clearance = 0.5;       // m, free space around the camera path, >= 0
  TextureOptions texture;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("room_size", &room_size, "m, [x, y, z] extents of the room");
    v("num_boxes", &num_boxes, "boxes on the floor, >= 0 (fewer if no room)");
    v("box_size_min", &box_size_min, "m, smallest horizontal box side");
    v("box_size_max", &box_size_max, "m, largest horizontal box side");
    v("box_height_min", &box_height_min, "m, lowest box");
    v("box_height_max", &box_height_max, "m, highest box");
    v("clearance", &clearance, "m, free space kept around the camera path");
    v("texture", &texture, "procedural texture");
  }
  bool Check(std::string* why) const;
};

struct Box {
  Vec3 center = Vec3::Zero();     // world
  Vec3 half_size = Vec3::Ones();  // m, along the box axes
  double yaw = 0.0;               // rad, rotation about world z
};

struct RayHit {
  double distance = 0.0;               // along the unit ray direction, m
  int surface = 0;                     // index into the scene's surfaces
  Vec2 surface_coords = Vec2::Zero();  // m, on that surface
};

class Scene {
 public:
  // Places the boxes from `seed`, keeping `options.clearance` free around
  // every point of `keep_clear_world` (the camera path). Throws InputError
  // when the options fail Check().
  Scene(const SceneOptions& options, uint64_t seed,
        const std::vector<Vec3>& keep_clear_world);

  // Nearest surface along origin + t * direction (direction of unit length),
  // t > 0. False only when the origin is outside the room.
  bool CastRay(const Vec3& origin, const Vec3& direction, RayHit* hit) const;

  // Radiance of a hit, in grey levels, prefiltered to a footprint of
  // `footprint` metres (0 = unfiltered).
  double Radiance(const RayHit& hit, double footprint) const;

  const std::vector<Box>& boxes() const { return boxes_; }
  const Vec3& room_min() const { return room_min_; }
  const Vec3& room_max() const { return room_max_; }

 private:
  // Per-surface texture parameters.
  struct Surface {
    uint32_t key = 0;            // hash key of its texture
    double base = 0.0;           // grey levels, mean radiance
    double contrast = 1.0;       // multiplies the texture contrasts
    Vec2 offset = Vec2::Zero();  // m, shifts the texture coordinates
    bool tiled = false;          // has floor grout lines
    Vec2 extent = Vec2::Ones();  // m, size of the face
  };
  struct PlacedBox {
    Box box;
    double cos_yaw = 1.0;
    double sin_yaw = 0.0;
    double radius = 0.0;   // m, of the footprint's circumcircle
    double radius2 = 0.0;  // its square
    // A world vector in box axes (the inverse yaw rotation).
    Vec3 ToBox(const Vec3& v) const {
      return Vec3(cos_yaw * v.x() + sin_yaw * v.y(),
                  -sin_yaw * v.x() + cos_yaw * v.y(), v.z());
    }
  };
  // A noise octave: coordinates x = frequency_x . st, y = frequency_y . st.
  struct Octave {
    double wavelength = 1.0;  // m
    double amplitude = 1.0;   // normalised over all octaves
    Vec2 frequency_x = Vec2::UnitX();
    Vec2 frequency_y = Vec2::UnitY();
  };

  double FeatureLayer(const Surface& surface, const Vec2& st, double cell,
                      double density, uint32_t layer, double edge) const;

  SceneOptions options_;
  Vec3 room_min_;
  Vec3 room_max_;
  std::vector<Box> boxes_;
  std::vector<PlacedBox> placed_;
  std::vector<Octave> octaves_;  // coarse to fine
  std::vector<Surface> surfaces_;
};

// Casts S x S rays per pixel (S = supersampling) through a camera and
// averages their radiance, prefiltered to `blur` pixel footprints (the
// optics' blur). The sub-pixel bearings are computed once with
// Camera::Unproject.
class Renderer {
 public:
  Renderer(const Camera& camera, int supersampling, double blur);

  // Mean radiance per pixel, row-major width x height; pixels whose bearing
  // could not be computed are 0.
  void Render(const Scene& scene, const SE3& world_from_cam,
              std::vector<float>* radiance) const;

  // False for pixels where some sub-pixel bearing failed to unproject.
  bool PixelValid(int x, int y) const {
    return valid_[static_cast<size_t>(y) * camera_.width() + x] != 0;
  }

 private:
  Camera camera_;
  int supersampling_;
  double filter_angle_;  // rad, blur times the angle subtended by one pixel
  std::vector<Vec3> bearings_;  // per sub-pixel, row-major sub-pixel grid
  std::vector<uint8_t> bearing_valid_;
  std::vector<uint8_t> valid_;  // per pixel
};

}  // namespace synth
}  // namespace dpba
