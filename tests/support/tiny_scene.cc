#include "tests/support/tiny_scene.h"

namespace dpba {
namespace test_support {

synth::SceneGeneratorOptions TinySceneOptions(int64_t seed) {
  synth::SceneGeneratorOptions options = synth::PresetOptions("tiny");
  options.seed = seed;
  return options;
}

TinyScene MakeTinyScene(int64_t seed) {
  TinyScene scene;
  scene.synthetic = synth::GenerateSyntheticMap(TinySceneOptions(seed));
  scene.synthetic.map.RebuildIndex();
  for (const cv::Mat& mat : scene.synthetic.images) {
    scene.images.emplace_back(mat);
  }
  return scene;
}

void SetGroundTruthState(synth::SyntheticMap* synthetic) {
  Map& map = synthetic->map;
  for (size_t i = 0; i < map.frames.size(); ++i) {
    map.frames[i].cam_from_world = synthetic->cam_from_world_true[i];
    map.frames[i].a = synthetic->a_true[i];
    map.frames[i].b = synthetic->b_true[i];
  }
  for (size_t q = 0; q < map.points.size(); ++q) {
    map.points[q].inv_dist_host = synthetic->inv_dist_true[q];
  }
}

}  // namespace test_support
}  // namespace dpba
