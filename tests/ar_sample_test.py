#!/usr/bin/env python3
"""Bar test of samples/gridlight-ar, headless (standard library only).

  ar_sample_test.py GRIDLIGHT_AR WORK_DIR           the virtual-rig run meets the tracking bars,
                                                    and its recording replays to the same poses
  ar_sample_test.py --errors GRIDLIGHT_AR WORK_DIR  bad command lines and missing inputs

Bars (the tracking issue's synthetic ones): median rotation error <= 0.3 deg, median position
error <= 0.5 % of the camera-to-target distance, >= 98 % of frames posed, no pose > 5 deg or 5 %.
The ground truth is the virtual rig's, as the C API's frame info gives it (the truth_ columns).
"""
import csv
import math
import os
import shutil
import subprocess
import sys

FRAMES = 40  # orbit frames tracked: ~30 s in a Release build on 2 loaded cores


def run(cmd, expect_rc=0):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    if p.returncode != expect_rc:
        sys.exit(f"FAIL: {' '.join(cmd)} exited {p.returncode}, expected {expect_rc}\n{p.stdout}\n{p.stderr}")
    return p


def pose(row, prefix=""):
    r = [float(row[prefix + n]) for n in ("r00", "r01", "r02", "r10", "r11", "r12", "r20", "r21", "r22")]
    t = [float(row[prefix + n]) for n in ("tx", "ty", "tz")]
    return r, t


def centre(r, t):
    return [-sum(r[3 * i + k] * t[i] for i in range(3)) for k in range(3)]


def rotation_error_deg(a, b):
    trace = sum(a[i] * b[i] for i in range(9))
    return math.degrees(math.acos(max(-1.0, min(1.0, (trace - 1.0) / 2.0))))


def solve3(a, b):
    det = lambda m: (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                     + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    d = det(a)
    if abs(d) < 1e-12:
        sys.exit("FAIL: the ground-truth poses do not pin down the orbit's target")
    out = []
    for c in range(3):
        m = [row[:] for row in a]
        for i in range(3):
            m[i][c] = b[i]
        out.append(det(m) / d)
    return out


def orbit_target(truths):
    """The orbit keeps its target at one point of every camera frame: R x + t = x for each truth
    pose (distance scale 1), solved in the least-squares sense."""
    a = [[0.0] * 3 for _ in range(3)]
    b = [0.0] * 3
    for r, t in truths:
        m = [[r[3 * i + k] - (1.0 if i == k else 0.0) for k in range(3)] for i in range(3)]
        for i in range(3):
            for k in range(3):
                a[i][k] += sum(m[j][i] * m[j][k] for j in range(3))
            b[i] -= sum(m[j][i] * t[j] for j in range(3))
    return solve3(a, b)


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def avi_video_frames(path):
    """Counts the compressed video chunks ('00dc') in the AVI's movi list, each a JPEG image."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"RIFF" or data[8:12] != b"AVI ":
        sys.exit(f"FAIL: {path} is not an AVI file")
    def chunks(start, end):
        pos = start
        while pos + 8 <= end:
            cid, size = data[pos:pos + 4], int.from_bytes(data[pos + 4:pos + 8], "little")
            yield cid, pos + 8, size
            pos += 8 + size + (size & 1)
    count = 0
    for cid, body, size in chunks(12, len(data)):
        if cid == b"LIST" and data[body:body + 4] == b"movi":
            for sub, sbody, _ in chunks(body + 4, body + size):
                if sub == b"00dc":
                    if data[sbody:sbody + 2] != b"\xff\xd8":
                        sys.exit(f"FAIL: a video chunk of {path} is not a JPEG image")
                    count += 1
    return count


def bars(exe, work):
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    rec, run_csv, replay_csv = f"{work}/recording", f"{work}/run.csv", f"{work}/replay.csv"
    # One sample per pixel: the render, not the tracking, is what costs here (0.5 s CPU a frame at 2).
    p = run([exe, "--frames", str(FRAMES), "--supersampling", "1", "--out", f"{work}/run", "--record", rec,
             "--poses", run_csv, "--video", f"{work}/overlay.avi"])
    print(p.stdout)
    for needle in ("source: virtual rig", "pattern: ", "scan: 100% done", "scan: grabbed the reference_frame",
                   f"tracked "):
        if needle not in p.stdout:
            sys.exit(f"FAIL: the run printed no '{needle}'")
    if not any(line.startswith("frame ") and " fps, " in line and " inliers" in line for line in p.stdout.splitlines()):
        sys.exit("FAIL: no once-a-second status line (state, fps, inliers)")
    for f in ("pattern.png", "scan_frame.png", "reference_frame.png"):
        if not os.path.isfile(f"{work}/run/{f}"):
            sys.exit(f"FAIL: the run wrote no {f}")

    video_frames = avi_video_frames(f"{work}/overlay.avi")
    if video_frames != FRAMES:
        sys.exit(f"FAIL: the overlay video has {video_frames} frames, expected {FRAMES}")
    print(f"overlay video: {video_frames} frames")

    rows = read_rows(run_csv)
    if len(rows) != FRAMES:
        sys.exit(f"FAIL: {len(rows)} pose rows, expected {FRAMES}")
    truths = [pose(r, "truth_") for r in rows if r["has_truth"] == "1"]
    if len(truths) != FRAMES:
        sys.exit("FAIL: the virtual rig gave no ground truth for some frames")
    target = orbit_target(truths)
    rot, pos, worst = [], [], []
    for i, row in enumerate(rows):
        if row["has_pose"] != "1":
            continue
        if not os.path.isfile(f"{work}/run/overlay_{i:04d}.png"):
            sys.exit(f"FAIL: posed frame {i} has no overlay PNG")
        r, t = pose(row)
        gr, gt = pose(row, "truth_")
        ce, cg = centre(r, t), centre(gr, gt)
        distance = math.dist(cg, target)
        rot.append(rotation_error_deg(r, gr))
        pos.append(100.0 * math.dist(ce, cg) / distance)
    posed = len(rot)
    med = lambda v: sorted(v)[len(v) // 2]
    print(f"orbit target {['%.1f' % x for x in target]}, distance {math.dist([0, 0, 0], target):.1f}")
    print(f"posed {posed}/{FRAMES} ({100.0 * posed / FRAMES:.1f} %), rotation median {med(rot):.4f} max {max(rot):.4f} deg, "
          f"position median {med(pos):.4f} max {max(pos):.4f} % of distance")
    failures = []
    if posed < 0.98 * FRAMES:
        failures.append(f"posed {posed}/{FRAMES} < 98 %")
    if med(rot) > 0.3:
        failures.append(f"median rotation error {med(rot):.3f} deg > 0.3")
    if med(pos) > 0.5:
        failures.append(f"median position error {med(pos):.3f} % > 0.5 %")
    if max(rot) > 5.0 or max(pos) > 5.0:
        failures.append(f"a gross pose: {max(rot):.2f} deg, {max(pos):.2f} %")

    # The recording: its manifest, every frame read (scan + reference + tracked), the results.
    manifest = open(f"{rec}/manifest.yml").read()
    for needle in ("gridlight-recording", "version: 1", f"frame_count: {FRAMES + 2}", "complete: 1"):
        if needle not in manifest:
            failures.append(f"manifest.yml has no '{needle}'")
    if len(read_rows(f"{rec}/tracking.csv")) != FRAMES:
        failures.append("tracking.csv does not have one row per tracked frame")

    # Replayed, the same frames give the same poses, digit for digit.
    p = run([exe, "--replay", rec, "--frames", "0", "--out", f"{work}/replay", "--poses", replay_csv, "--no-overlays"])
    print(p.stdout)
    if "source: " not in p.stdout or "tracked " not in p.stdout:
        failures.append("the replay printed no source or summary line")
    replay = read_rows(replay_csv)
    keys = [k for k in rows[0].keys() if k != "timestamp"]
    if len(replay) != len(rows):
        failures.append(f"the replay tracked {len(replay)} frames, the run {len(rows)}")
    else:
        for a, b in zip(rows, replay):
            if any(a[k] != b[k] for k in keys) or float(a["timestamp"]) != float(b["timestamp"]):
                failures.append(f"replayed frame {a['frame']} differs:\n{a}\n{b}")
                break
    if failures:
        sys.exit("FAIL: " + "\n".join(failures))
    print("PASS")


def errors(exe, work):
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    p = run([exe, "--help"], 0)
    if "--device" not in p.stdout or "--replay" not in p.stdout:
        sys.exit("FAIL: --help does not describe the options")
    cases = [
        (["--bogus"], 2, "unknown option '--bogus'"),
        (["--frames", "many"], 2, "--frames takes an integer"),
        (["--frames"], 2, "--frames needs a value"),
        (["--size", "640"], 2, "--size takes WIDTHxHEIGHT"),
        (["--format", "h264"], 2, "--format takes any, yuyv or mjpeg"),
        (["--device", "/dev/video0", "--source", work], 2, "at most one of"),
        (["--device", "/dev/gridlight-no-such-camera", "--out", work], 1, "/dev/gridlight-no-such-camera"),
        (["--device", "/dev/null", "--out", work], 1, "not a V4L2 device"),
        (["--source", f"{work}/missing", "--out", work], 1, f"{work}/missing"),
        (["--replay", f"{work}/missing", "--out", work], 1, "opening the recording"),
        (["--rig", f"{work}/missing.yml", "--out", work], 1, "loading the rig"),
        (["--source", work, "--out", f"{work}/out"], 1, "no images"),
        (["--video", f"{work}/missing/overlay.avi", "--frames", "1", "--supersampling", "1", "--out", f"{work}/v"], 1,
         "opening the video"),
    ]
    failures = []
    for args, rc, text in cases:
        p = subprocess.run([exe] + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
        if p.returncode != rc or text not in p.stderr:
            failures.append(f"{args}: exit {p.returncode} (expected {rc}), stderr lacks '{text}':\n{p.stderr}")
    if failures:
        sys.exit("FAIL:\n" + "\n".join(failures))
    print("PASS")


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--errors":
        errors(sys.argv[2], sys.argv[3])
    elif len(sys.argv) == 3:
        bars(sys.argv[1], sys.argv[2])
    else:
        sys.exit(__doc__)
