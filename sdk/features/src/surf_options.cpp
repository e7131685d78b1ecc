#include <cmath>
#include <string>

#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"

namespace gridlight {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& value, const std::string& rule) {
  throw InvalidArgument("SurfOptions." + field + " = " + value + ": " + rule);
}

}  // namespace

void SurfOptions::check() const {
  if (!std::isfinite(hessian_threshold) || hessian_threshold < 0.0)
    bad("hessian_threshold", std::to_string(hessian_threshold), "must be finite and >= 0");
  // Octave o uses filters of side up to (15 + 6 * layers) * 2^o: beyond 12 octaves no image fits.
  if (n_octaves < 1 || n_octaves > 12) bad("n_octaves", std::to_string(n_octaves), "must be in 1..12");
  if (n_octave_layers < 1 || n_octave_layers > 32)
    bad("n_octave_layers", std::to_string(n_octave_layers), "must be in 1..32");
  if (max_keypoints < 0) bad("max_keypoints", std::to_string(max_keypoints), "must be >= 0 (0 = no cap)");
  if (threads < 1 || threads > 256) bad("threads", std::to_string(threads), "must be in 1..256");
}

}  // namespace gridlight
