%YAML:1.0
---
# The ridth: 640
  height: 480
  fx: 4799.10
  fy: 1792.37
 ncv-matrix
    rows: 3
    cgls: 1
    dt: d
  aa : td ["377.29, -291.63, 243.83 ]
