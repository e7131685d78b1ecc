#pragma once
// The C++ objects behind the opaque handles of gridlight.h.

#include "gridlight/geometry/rig.hpp"

struct gridlight_rig {
  gridlight::RigCalibration rig;
};
