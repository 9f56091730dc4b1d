#include "core/common/progress.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace vantage {
namespace {

struct Recorded {
  std::string stage;
  double fraction;
  std::string message;
  bool operator==(const Recorded&) const = default;
};

class Recorder final : public ProgressSink {
 public:
  void Report(std::string_view stage, double fraction,
              std::string_view message) override {
    reports.push_back({std::string(stage), fraction, std::string(message)});
  }
  void Intermediate(std::string_view name, std::string_view json) override {
    intermediates.push_back(std::string(name) + "=" + std::string(json));
  }
  std::vector<Recorded> reports;
  std::vector<std::string> intermediates;
};

TEST(StepProgress, ReportsAStepAsTheStageWithinItsRange) {
  Recorder parent;
  StepProgress steps(parent, "route", 0.25, 0.75);
  steps.Report("construct", 0.0, "12 stops");
  steps.Report("improve", 0.5, "");
  steps.Report("route", 1.0, "done");
  // Out-of-range fractions stay in the step's range.
  steps.Report("improve", 3.0, "x");
  steps.Report("improve", -1.0, "y");
  steps.Intermediate("initial_tour", "{}");
  EXPECT_THAT(
      parent.reports,
      ::testing::ElementsAre(Recorded{"route", 0.25, "construct: 12 stops"},
                             Recorded{"route", 0.5, "improve"},
                             Recorded{"route", 0.75, "done"},
                             Recorded{"route", 0.75, "improve: x"},
                             Recorded{"route", 0.25, "improve: y"}));
  EXPECT_THAT(parent.intermediates, ::testing::ElementsAre("initial_tour={}"));
}

TEST(StepProgress, NestsInsideAnotherStep) {
  Recorder parent;
  StepProgress outer(parent, "mission", 0.0, 0.5);
  StepProgress inner(outer, "deconflict", 0.5, 1.0);
  inner.Report("holds", 0.5, "3 pairs");
  ASSERT_EQ(parent.reports.size(), 1u);
  EXPECT_EQ(parent.reports[0].stage, "mission");
  EXPECT_DOUBLE_EQ(parent.reports[0].fraction, 0.375);
  EXPECT_EQ(parent.reports[0].message, "deconflict: holds: 3 pairs");
}

}  // namespace
}  // namespace vantage
