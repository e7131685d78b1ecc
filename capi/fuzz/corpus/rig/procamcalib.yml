%YAML:1.0
---
camK: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1000., 0., 321., 0., 1000., 241., 0., 0., 1. ]
camKc: !!opencv-matrix
   rows: 1
   cols: 4
   dt: d
   data: [ 0.1, -0.2, 0.001, 0.002 ]
prjK: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1500., 0., 401., 0., 1500., 301., 0., 0., 1. ]
prjKc: !!opencv-matrix
   rows: 1
   cols: 4
   dt: d
   data: [ 0.01, -0.02, 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 400., 0., 0. ]
