#pragma once
// The C++ objects behind the opaque handles of gridlight.h.

#include "gridlight/geometry/rig.hpp"
#include "gridlight/structured_light/scan_result.hpp"

struct gridlight_rig {
  gridlight::RigCalibration rig;
};

struct gridlight_scan {
  gridlight::ScanResult result;
  int map_points = 0;
  double milliseconds = 0;
};
