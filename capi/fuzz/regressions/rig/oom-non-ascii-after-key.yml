%YAML:1.0
---
# The rig of the 2015 thesis (tables 1-3): camera 640x480, projector 1280x800, millimetres.
# R is the thesis' rounded matrix (0.95 0.06 -0.32 / -0.03 0.99 0.11 / 0.33 -0.09 0.94) made
# orthonormal by SVD (nearest rotation in the Frobenius sense).
format: gridlight-rig
version: 1
units: mm
camera:
  width: 640
  height: 480
  fx: 1796.10
  fy: 1792.37
  cx: 259.97
  cy: 288.02
  distortion: [ -0.23, -5.46, 0., 0. ]
projector:
  width: 1280
  height: 800
  fx: 1404.45
  fy: 1348.78
  cx: 477.97
  cy: 276.15
  distortion: [ -0.48, 2.57, -0.03, -0.01 ]
prj_from_cam:
  R: !!opencv-matrix
    rows: 3
    cols: 3
    dt: d
    data: [ 0.944749850445, 0.062213195447, -0.321834178415,
            -0.028786174179, 0.993777115457, 0.107602978449,
            0.326525766609, -0.092393523080, 0.940661661084 ]
  T: !!opencv-matrix
    rows:…3
    cols: 1
    dt: d
    data: [ 377.29, -291.63, 243.83 ]
