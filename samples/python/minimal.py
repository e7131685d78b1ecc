"""The c_minimal flow in Python through ctypes: scan the virtual rig, track a short orbit, overlay.

    GRIDLIGHT_LIBRARY=/path/to/libgridlight.so.0 python3 minimal.py OUT_DIR [FRAMES]
Prints the same CSV lines as samples/c_minimal, so the two can be compared number for number.
"""
import math
import os
import sys

import gridlight as gl


def orbit(yaw, depth):
    c, s = math.cos(yaw), math.sin(yaw)
    R = [c, 0, -s, 0, 1, 0, s, 0, c]
    cx, cz = -s * depth, depth - c * depth
    pose = gl.Pose()
    for i, v in enumerate(R):
        pose.rotation[i] = v
    pose.translation[0] = -(R[0] * cx + R[2] * cz)
    pose.translation[1] = 0.0
    pose.translation[2] = -(R[6] * cx + R[8] * cz)
    return pose


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "."
    frames = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    print(f"libgridlight {gl.version()} (python)")
    with gl.Rig.default() as rig, gl.VirtualRig(rig) as vr, gl.Session(rig) as session:
        pattern = vr.render(gl.PROJECT_PATTERN, None, 0)
        reference = vr.render(gl.PROJECT_WHITE, None, 1)
        pattern.write(os.path.join(out, "scan_frame.png"))
        renderer = gl.Renderer(rig.camera())
        renderer.add_shape(gl.SHAPE_CUBE, 60.0, [1, 0, 0, 30, 0, 1, 0, 40, 0, 0, 1, 930, 0, 0, 0, 1])
        renderer.add_shape(gl.SHAPE_AXES, 80.0, [1, 0, 0, -60, 0, 1, 0, 0, 0, 0, 1, 1000, 0, 0, 0, 1])
        with session.scan(pattern, reference) as scan:
            info = scan.info()
            print(f"scan: {info.decoded} nodes decoded, {info.triangulated} triangulated, {info.map_points} map points")
            renderer.set_occluder(scan)
        print("frame,state,inliers,rx_deg_yaw_truth,r0,r1,r2,r3,r4,r5,r6,r7,r8,tx,ty,tz")
        for i in range(frames):
            yaw = 0.05 * math.sin(6.2831853 * i / (frames - 1 if frames > 1 else 1))
            frame = vr.render(gl.PROJECT_WHITE, orbit(yaw, 1050.0), 10 + i)
            r = session.track(frame, i / 30.0)
            values = [f"{v:.17g}" for v in list(r.cam_from_world.rotation) + list(r.cam_from_world.translation)]
            print(f"{i},{gl.state_name(r.state)},{r.inliers},{yaw * 57.29578:.3f}," + ",".join(values))
            frame.write(os.path.join(out, f"frame_{i:04d}.png"))
            if r.has_pose:
                renderer.render(r.cam_from_world, frame).write(os.path.join(out, f"overlay_{i:04d}.png"))
        renderer.close()


if __name__ == "__main__":
    main()
