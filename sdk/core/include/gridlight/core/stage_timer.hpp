#pragma once
// Per-stage timing that every result carries, so users can see where time goes.

#include <chrono>
#include <string>
#include <vector>

namespace gridlight {

struct StageTiming {
  std::string stage;
  double milliseconds = 0.0;
};

// Ordered list of stage durations; a value type meant to be copied into results.
struct StageTimings {
  std::vector<StageTiming> stages;

  void add(const std::string& stage, double milliseconds);
  // Sum of all stages recorded under this name (0 when absent).
  double get(const std::string& stage) const;
  double total() const;
  // "stage1 1.23 ms, stage2 4.56 ms" for logs and command lines.
  std::string summary() const;
};

// Measures from construction (or the last lap) on the steady clock.
class StageTimer {
 public:
  StageTimer() : start_(Clock::now()) {}
  // Milliseconds since construction or the previous lap; restarts the clock.
  double lap();
  // Records the lap under `stage` in `timings`.
  void lap(StageTimings& timings, const std::string& stage) { timings.add(stage, lap()); }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

}  // namespace gridlight
