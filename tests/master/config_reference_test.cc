// The config reference in docs/config.md is generated from the options
// declarations; --set overrides and the keys a run sets.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/util/options.h"
#include "master/config.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

constexpr char kBegin[] = "<!-- generated from the options: begin -->\n";
constexpr char kEnd[] = "<!-- generated from the options: end -->\n";

std::string ReadText(const fs::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

// Fails when docs/config.md's generated table differs from the options;
// with DPBA_UPDATE_DOCS=1 in the environment it rewrites the table instead.
TEST(ConfigReference, DocsTableMatchesTheOptions) {
  const fs::path path = fs::path(DPBA_SOURCE_DIR) / "docs" / "config.md";
  std::string text = ReadText(path);
  const size_t begin = text.find(kBegin);
  const size_t end = text.find(kEnd);
  ASSERT_NE(begin, std::string::npos) << path << " lacks " << kBegin;
  ASSERT_NE(end, std::string::npos) << path << " lacks " << kEnd;
  ASSERT_LT(begin, end);
  RunConfig defaults;
  const std::string table = OptionsMarkdownTable(defaults);
  const size_t table_begin = begin + std::string(kBegin).size();
  const std::string current = text.substr(table_begin, end - table_begin);
  if (current != table && std::getenv("DPBA_UPDATE_DOCS") != nullptr) {
    text.replace(table_begin, end - table_begin, table);
    std::ofstream(path) << text;
    return;
  }
  EXPECT_EQ(current, table)
      << path << " is out of date: rerun this test with DPBA_UPDATE_DOCS=1";
}

TEST(ConfigReference, HelpListsEveryKeyWithItsDefault) {
  RunConfig defaults;
  const std::string help = OptionsHelp(defaults);
  for (const char* line :
       {"pba.max_iterations", "clustering.num_clusters", "logging.level",
        "photometric.huber_gamma", "points_colour"}) {
    EXPECT_NE(help.find(line), std::string::npos) << line;
  }
  std::istringstream lines(help);
  bool found = false;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream fields(line);
    std::string key, value;
    fields >> key >> value;
    found = found || (key == "pba.max_iterations" && value == "100");
  }
  EXPECT_TRUE(found) << help;
}

class RunConfigOverrides : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::path(::testing::TempDir()) /
        ("config_reference_test_" +
         std::string(
             ::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_ / "cfg");
    config_ = (dir_ / "cfg" / "config.yaml").string();
    std::ofstream(config_) << "map: m\noutput: o\npba:\n  max_iterations: 5\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  std::string config_;
};

TEST_F(RunConfigOverrides, SetOverridesTheFileAndPathsFollowTheirSource) {
  std::vector<std::string> given;
  const RunConfig config = LoadRunConfig(
      config_, {"pba.max_iterations=9", "output=elsewhere"}, &given);
  EXPECT_EQ(config.pba.max_iterations, 9);
  EXPECT_EQ(config.map, (dir_ / "cfg" / "m").lexically_normal().string());
  EXPECT_EQ(config.output,
            (fs::current_path() / "elsewhere").lexically_normal().string());
  std::sort(given.begin(), given.end());
  EXPECT_EQ(given, (std::vector<std::string>{"map", "output", "output",
                                             "pba.max_iterations",
                                             "pba.max_iterations"}));
}

TEST_F(RunConfigOverrides, BadOverrideNamesTheKey) {
  try {
    LoadRunConfig(config_, {"pba.max_iterations=0"});
    FAIL() << "accepted max_iterations 0";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("--set"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("max_iterations"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace dpba
