// The published layouts' list readers (docs/import.md): TUM RGB-D's
// rgb.txt, depth.txt and groundtruth.txt, and EuRoC MAV's data.csv files,
// sensor.yaml and ground truth, each with a TUM trajectory to start from
// (poses.txt). The first byte picks the layout. The images the lists may
// name (0.png to 3.png in each image folder) exist but are not decoded.
#include <filesystem>
#include <fstream>
#include <string>

#include "import/euroc_sequence.h"
#include "import/tum_sequence.h"
#include "tests/fuzz/fuzz_files.h"
#include "tests/support/cameras.h"

namespace {

const char* const kImageFolders[] = {"rgb", "depth", "mav0/cam0/data",
                                     "mav0/cam1/data"};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static dpba::fuzz::FuzzFiles files(
      {"rgb.txt", "depth.txt", "groundtruth.txt", "poses.txt",
       "mav0/cam0/data.csv", "mav0/cam1/data.csv", "mav0/cam0/sensor.yaml",
       "mav0/cam1/sensor.yaml", "mav0/state_groundtruth_estimate0/data.csv"});
  static const bool images_written = [] {
    for (const char* folder : kImageFolders) {
      for (int n = 0; n < 4; ++n) {
        const std::string name =
            std::string(folder) + "/" + std::to_string(n) + ".png";
        std::filesystem::create_directories(
            std::filesystem::path(files.File(name)).parent_path());
        std::ofstream(files.File(name)) << "not decoded";
      }
    }
    return true;
  }();
  (void)images_written;
  if (size == 0) return 0;
  files.Write(data + 1, size - 1);
  const bool tum = data[0] % 2 == 0;
  // Without poses.txt the ground truth is the start.
  const std::string poses = std::filesystem::exists(files.File("poses.txt"))
                                ? files.File("poses.txt")
                                : "";
  dpba::fuzz::ExpectOnlyInputError([&] {
    if (tum) {
      dpba::importer::ReadTumSequence(
          files.directory(),
          dpba::test_support::MakeCamera(dpba::CameraModel::kPinhole), poses,
          dpba::importer::TumSequenceOptions(),
          dpba::importer::AssociationOptions());
    } else {
      dpba::importer::ReadEurocSequence(files.File("mav0"), poses,
                                        dpba::importer::EurocSequenceOptions(),
                                        dpba::importer::AssociationOptions());
    }
  });
  return 0;
}
