// Runs the dpba_eval binary and checks its output and exit codes.

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "common/map/evaluation.h"
#include "common/map/trajectory.h"
#include "tests/support/run_command.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

constexpr double kPrintRelTol = 1e-7;  // the tool prints 9 significant digits
constexpr char kTempPrefix[] = "dpba_eval_test";

const std::filesystem::path kAteReferenceDir =
    std::filesystem::path(DPBA_SHARED_DATA_DIR) / "ate_reference";

CommandResult RunEval(const std::string& args) {
  return RunCommand(std::string("'") + DPBA_BINARY_DIR + "/bin/dpba_eval' " +
                    args);
}

// "name value" lines of the tool's output.
std::map<std::string, double> ParseFigures(const std::string& output) {
  std::map<std::string, double> figures;
  std::istringstream lines(output);
  std::string name;
  double value = 0.0;
  while (lines >> name >> value) figures[name] = value;
  return figures;
}

TEST(DpbaEval, PrintsTheLibraryAteOnEvoReferenceData) {
  if (!std::filesystem::is_directory(kAteReferenceDir)) {
    GTEST_SKIP() << "shared test data not found at " << kAteReferenceDir
                 << " (a fresh clone has no ../shared/data)";
  }
  const std::filesystem::path gt_path =
      kAteReferenceDir / "freiburg1_xyz-groundtruth.txt";
  const std::filesystem::path est_path =
      kAteReferenceDir / "freiburg1_xyz-ORB_kf_mono.txt";
  const auto groundtruth = ReadTum(gt_path.string());
  const auto estimate = ReadTum(est_path.string());
  for (Alignment alignment : {Alignment::kSim3, Alignment::kSE3}) {
    AteOptions options;
    options.alignment = alignment;
    const AteResult expected = ComputeAte(groundtruth, estimate, options);
    const CommandResult run = RunEval(Quoted(gt_path) + " " + Quoted(est_path) +
                                      " --align " + ToString(alignment));
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const std::map<std::string, double> figures = ParseFigures(run.output);
    ASSERT_EQ(figures.size(), 7u) << run.output;
    EXPECT_EQ(figures.at("pairs"), static_cast<double>(expected.num_pairs));
    const std::map<std::string, double> expected_figures = {
        {"rmse", expected.rmse},     {"mean", expected.mean},
        {"median", expected.median}, {"std", expected.std},
        {"min", expected.min},       {"max", expected.max}};
    for (const auto& [name, value] : expected_figures) {
      EXPECT_NEAR(figures.at(name), value, kPrintRelTol * value)
          << ToString(alignment) << " " << name;
    }
  }
}

TEST(DpbaEval, MaxTimeDifferenceChangesThePairs) {
  if (!std::filesystem::is_directory(kAteReferenceDir)) {
    GTEST_SKIP() << "shared test data not found at " << kAteReferenceDir;
  }
  const std::string files =
      Quoted(kAteReferenceDir / "fr2_desk_groundtruth.txt") + " " +
      Quoted(kAteReferenceDir / "fr2_desk_ORB_kf_mono.txt");
  const CommandResult wide = RunEval(files + " --max-time-difference 0.01");
  const CommandResult narrow = RunEval(files + " --max-time-difference 0.0005");
  ASSERT_EQ(wide.exit_code, 0) << wide.output;
  ASSERT_EQ(narrow.exit_code, 0) << narrow.output;
  EXPECT_LT(ParseFigures(narrow.output).at("pairs"),
            ParseFigures(wide.output).at("pairs"));
}

TEST(DpbaEval, HelpListsEveryOption) {
  const CommandResult run = RunEval("--help");
  EXPECT_EQ(run.exit_code, 0) << run.output;
  for (const char* text :
       {"GT.tum", "EST.tum", "--align", "--max-time-difference", "0.01"}) {
    EXPECT_NE(run.output.find(text), std::string::npos) << text;
  }
  for (Alignment alignment : {Alignment::kSim3, Alignment::kSE3}) {
    EXPECT_NE(run.output.find(ToString(alignment)), std::string::npos);
  }
}

TEST(DpbaEval, BadCommandLineIsAUsageError) {
  for (const std::string& args :
       {std::string(""), std::string("only_one.tum"),
        std::string("a.tum b.tum c.tum"),
        std::string("a.tum b.tum --max-time-difference"),
        std::string("a.tum b.tum --max-time-difference abc"),
        std::string("a.tum b.tum --max-time-difference -1")}) {
    const CommandResult run = RunEval(args);
    EXPECT_EQ(run.exit_code, 2) << "args: " << args << "\n" << run.output;
    EXPECT_NE(run.output.find("--help"), std::string::npos) << args;
  }
}

TEST(DpbaEval, UnknownOptionIsAUsageErrorNamingIt) {
  for (const std::string& args :
       {std::string("a.tum b.tum --frobnicate"), std::string("--frobnicate")}) {
    const CommandResult run = RunEval(args);
    EXPECT_EQ(run.exit_code, 2) << "args: " << args << "\n" << run.output;
    EXPECT_NE(run.output.find("--frobnicate"), std::string::npos) << run.output;
  }
}

TEST(DpbaEval, UnknownAlignmentIsAUsageErrorNamingTheAllowedOnes) {
  const CommandResult run = RunEval("a.tum b.tum --align sim4");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("sim4"), std::string::npos) << run.output;
  for (Alignment alignment : {Alignment::kSim3, Alignment::kSE3}) {
    EXPECT_NE(run.output.find(ToString(alignment)), std::string::npos)
        << run.output;
  }
}

TEST(DpbaEval, AcceptsEqualsSignValues) {
  if (!std::filesystem::is_directory(kAteReferenceDir)) {
    GTEST_SKIP() << "shared test data not found at " << kAteReferenceDir;
  }
  const std::string files =
      Quoted(kAteReferenceDir / "fr2_desk_groundtruth.txt") + " " +
      Quoted(kAteReferenceDir / "fr2_desk_ORB_kf_mono.txt");
  const CommandResult separate =
      RunEval(files + " --align se3 --max-time-difference 0.02");
  const CommandResult joined =
      RunEval(files + " --align=se3 --max-time-difference=0.02");
  ASSERT_EQ(separate.exit_code, 0) << separate.output;
  EXPECT_EQ(joined.exit_code, 0) << joined.output;
  EXPECT_EQ(joined.output, separate.output);
}

TEST(DpbaEval, UnreadableFileIsAnInputError) {
  const test_support::ScopedTempDir dir(kTempPrefix);
  const std::filesystem::path missing = dir.path() / "missing.tum";
  const CommandResult run = RunEval(Quoted(missing) + " " + Quoted(missing));
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("dpba_eval: error: " + missing.string()),
            std::string::npos)
      << run.output;
}

TEST(DpbaEval, TooFewPairsIsAnInputError) {
  // Three valid poses each, but their stamps are 1 s apart.
  const test_support::ScopedTempDir dir(kTempPrefix);
  const std::filesystem::path gt_path = dir.path() / "gt.tum";
  const std::filesystem::path est_path = dir.path() / "est.tum";
  std::ofstream(gt_path) << "0 0 0 0 0 0 0 1\n1 1 0 0 0 0 0 1\n"
                            "2 0 1 0 0 0 0 1\n";
  std::ofstream(est_path) << "0.5 0 0 0 0 0 0 1\n1.5 1 0 0 0 0 0 1\n"
                             "2.5 0 1 0 0 0 0 1\n";
  const CommandResult run = RunEval(Quoted(gt_path) + " " + Quoted(est_path));
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("0 pose pairs"), std::string::npos) << run.output;
}

}  // namespace
}  // namespace dpba
