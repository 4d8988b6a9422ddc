// The tiny synthetic scene that the stage, problem and pipeline tests run
// on: the generator's "tiny" preset (40 keyframes, 160x120) with a seed.
#pragma once

#include <cstdint>
#include <vector>

#include "common/geometry/image.h"
#include "common/synth/scene_generator.h"

namespace dpba {
namespace test_support {

struct TinyScene {
  synth::SyntheticMap synthetic;  // its map indexed
  std::vector<Image> images;      // synthetic.images, in frame order
};

// The tiny preset's options with `seed`.
synth::SceneGeneratorOptions TinySceneOptions(int64_t seed);

// The generated scene at its odometry init, with its map indexed and its
// images as Image.
TinyScene MakeTinyScene(int64_t seed);

// Sets every frame's pose, a and b and every point's inverse distance to
// the ground truth.
void SetGroundTruthState(synth::SyntheticMap* synthetic);

}  // namespace test_support
}  // namespace dpba
