%YAML:1.0
---
# The demo's default scene: the Stanford bunny about 1 m in front of the thesis camera, on a
# textured backdrop. Paths are relative to the shared data folder; when it is missing the scene
# falls back to the analytic shapes given under `fallback`.
# Poses are world_from_object (world = camera frame at scan time), rotation as a Rodrigues vector.
objects:
  - name: backdrop
    shape: plane
    size: [ 700., 560. ]
    cells: [ 8, 8 ]
    rvec: [ 0., 0., 0. ]
    t: [ 0., 0., 1150. ]
    texture: oxford/graf/img1.ppm
    # Grey and light, like a printed poster: texture for tracking, neutral for the colour code.
    texture_grey: 1
    texture_range: [ 0.35, 0.95 ]
  - name: bunny
    mesh: meshes/stanford_bunny/bun_zipper.ply
    scale: 1100.
    # The bunny's own frame has y up; ours has y down: turn it by pi about x. Placed low in the
    # view: the thesis projector lights the lower part of the camera image.
    rvec: [ 3.14159265, 0., 0. ]
    t: [ 20., 145., 1000. ]
    albedo: [ 0.75, 0.78, 0.8 ]
fallback:
  - name: backdrop
    shape: plane
    size: [ 700., 560. ]
    cells: [ 8, 8 ]
    rvec: [ 0., 0., 0. ]
    t: [ 0., 0., 1150. ]
    texture: procedural
    texture_grey: 1
    texture_range: [ 0.35, 0.95 ]
  - name: ball
    shape: sphere
    radius: 90.
    rvec: [ 0., 0., 0. ]
    t: [ 0., 0., 1000. ]
    texture: procedural
    albedo: [ 0.8, 0.8, 0.8 ]
