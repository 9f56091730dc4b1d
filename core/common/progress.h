#pragma once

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

}  // namespace vantage
