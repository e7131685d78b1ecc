#!/usr/bin/env python3
"""gridlight-ar's windows (SDL2) under Xvfb (standard library only).

  ar_window_test.py GRIDLIGHT_AR WORK_DIR SDL2

SDL2 is ON or OFF: whether CMake built gridlight-ar with SDL2. Exits 77 (ctest's skip) only when
SDL2 was not built in or Xvfb is not installed; scripts/install-deps.sh installs both.

On a private Xvfb server, on the virtual rig:
  - `--window --projector-display 0` takes the window path (the pattern full screen, the overlay
    live) and tracks to the same poses, digit for digit, as `--headless`; a run with neither
    flag picks the window by itself because DISPLAY is set;
  - with xdotool installed, Esc in the live window ends a run cleanly: exit 0, the recording and
    the video finished; with xwd too, the window's pixels are exactly an overlay frame's;
  - `--list-displays` lists the server's display; a display index it does not have is refused with
    the list, before anything is written;
  - with two X screens (two SDL displays at the same origin) the pattern on the second is refused:
    SDL 2 would put it on the first.
Without any display, `--window` and `--list-displays` fail with the drivers tried, writing nothing.
"""
import os
import shutil
import struct
import subprocess
import sys
import time
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ar_sample_test import avi_video_frames  # noqa: E402

FRAMES = 5
SKIP = 77


def clean_env(display=None):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")}
    if display:
        env["DISPLAY"] = display
    return env


def run(cmd, env, expect_rc=0):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
                       env=env, timeout=240)
    if p.returncode != expect_rc:
        sys.exit(f"FAIL: {' '.join(cmd)} exited {p.returncode}, expected {expect_rc}\n{p.stdout}\n{p.stderr}")
    return p


def start_xvfb(xvfb, screens=("1280x800x24",)):
    """A server on a free display number: Xvfb picks it and writes it to the pipe (-displayfd)."""
    read_fd, write_fd = os.pipe()
    args = [xvfb, "-displayfd", str(write_fd), "-nolisten", "tcp"]
    for i, size in enumerate(screens):
        args += ["-screen", str(i), size]
    server = subprocess.Popen(args, pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    os.close(write_fd)
    number = b""
    deadline = time.time() + 30
    while not number.endswith(b"\n") and time.time() < deadline:
        chunk = os.read(read_fd, 16)
        if not chunk:
            break
        number += chunk
    os.close(read_fd)
    if not number.strip().isdigit():
        server.kill()
        _, err = server.communicate()
        sys.exit(f"FAIL: Xvfb did not start: {err.decode(errors='replace')}")
    return server, ":" + number.strip().decode()


def must_contain(text, needles, what):
    for n in needles:
        if n not in text:
            sys.exit(f"FAIL: {what} has no '{n}':\n{text}")


def without_display(exe, work):
    if any(os.path.exists(f"/dev/dri/card{i}") for i in range(4)):
        # SDL's kmsdrm driver could open a window on the console here, so there is a display after all.
        print("no-display errors not checked: this machine has a DRM device (/dev/dri)")
        return
    env = clean_env()
    for args in (["--window", "--out", f"{work}/no-display"], ["--list-displays"]):
        p = run([exe] + args, env, 1)
        must_contain(p.stderr, ["no display to open a window on", "x11 (DISPLAY is not set)",
                                "wayland (WAYLAND_DISPLAY is not set)", "kmsdrm"], f"{args} without a display")
    if os.path.exists(f"{work}/no-display"):
        sys.exit("FAIL: --window without a display still created its output folder")
    print("without a display: --window and --list-displays refused, naming the drivers tried")


def main(exe, work, sdl2):
    if sdl2 != "ON":
        print("SKIP: gridlight-ar was built without SDL2 (libsdl2-dev was not installed when CMake ran)")
        return SKIP
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        print("SKIP: Xvfb is not installed (Debian package xvfb)")
        return SKIP
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)

    run([exe, "--headless", "--projector-display", "0"], clean_env(), 2)
    without_display(exe, work)

    server, display = start_xvfb(xvfb)
    try:
        env = clean_env(display)
        p = run([exe, "--list-displays"], env)
        must_contain(p.stdout, ["SDL video driver x11, 1 display(s)", "  0: ", "1280x800 at (0,0)"], "--list-displays")

        p = run([exe, "--projector-display", "7", "--out", f"{work}/bad-display"], env, 1)
        must_contain(p.stderr, ["there is no display 7", "  0: ", "1280x800"], "a wrong display index's error")
        if os.path.exists(f"{work}/bad-display"):
            sys.exit("FAIL: a wrong display index still created the output folder")

        common = ["--frames", str(FRAMES), "--supersampling", "1"]
        p = run([exe] + common + ["--headless", "--out", f"{work}/headless", "--poses", f"{work}/headless.csv"], env)
        if "window:" in p.stdout:
            sys.exit(f"FAIL: --headless took a window:\n{p.stdout}")

        p = run([exe] + common + ["--window", "--projector-display", "0", "--out", f"{work}/window", "--poses",
                                  f"{work}/window.csv"], env)
        print(p.stdout)
        must_contain(p.stdout, ["window: SDL video driver x11", "pattern: full screen on display 0 (1280x800)",
                                "pattern: display 0 plain white for the reference frame",
                                "window: showing the overlay live", f"tracked {FRAMES} of {FRAMES} frames"],
                     "the --window run")
        if any(f.startswith("overlay_") for f in os.listdir(f"{work}/window")):
            sys.exit("FAIL: the window run wrote overlay PNGs without --save-overlays")

        # The virtual rig spreads its orbit over --frames: the same count gives the same frames.
        p = run([exe] + common + ["--out", f"{work}/auto", "--poses", f"{work}/auto.csv"], env)
        must_contain(p.stdout, ["window: showing the overlay live"], "a run with DISPLAY set and no flag")

        headless = open(f"{work}/headless.csv").read().splitlines()
        window = open(f"{work}/window.csv").read().splitlines()
        auto = open(f"{work}/auto.csv").read().splitlines()
        if len(headless) != FRAMES + 1 or window != headless:
            sys.exit(f"FAIL: the window run's poses differ from the headless run's:\n{window}\n{headless}")
        if auto != headless:
            sys.exit(f"FAIL: the automatic window run's poses differ from the headless run's:\n{auto}\n{headless}")
        print(f"poses: the --window run and the headless run agree on all {FRAMES} frames, digit for digit")

        escape_ends_the_run(exe, work, env)
    finally:
        server.terminate()
        server.wait(timeout=30)
    separate_x_screens(exe, work, xvfb)
    print("PASS")
    return 0


def separate_x_screens(exe, work, xvfb):
    """Two X screens are two SDL displays that SDL 2 cannot put a window on but the first: the
    pattern must not go to the wrong one in silence."""
    server, display = start_xvfb(xvfb, ("1024x768x24", "800x600x24"))
    try:
        env = clean_env(display)
        p = run([exe, "--list-displays"], env)
        must_contain(p.stdout, ["2 display(s)", "  0: ", "1024x768", "  1: ", "800x600"], "--list-displays, two screens")
        p = run([exe, "--projector-display", "1", "--frames", "1", "--supersampling", "1", "--out", f"{work}/screen-1"],
                env, 1)
        must_contain(p.stderr, ["the pattern window opened on display 0, not on display 1"],
                     "the pattern on a second X screen")
    finally:
        server.terminate()
        server.wait(timeout=30)
    print("two X screens: the pattern on the second is refused with a reason")


def png_pixels(path):
    """(width, height, RGB bytes) of an 8-bit RGB, non-interlaced PNG, as gridlight writes them."""
    data = open(path, "rb").read()
    pos, idat = 8, b""
    while pos < len(data):
        size, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + size]
        pos += 12 + size
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if (depth, colour, interlace) != (8, 2, 0):
                sys.exit(f"FAIL: {path} is not 8-bit RGB")
        elif kind == b"IDAT":
            idat += body
    raw, stride = zlib.decompress(idat), width * 3
    out, prev = bytearray(), bytearray(stride)
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 3] if i >= 3 else 0
            b = prev[i]
            c = prev[i - 3] if i >= 3 else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out += line
        prev = line
    return width, height, bytes(out)


def xwd_pixels(path):
    """(width, height, RGB bytes) of an xwd dump of a 24-bit TrueColor or DirectColor window."""
    data = open(path, "rb").read()
    h = struct.unpack(">25I", data[:100])
    header, width, height, byte_order, bits, line, red_mask, colours = h[0], h[4], h[5], h[7], h[11], h[12], h[14], h[19]
    if bits not in (24, 32) or byte_order != 0 or red_mask != 0xFF0000:
        sys.exit(f"FAIL: {path}: an xwd layout this test does not read ({bits} bits, byte order {byte_order})")
    pixels, step = data[header + 12 * colours:], bits // 8
    out = bytearray()
    for y in range(height):
        row = pixels[y * line:y * line + width * step]
        for x in range(0, width * step, step):
            out += bytes((row[x + 2], row[x + 1], row[x]))
    return width, height, bytes(out)


def window_shows_an_overlay(work, env, xdotool, window_id):
    """The live window's pixels are those of an overlay frame the run wrote (--save-overlays): the
    C API's render output, shown 1:1. Which frame: the one the title names, or the next (the title
    is set just after each frame is shown)."""
    xwd = shutil.which("xwd")
    if xwd is None:
        print("window pixels not checked: xwd (x11-apps) is not installed")
        return None
    name = lambda: subprocess.run([xdotool, "getwindowname", window_id], stdout=subprocess.PIPE, text=True,
                                  env=env, timeout=30).stdout
    before = name()
    subprocess.run([xwd, "-id", window_id, "-out", f"{work}/window.xwd"], env=env, check=True, timeout=30)
    after = name()
    frame = lambda title: int(title.rsplit("(frame ", 1)[1].split(")")[0])
    return f"{work}/window.xwd", range(frame(before) - 1, frame(after) + 1)


def escape_ends_the_run(exe, work, env):
    xdotool = shutil.which("xdotool")
    if xdotool is None:
        print("Esc and the window's pixels not checked: xdotool is not installed")
        return
    log = open(f"{work}/escape.log", "w+")
    app = subprocess.Popen([exe, "--window", "--save-overlays", "--frames", "0", "--supersampling", "1", "--out",
                            f"{work}/escape", "--record", f"{work}/escape-recording", "--video", f"{work}/escape.avi"],
                           stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and app.poll() is None:
            log.seek(0)
            text = log.read()
            if "frame " in text and " fps, " in text:  # tracking, with the window up
                break
            time.sleep(0.2)
        found = subprocess.run([xdotool, "search", "--name", "^gridlight-ar: "], stdout=subprocess.PIPE, text=True,
                               env=env, timeout=30)
        ids = found.stdout.split()
        if not ids:
            sys.exit("FAIL: no live window titled 'gridlight-ar: ...' while tracking")
        shot = window_shows_an_overlay(work, env, xdotool, ids[0])
        subprocess.run([xdotool, "windowfocus", "--sync", ids[0], "key", "Escape"], env=env, check=True, timeout=30)
        rc = app.wait(timeout=60)
    finally:
        if app.poll() is None:
            app.kill()
            app.wait()
    log.seek(0)
    text = log.read()
    log.close()
    if rc != 0:
        sys.exit(f"FAIL: Esc: exit {rc}\n{text}")
    must_contain(text, ["window: closed after", "recording: "], "the run ended with Esc")
    manifest = open(f"{work}/escape-recording/manifest.yml").read()
    if "complete: 1" not in manifest:
        sys.exit(f"FAIL: the recording of the run ended with Esc is not finished:\n{manifest}")
    closed = next(line for line in text.splitlines() if line.startswith("window: closed after"))
    tracked = int(closed.split()[3])
    video_frames = avi_video_frames(f"{work}/escape.avi")
    if tracked < 1 or video_frames != tracked:
        sys.exit(f"FAIL: the run ended with Esc after {tracked} frames, its video has {video_frames}")
    print(f"Esc in the live window after {tracked} frames: exit 0, recording complete, video of {video_frames} frames")
    if shot is not None:
        path, frames = shot
        seen = xwd_pixels(path)
        for k in frames:
            overlay = f"{work}/escape/overlay_{k:04d}.png"
            if os.path.isfile(overlay) and png_pixels(overlay) == seen:
                print(f"the live window showed overlay_{k:04d}.png exactly ({seen[0]}x{seen[1]})")
                return
        sys.exit(f"FAIL: the live window's pixels ({seen[0]}x{seen[1]}) are none of the overlays of frames "
                 f"{list(frames)}")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    sys.exit(main(*sys.argv[1:]))
