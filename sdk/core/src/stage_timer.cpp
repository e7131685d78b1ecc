#include "gridlight/core/stage_timer.hpp"

#include <cstdio>

namespace gridlight {

void StageTimings::add(const std::string& stage, double milliseconds) {
  stages.push_back({stage, milliseconds});
}

double StageTimings::get(const std::string& stage) const {
  double sum = 0.0;
  for (const auto& s : stages) {
    if (s.stage == stage) sum += s.milliseconds;
  }
  return sum;
}

double StageTimings::total() const {
  double sum = 0.0;
  for (const auto& s : stages) sum += s.milliseconds;
  return sum;
}

std::string StageTimings::summary() const {
  std::string out;
  char buf[64];
  for (const auto& s : stages) {
    if (!out.empty()) out += ", ";
    std::snprintf(buf, sizeof(buf), " %.2f ms", s.milliseconds);
    out += s.stage + buf;
  }
  return out;
}

double StageTimer::lap() {
  const auto now = Clock::now();
  const double ms = std::chrono::duration<double, std::milli>(now - start_).count();
  start_ = now;
  return ms;
}

}  // namespace gridlight
