#!/usr/bin/env python3
"""`gridlight track` end to end on rig-a: scan view 08, track views 08, 02 and 03 with --independent.

Checks the CSV against the board poses of the data (camRvecs/camTvecs of calibration.yml, see the
data README: the relative motion T_b * inverse(T_a)), and that bad input exits non-zero with a
message and leaves no CSV behind.

usage: cli_track_test.py GRIDLIGHT DATA_DIR WORK_DIR
"""
import math
import os
import re
import subprocess
import sys

GRIDLIGHT, DATA, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
RIG_A = os.path.join(DATA, "procam", "rig-a")
HEADER = "frame,state,inliers,rms_px,rx,ry,rz,tx,ty,tz"
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)


def rodrigues(r):
    theta = math.sqrt(sum(x * x for x in r))
    if theta < 1e-15:
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    k = [x / theta for x in r]
    c, s, v = math.cos(theta), math.sin(theta), 1.0 - math.cos(theta)
    return [[c + k[0] * k[0] * v, k[0] * k[1] * v - k[2] * s, k[0] * k[2] * v + k[1] * s],
            [k[1] * k[0] * v + k[2] * s, c + k[1] * k[1] * v, k[1] * k[2] * v - k[0] * s],
            [k[2] * k[0] * v - k[1] * s, k[2] * k[1] * v + k[0] * s, c + k[2] * k[2] * v]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def apply(R, t, p):
    return [sum(R[i][k] * p[k] for k in range(3)) + t[i] for i in range(3)]


def angle_deg(R):
    c = (R[0][0] + R[1][1] + R[2][2] - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def board_poses(path):
    """camRvecs / camTvecs of a ProCamCalib calibration.yml: one 1x3 matrix per view."""
    text = open(path).read()
    out = {}
    for key in ("camRvecs", "camTvecs"):
        block = text[text.index("\n" + key + ":") + len(key) + 2:]
        end = re.search(r"^\S", block, re.M)  # the next top-level key
        block = block[:end.start()] if end else block
        out[key] = [[float(x) for x in m.group(1).split(",")] for m in re.finditer(r"data:\s*\[([^\]]*)\]", block)]
    return out["camRvecs"], out["camTvecs"]


def run(args):
    return subprocess.run([GRIDLIGHT, "track"] + args, capture_output=True, text=True, timeout=600)


os.makedirs(WORK, exist_ok=True)
rig = ["--rig", os.path.join(RIG_A, "calibration.yml"), "--projector", "800x600", "--canvas", "1920x1440"]
scan = ["--scan", os.path.join(RIG_A, "colorGrid08.png"), "--reference", os.path.join(RIG_A, "lightGrid08.png")]
frames = [os.path.join(RIG_A, "lightGrid%02d.png" % v) for v in (8, 2, 3)]
poses = os.path.join(WORK, "poses.csv")
if os.path.exists(poses):
    os.remove(poses)

p = run(rig + scan + ["--independent", "--poses", poses] + frames)
check(p.returncode == 0, "track: exit %d\n%s%s" % (p.returncode, p.stdout, p.stderr))
check(re.search(r"^scan: \d+ nodes", p.stdout, re.M) is not None, "no scan summary line:\n" + p.stdout)
check(re.search(r"posed \d of 3 frames", p.stdout) is not None, "no 'posed N of 3' line:\n" + p.stdout)
lines = open(poses).read().splitlines() if os.path.exists(poses) else []
check(len(lines) == 4 and lines[0] == HEADER, "CSV: expected the header and 3 rows, got:\n" + "\n".join(lines))

rvecs, tvecs = board_poses(os.path.join(RIG_A, "calibration.yml"))
posed = 0
for line in lines[1:]:
    f = line.split(",")
    check(len(f) == 10, "row with %d fields: %s" % (len(f), line))
    if len(f) != 10:
        continue
    view = int(re.search(r"lightGrid(\d\d)\.png$", f[0]).group(1))
    if f[4] == "":
        # No pose: a state other than TRACKING, every pose field empty.
        check(f[1] != "TRACKING" and all(x == "" for x in f[4:]), "unposed row must be empty: " + line)
        continue
    posed += 1
    check(f[1] in ("TRACKING", "LIMITED"), "posed row with state " + f[1])
    R = rodrigues([float(x) for x in f[4:7]])
    t = [float(x) for x in f[7:10]]
    # Truth: cam_b_from_cam_a = T_b * inverse(T_a), T = board-to-camera of each view.
    Ra, Rb = rodrigues(rvecs[7]), rodrigues(rvecs[view - 1])
    ta, tb = tvecs[7], tvecs[view - 1]
    R_true = matmul(Rb, transpose(Ra))
    t_true = [tb[i] - sum(R_true[i][k] * ta[k] for k in range(3)) for i in range(3)]
    rot_err = angle_deg(matmul(R, transpose(R_true)))
    # Position error: camera centres, against the distance to the board centre seen from view a.
    c_est = [-sum(R[k][i] * t[k] for k in range(3)) for i in range(3)]
    c_true = [-sum(R_true[k][i] * t_true[k] for k in range(3)) for i in range(3)]
    distance = math.sqrt(sum(x * x for x in ta))
    pos_err = 100.0 * math.sqrt(sum((c_est[i] - c_true[i]) ** 2 for i in range(3))) / distance
    print("view %02d: rotation error %.3f deg, position error %.3f %% of %.0f mm" % (view, rot_err, pos_err, distance))
    # Bars of the issue: no reported pose off by more than 5 deg or 5 %. View 08 is the reference
    # itself; 08 -> 02 measured 0.06 deg / 0.24 % (docs/tracking.md, pairs table).
    check(rot_err < 5.0 and pos_err < 5.0, "view %02d posed %.2f deg / %.2f %% off" % (view, rot_err, pos_err))
    if view == 8:
        check(rot_err < 0.05 and pos_err < 0.05, "the reference view must track to itself: %s" % line)
check(posed >= 2, "expected views 08 and 02 posed, got %d" % posed)

# Video options: KLT and map growth are accepted, and the reference view still poses at identity.
video = os.path.join(WORK, "video.csv")
p = run(rig + scan + ["--klt", "--grow-map", "--poses", video, frames[0], frames[0]])
check(p.returncode == 0, "track --klt --grow-map: exit %d\n%s%s" % (p.returncode, p.stdout, p.stderr))
rows = open(video).read().splitlines()[1:] if os.path.exists(video) else []
check(len(rows) == 2, "video CSV: expected 2 rows, got %d" % len(rows))
for line in rows:
    f = line.split(",")
    check(len(f) == 10 and f[4] != "" and all(abs(float(x)) < 0.05 for x in f[4:10]),
          "the reference view must track to itself with --klt --grow-map: " + line)

# Bad input: a missing frame -> exit 1 naming it, and no CSV left behind.
if os.path.exists(poses):
    os.remove(poses)
p = run(rig + scan + ["--poses", poses, frames[0], "/nonexistent/frame.png"])
check(p.returncode == 1 and "/nonexistent/frame.png: file not found" in p.stderr,
      "missing frame: exit %d\n%s" % (p.returncode, p.stderr))
check(not os.path.exists(poses) and not os.path.exists(poses + ".tmp"), "a failed run left a CSV behind")
# A scan frame without the pattern -> exit 1 with the scan's reason.
p = run(rig + ["--scan", frames[0], "--reference", frames[0], "--poses", poses, frames[0]])
check(p.returncode == 1 and "no grid node could be decoded" in p.stderr, "pattern-less scan: exit %d\n%s" %
      (p.returncode, p.stderr))
# No --reference -> usage error naming what to give.
p = run(rig + ["--scan", os.path.join(RIG_A, "colorGrid08.png"), "--poses", poses, frames[0]])
check(p.returncode != 0 and "--reference" in p.stderr, "missing --reference: exit %d\n%s" % (p.returncode, p.stderr))
check(not os.path.exists(poses), "a failed run left a CSV behind")

if failures:
    print("FAILED:\n" + "\n".join(failures))
    sys.exit(1)
print("ok")
