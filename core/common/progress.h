#pragma once

#include <string>
#include <string_view>

namespace vantage {

// Receives progress from a pipeline stage (modelled on Ceres'
// IterationCallback and Open3D's progress reporter).
//
// `stage` is a short stable name ("construct", "improve"); `fraction` is in
// [0, 1] within that stage. Implementations decide how often to persist or
// forward reports, so stages may call Report freely (even per iteration).
// Intermediate() publishes a partial result as a JSON document as soon as a
// stage has it.
//
// Thread safety: a stage calls its sink from one thread at a time.
class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  virtual void Report(std::string_view stage, double fraction,
                      std::string_view message) = 0;
  virtual void Intermediate(std::string_view name, std::string_view json) {
    (void)name;
    (void)json;
  }
};

// Discards everything.
class NullProgressSink final : public ProgressSink {
 public:
  void Report(std::string_view, double, std::string_view) override {}
};

// A step inside a stage, reported as that stage: Report(step, f, message)
// reaches `parent` as Report(stage, lo + (hi - lo) f, "step: message")
// (the message alone when `step` is `stage`). A solver keeps its own stage
// names ("construct", "improve") and a job that calls it still reports only
// its type's stages (server/pipelines/*_job.cc): the route solver's steps
// are part of the job's "route", within [lo, hi] of it, the share the
// caller knows the step takes. Intermediate results pass through.
//
// Thread safety: as `parent`, which must outlive it.
class StepProgress final : public ProgressSink {
 public:
  // 0 <= lo <= hi <= 1.
  StepProgress(ProgressSink& parent, std::string_view stage, double lo,
               double hi)
      : parent_(parent), stage_(stage), lo_(lo), hi_(hi) {}

  void Report(std::string_view step, double fraction,
              std::string_view message) override {
    const double f = fraction < 0.0 ? 0.0 : fraction > 1.0 ? 1.0 : fraction;
    std::string text;
    if (step != stage_) {
      text.append(step);
      if (!message.empty()) text.append(": ");
    }
    text.append(message);
    parent_.Report(stage_, lo_ + (hi_ - lo_) * f, text);
  }
  void Intermediate(std::string_view name, std::string_view json) override {
    parent_.Intermediate(name, json);
  }

 private:
  ProgressSink& parent_;
  std::string stage_;
  double lo_, hi_;
};

}  // namespace vantage
