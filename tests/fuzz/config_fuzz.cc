// The run's config (docs/config.md): config.yaml, then the lines of the
// section "set" as the command line's --set overrides, loaded and checked
// as dpba_master loads them, and written back out as the run's config.yaml.
#include <fstream>
#include <string>
#include <vector>

#include "master/config.h"
#include "tests/fuzz/fuzz_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static dpba::fuzz::FuzzFiles files({"config.yaml", "set"});
  files.Write(data, size);
  std::vector<std::string> overrides;
  std::ifstream set(files.File("set"));
  for (std::string line; std::getline(set, line);) overrides.push_back(line);
  dpba::fuzz::ExpectOnlyInputError([&] {
    const dpba::RunConfig config =
        dpba::LoadRunConfig(files.File("config.yaml"), overrides);
    dpba::RunConfigToYaml(config);
  });
  return 0;
}
