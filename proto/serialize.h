// cereal serialisation of the common structs that the messages carry
// (docs/design.md "Messages"), non-intrusive so that common/ stays free of
// cereal. The functions are in namespace dpba, where cereal finds them by
// argument-dependent lookup. FrameParameters (std::array) and the enums need
// none.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <cereal/cereal.hpp>
#include <cereal/types/array.hpp>
#include <cereal/types/string.hpp>
#include <cereal/types/vector.hpp>

#include "common/geometry/camera.h"
#include "common/partition/consensus.h"
#include "common/partition/decomposition.h"
#include "common/partition/local_update.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"
#include "common/util/options.h"

namespace cereal {

// Found by argument-dependent lookup through the archive's namespace.
template <class Archive>
void serialize(Archive& ar, Eigen::Vector2d& v) {
  ar(v.x(), v.y());
}

}  // namespace cereal

namespace dpba {

// An options struct (common/util/options.h) crosses the wire through its
// VisitFields, the one declaration of its fields: each field in that order,
// nested options structs in place, enums as their names (ToString), so that
// a new option needs no edit here. Loading an unknown enum name throws
// std::invalid_argument naming the key; the receiver checks the options.
template <class Archive>
struct OptionsSaver {
  Archive& ar;
  template <class F>
  void operator()(const char*, F* field, const char*) {
    if constexpr (HasVisitFields<F>::value) {
      field->VisitFields(*this);
    } else if constexpr (std::is_enum_v<F>) {
      ar(ToString(*field));
    } else {
      ar(*field);
    }
  }
};

template <class Archive>
struct OptionsLoader {
  Archive& ar;
  template <class F>
  void operator()(const char* key, F* field, const char*) {
    if constexpr (HasVisitFields<F>::value) {
      field->VisitFields(*this);
    } else if constexpr (std::is_enum_v<F>) {
      std::string name;
      ar(name);
      if (!FromString(name, field)) {
        throw std::invalid_argument(std::string(key) + ": unknown value '" +
                                    name + "'");
      }
    } else {
      ar(*field);
    }
  }
};

template <class Archive, class Options>
void SaveOptionsFields(Archive& ar, Options options) {  // a copy: VisitFields
  OptionsSaver<Archive> saver{ar};  // takes non-const fields
  options.VisitFields(saver);
}

template <class Archive, class Options>
void LoadOptionsFields(Archive& ar, Options& options) {
  OptionsLoader<Archive> loader{ar};
  options.VisitFields(loader);
}

template <class Archive>
void save(Archive& ar, const PhotometricOptions& options) {
  SaveOptionsFields(ar, options);
}

template <class Archive>
void load(Archive& ar, PhotometricOptions& options) {
  LoadOptionsFields(ar, options);
}

template <class Archive>
void save(Archive& ar, const LocalUpdateOptions& options) {
  SaveOptionsFields(ar, options);
}

template <class Archive>
void load(Archive& ar, LocalUpdateOptions& options) {
  LoadOptionsFields(ar, options);
}

// Model, size, intrinsics and distortion. Loading rebuilds the camera with
// its constructor, which derives the model's valid domain and rejects bad
// values (std::invalid_argument); a camera without a size is Camera().
template <class Archive>
void save(Archive& ar, const Camera& camera) {
  ar(camera.model(), camera.width(), camera.height(), camera.intrinsics(),
     camera.distortion());
}

template <class Archive>
void load(Archive& ar, Camera& camera) {
  CameraModel model = CameraModel::kPinhole;
  int width = 0;
  int height = 0;
  std::array<double, 4> intrinsics{};
  std::vector<double> distortion;
  ar(model, width, height, intrinsics, distortion);
  camera = width == 0 && height == 0
               ? Camera()
               : Camera(model, width, height, intrinsics, distortion);
}

template <class Archive>
void serialize(Archive& ar, HostPatch& patch) {
  ar(patch.bearing_host, patch.intensity_host, patch.valid_mask);
}

template <class Archive>
void serialize(Archive& ar, PhotometricObservation& observation) {
  ar(observation.host, observation.point, observation.target,
     observation.weight);
}

template <class Archive>
void serialize(Archive& ar, PenaltyWeights& rho) {
  ar(rho.rotation, rho.translation, rho.a, rho.b);
}

template <class Archive>
void serialize(Archive& ar, FramePenalty& penalty) {
  ar(penalty.frame, penalty.global, penalty.rho);
}

template <class Archive>
void serialize(Archive& ar, PhotometricProblemData& data) {
  ar(data.camera, data.frames, data.point_hosts, data.patches, data.inv_dist,
     data.host_pixels, data.observations, data.penalties, data.constant_frames);
}

template <class Archive>
void serialize(Archive& ar, ClusterScope& scope) {
  ar(scope.cluster, scope.frames, scope.frame_is_shared,
     scope.frame_in_partition, scope.frame_needs_image, scope.points,
     scope.point_is_owned, scope.observations, scope.weights, scope.kappa);
}

template <class Archive>
void serialize(Archive& ar, ClusterProblem& problem) {
  ar(problem.scope, problem.data);
}

// R̃ and t̃ as their coefficients (R̃ column-major), then s̃ and ã.
template <class Archive>
void serialize(Archive& ar, Gauge& gauge) {
  for (int k = 0; k < gauge.R_tilde.size(); ++k) ar(gauge.R_tilde.data()[k]);
  for (int k = 0; k < gauge.t_tilde.size(); ++k) ar(gauge.t_tilde.data()[k]);
  ar(gauge.s_tilde, gauge.a_tilde);
}

}  // namespace dpba
