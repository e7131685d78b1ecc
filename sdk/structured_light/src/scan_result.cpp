#include "gridlight/structured_light/scan_result.hpp"

#include <cstdio>

namespace gridlight {

std::string ScanResult::summary() const {
  char text[256];
  std::snprintf(text, sizeof(text), "%d nodes (%d candidates, %d amended, %d rejected), %d points, %d triangles, %.1f ms",
                counts.decoded, counts.candidates, counts.amended, counts.rejected, counts.triangulated, counts.triangles,
                timings.total());
  std::string s = text;
  if (!reason.empty()) s += " [" + reason + "]";
  return s;
}

}  // namespace gridlight
