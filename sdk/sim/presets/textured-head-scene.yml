%YAML:1.0
---
# The tracking issue's scene: the Lee Perry-Smith textured head ~0.95 m from the thesis camera
# before the textured Oxford graf plane at 1.15 m. The head faces +z with y up in its own frame;
# ours has y down and the camera looks along +z, so it is turned by pi about x.
objects:
  - name: backdrop
    shape: plane
    size: [ 900., 720. ]
    cells: [ 8, 8 ]
    rvec: [ 0., 0., 0. ]
    t: [ 0., 0., 1150. ]
    texture: oxford/graf/img1.ppm
    albedo: [ 0.7, 0.7, 0.7 ]
  - name: head
    mesh: meshes/lee_perry_smith_head/LeePerrySmith.obj
    scale: 30.
    rvec: [ 3.14159265, 0., 0. ]
    t: [ 0., 0., 950. ]
    texture: meshes/lee_perry_smith_head/Map-COL.jpg
    albedo: [ 0.8, 0.8, 0.8 ]
