// common/util/progress.h: the lines' text, the time left, and how often a
// ProgressLog writes them, on a clock the test sets.
#include "common/util/progress.h"

#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

namespace dpba {
namespace {

TEST(FormatProgress, RunningLineHasTheShareAndTheTimeLeft) {
  // 360 steps left at 12.3 s per 120: 36.9 s.
  EXPECT_EQ(FormatProgress("import: loops", 120, 480, 12.3),
            "import: loops 120/480 (25 %), 12.3 s, about 37 s left");
  // 3 left at 2 s a step; the share is rounded down.
  EXPECT_EQ(FormatProgress("p", 1, 4, 2.0),
            "p 1/4 (25 %), 2.0 s, about 6 s left");
  EXPECT_EQ(FormatProgress("p", 479, 480, 479.0),
            "p 479/480 (99 %), 479.0 s, about 1 s left");
}

TEST(FormatProgress, NoTimeLeftBeforeTheFirstStep) {
  EXPECT_EQ(FormatProgress("p", 0, 10, 3.0), "p 0/10 (0 %), 3.0 s");
}

TEST(FormatProgress, FinalLineOnceAllAreDone) {
  EXPECT_EQ(FormatProgress("import: loops", 480, 480, 49.12),
            "import: loops 480/480 done in 49.1 s");
  EXPECT_EQ(FormatProgress("p", 0, 0, 0.0), "p 0/0 done in 0.0 s");
}

// The default logger writes the bare messages into a string while a test
// runs.
class ProgressLogLines : public ::testing::Test {
 protected:
  void SetUp() override {
    previous_ = spdlog::default_logger();
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(stream_);
    sink->set_pattern("%v");
    spdlog::set_default_logger(
        std::make_shared<spdlog::logger>("progress_test", sink));
  }
  void TearDown() override { spdlog::set_default_logger(previous_); }

  std::vector<std::string> Lines() const {
    std::vector<std::string> lines;
    std::istringstream in(stream_.str());
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  }

  double now_ = 0.0;  // s since the phase started
  ProgressLog::ElapsedSeconds clock_ = [this] { return now_; };

 private:
  std::ostringstream stream_;
  std::shared_ptr<spdlog::logger> previous_;
};

TEST_F(ProgressLogLines, AtMostOneLinePerInterval) {
  ProgressLog progress("p", 10, 5.0, clock_);
  for (double t : {1.0, 2.0, 4.9}) {
    now_ = t;
    progress.Advance();
  }
  EXPECT_TRUE(Lines().empty());
  now_ = 5.0;
  progress.Advance();  // 4 done
  now_ = 9.9;
  progress.Advance(2);  // 6 done, 4.9 s after the last line
  now_ = 10.0;
  progress.Advance();  // 7 done
  now_ = 20.0;
  progress.Advance(3);  // all done: only Finish() says so
  EXPECT_EQ(Lines(), (std::vector<std::string>{
                         "p 4/10 (40 %), 5.0 s, about 8 s left",
                         "p 7/10 (70 %), 10.0 s, about 4 s left"}));
  progress.Finish();
  ASSERT_EQ(Lines().size(), 3u);
  EXPECT_EQ(Lines().back(), "p 10/10 done in 20.0 s");
  EXPECT_EQ(progress.done(), 10);
}

TEST_F(ProgressLogLines, IntervalZeroLogsEveryStep) {
  ProgressLog progress("p", 3, 0.0, clock_);
  progress.Advance();
  progress.Advance();
  progress.Advance();
  progress.Finish();
  EXPECT_EQ(Lines().size(), 3u);
}

TEST_F(ProgressLogLines, NoStepsOnlyTheFinalLine) {
  ProgressLog progress("p", 0, 0.0, clock_);
  now_ = 0.5;
  progress.Finish();
  EXPECT_EQ(Lines(), std::vector<std::string>{"p 0/0 done in 0.5 s"});
}

TEST_F(ProgressLogLines, SteadyClockByDefault) {
  ProgressLog progress("p", 2, 0.0);
  progress.Advance();
  const std::vector<std::string> lines = Lines();
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].rfind("p 1/2 (50 %), ", 0), 0u) << lines[0];
}

}  // namespace
}  // namespace dpba
