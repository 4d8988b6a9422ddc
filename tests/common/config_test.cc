#include "master/config.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/util/error.h"
#include "common/util/options.h"
#include "tests/support/check_message.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

class ConfigTest : public ::testing::Test {
 protected:
  std::string Write(const std::string& text) {
    const std::string path = dir_.File("config.yaml");
    std::ofstream(path) << text;
    return path;
  }

  // The InputError message of loading `text`, or "" when it loads.
  std::string LoadError(const std::string& text) {
    try {
      LoadRunConfig(Write(text));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }

  const test_support::ScopedTempDir dir_{"dpba_config_test"};
};

TEST_F(ConfigTest, LoadsDefaultsAndResolvesPathsAgainstConfigDir) {
  const RunConfig config = LoadRunConfig(Write("map: maps/a\noutput: out\n"));
  EXPECT_EQ(config.map, dir_.File("maps/a"));
  EXPECT_EQ(config.output, dir_.File("out"));
  EXPECT_EQ(config.logging.level, "info");
  EXPECT_EQ(config.evaluation.alignment, Alignment::kSim3);
  EXPECT_DOUBLE_EQ(config.evaluation.max_time_difference, 0.01);
}

TEST_F(ConfigTest, AbsolutePathsStay) {
  const RunConfig config =
      LoadRunConfig(Write("map: /data/map\noutput: /data/out\n"));
  EXPECT_EQ(config.map, "/data/map");
  EXPECT_EQ(config.output, "/data/out");
}

TEST_F(ConfigTest, LoadsNestedKeys) {
  const RunConfig config = LoadRunConfig(
      Write("map: m\noutput: o\nlogging:\n  level: debug\nevaluation:\n"
            "  align: se3\n  max_time_difference: 0.02\n"));
  EXPECT_EQ(config.logging.level, "debug");
  EXPECT_EQ(config.evaluation.alignment, Alignment::kSE3);
  EXPECT_DOUBLE_EQ(config.evaluation.max_time_difference, 0.02);
}

TEST_F(ConfigTest, UnknownTopLevelKeyNamesKeyAndLine) {
  const std::string error = LoadError("map: m\noutput: o\nmapp: x\n");
  EXPECT_NE(error.find("config.yaml:3"), std::string::npos) << error;
  EXPECT_NE(error.find("'mapp'"), std::string::npos) << error;
  EXPECT_NE(error.find("unknown key"), std::string::npos) << error;
}

TEST_F(ConfigTest, UnknownNestedKeyNamesDottedKey) {
  const std::string error =
      LoadError("map: m\noutput: o\nevaluation:\n  alignment: se3\n");
  EXPECT_NE(error.find("config.yaml:4"), std::string::npos) << error;
  EXPECT_NE(error.find("'evaluation.alignment'"), std::string::npos) << error;
}

TEST_F(ConfigTest, WrongTypeNamesKey) {
  const std::string error = LoadError(
      "map: m\noutput: o\nevaluation:\n  max_time_difference: soon\n");
  EXPECT_NE(error.find("'evaluation.max_time_difference'"), std::string::npos)
      << error;
  EXPECT_NE(error.find("expected a number"), std::string::npos) << error;
}

TEST_F(ConfigTest, OutOfRangeValueFailsCheck) {
  const std::string error =
      LoadError("map: m\noutput: o\nevaluation:\n  max_time_difference: -1\n");
  EXPECT_NE(error.find("'evaluation'"), std::string::npos) << error;
  EXPECT_TRUE(
      test_support::NamesFieldAndValue(error, "max_time_difference", -1.0));
}

TEST_F(ConfigTest, UnknownEnumValueNamesKey) {
  const std::string error =
      LoadError("map: m\noutput: o\nevaluation:\n  align: sim4\n");
  EXPECT_NE(error.find("'evaluation.align'"), std::string::npos) << error;
  EXPECT_NE(error.find("sim4"), std::string::npos) << error;
}

TEST_F(ConfigTest, BadLogLevelIsRejected) {
  const std::string error =
      LoadError("map: m\noutput: o\nlogging:\n  level: loud\n");
  EXPECT_NE(error.find("logging"), std::string::npos) << error;
  EXPECT_NE(error.find("loud"), std::string::npos) << error;
}

TEST_F(ConfigTest, MissingMapIsRejected) {
  const std::string error = LoadError("output: o\n");
  EXPECT_NE(error.find("'map'"), std::string::npos) << error;
}

// A file may leave map and output to --set (relative to the working
// directory there); the config is checked with the overrides applied.
TEST_F(ConfigTest, MapAndOutputMayComeFromOverrides) {
  const std::string path = Write("pba:\n  max_iterations: 7\n");
  const RunConfig config = LoadRunConfig(path, {"map=/data/map", "output=out"});
  EXPECT_EQ(config.map, "/data/map");
  EXPECT_EQ(config.output, (std::filesystem::current_path() / "out").string());
  EXPECT_EQ(config.pba.max_iterations, 7);
  try {
    LoadRunConfig(path, {"output=out"});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string error = e.what();
    EXPECT_NE(error.find("config.yaml with --set"), std::string::npos) << error;
    EXPECT_NE(error.find("'map'"), std::string::npos) << error;
  }
}

TEST_F(ConfigTest, BadOverrideNamesTheCommandLine) {
  try {
    LoadRunConfig(Write("map: m\noutput: o\n"),
                  {"evaluation.max_time_difference=-1"});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string error = e.what();
    EXPECT_NE(error.find("--set"), std::string::npos) << error;
    EXPECT_TRUE(
        test_support::NamesFieldAndValue(error, "max_time_difference", -1.0));
  }
}

// The native solver evaluates the analytic Jacobians only.
TEST_F(ConfigTest, AutodiffJacobiansNeedTheCeresSolvers) {
  const std::string error = LoadError(
      "map: m\noutput: o\nphotometric:\n  jacobians: autodiff\n"
      "pba:\n  solver: ceres\n");
  EXPECT_NE(error.find("'photometric.jacobians: autodiff'"), std::string::npos)
      << error;
  EXPECT_NE(error.find("'dpba.local.solver'"), std::string::npos) << error;
  const RunConfig config = LoadRunConfig(
      Write("map: m\noutput: o\nphotometric:\n  jacobians: autodiff\n"
            "pba:\n  solver: ceres\ndpba:\n  local:\n    solver: ceres\n"));
  EXPECT_EQ(config.pba.lm.solver, PhotometricSolver::kCeres);
  EXPECT_EQ(config.dpba.local.lm.solver, PhotometricSolver::kCeres);
  EXPECT_EQ(LoadRunConfig(Write("map: m\noutput: o\n")).pba.lm.solver,
            PhotometricSolver::kNative);
}

TEST_F(ConfigTest, SectionThatIsNotAMappingIsRejected) {
  const std::string error = LoadError("map: m\noutput: o\nevaluation: 3\n");
  EXPECT_NE(error.find("'evaluation'"), std::string::npos) << error;
}

TEST_F(ConfigTest, InvalidYamlNamesLine) {
  const std::string error = LoadError("map: m\noutput: [o\n");
  EXPECT_NE(error.find("config.yaml:"), std::string::npos) << error;
  EXPECT_NE(error.find("invalid YAML"), std::string::npos) << error;
}

TEST_F(ConfigTest, MissingFileNamesPath) {
  try {
    LoadRunConfig(dir_.File("absent.yaml"));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.yaml"), std::string::npos);
  }
}

TEST_F(ConfigTest, EffectiveConfigLoadsBackUnchanged) {
  RunConfig config =
      LoadRunConfig(Write("map: m\noutput: o\nevaluation:\n  align: se3\n"
                          "  max_time_difference: 0.125\n"));
  const std::string yaml = RunConfigToYaml(config);
  EXPECT_NE(yaml.find("max_time_difference"), std::string::npos);
  EXPECT_NE(yaml.find("level"), std::string::npos);
  const RunConfig reloaded = LoadRunConfig(Write(yaml));
  EXPECT_EQ(reloaded.map, config.map);
  EXPECT_EQ(reloaded.output, config.output);
  EXPECT_EQ(reloaded.evaluation.alignment, Alignment::kSE3);
  EXPECT_DOUBLE_EQ(reloaded.evaluation.max_time_difference, 0.125);
  EXPECT_EQ(RunConfigToYaml(reloaded), yaml);
}

TEST(OptionsOverrides, AppliesDottedKeys) {
  RunConfig config;
  config.map = "m";
  config.output = "o";
  ApplyOverrides({"evaluation.align=se3", "logging.level=warn"}, "command line",
                 &config);
  EXPECT_EQ(config.evaluation.alignment, Alignment::kSE3);
  EXPECT_EQ(config.logging.level, "warn");
}

TEST(OptionsOverrides, UnknownKeyIsNamed) {
  RunConfig config;
  config.map = "m";
  config.output = "o";
  try {
    ApplyOverrides({"evaluation.nope=1"}, "command line", &config);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'evaluation.nope'"),
              std::string::npos)
        << e.what();
  }
}

TEST(OptionsOverrides, MalformedAssignmentIsRejected) {
  RunConfig config;
  EXPECT_THROW(ApplyOverrides({"evaluation.align"}, "command line", &config),
               InputError);
}

}  // namespace
}  // namespace dpba
