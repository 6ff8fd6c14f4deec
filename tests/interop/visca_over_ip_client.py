#!/usr/bin/env python3
"""Drives colorservo-ptu-sim (VISCA over IP) with the visca-over-ip library, as a
user with a Sony/PTZOptics camera would, and checks what the head did.

usage: visca_over_ip_client.py HOST PORT SIM_LOG
Exit 0 when every step behaved as on a camera, 1 with the failed step otherwise.
"""
import contextlib
import io
import re
import sys
import time

from visca_over_ip import Camera
from visca_over_ip.exceptions import ViscaException

UNITS = 14.4  # generic VISCA units per degree (colorservo/ptz.h)


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def wait_for(cam, want, tol, timeout):
    t0 = time.monotonic()
    pos = None
    while time.monotonic() - t0 < timeout:
        pos = cam.get_pantilt_position()
        if abs(pos[0] - want[0]) <= tol and abs(pos[1] - want[1]) <= tol:
            return pos
        time.sleep(0.05)
    fail(f"position {pos} did not reach {want} within {timeout} s")


def main():
    host, port, sim_log = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        cam = Camera(host, port)          # sequence reset, then IF_Clear
    if "Could not clear" in out.getvalue():
        fail("start-up: " + out.getvalue().strip())
    print("start-up: sequence reset and IF_Clear accepted")

    pos = cam.get_pantilt_position()
    if pos != (0, 0):
        fail(f"initial position {pos}, want (0, 0)")
    print("inquiry: position", pos)

    # Absolute move at the top speeds: 0x0100 = 17.78 deg pan, -0x0050 = -5.56 deg tilt.
    cam.pantilt(24, 20, 0x0100, -0x0050)
    pos = wait_for(cam, (0x0100, -0x0050), 1, 5.0)
    print("absolute move: reached", pos)

    # Relative move.
    cam.pantilt(24, 20, -0x0080, 0x0020, relative=True)
    pos = wait_for(cam, (0x0080, -0x0030), 1, 5.0)
    print("relative move: reached", pos)

    # Drive the tilt only, pan speed 0 with direction stop: the library sends direction
    # 02 for a positive speed (06 01 00 05 03 02), which VISCA defines as tilt down.
    time.sleep(0.5)                       # let the head settle
    before = cam.get_pantilt_position()
    cam.pantilt(0, 5)
    time.sleep(0.6)
    mid = cam.get_pantilt_position()
    # The stop visca-over-ip sends: 06 01 00 00 03 03.
    cam.pantilt(0, 0)
    time.sleep(0.4)
    a = cam.get_pantilt_position()
    time.sleep(0.4)
    b = cam.get_pantilt_position()
    if abs(mid[0] - before[0]) > 1 or before[1] - mid[1] < 20:
        fail(f"tilt drive: {before} -> {mid} (pan must stay, tilt go down)")
    if abs(b[0] - a[0]) > 1 or abs(b[1] - a[1]) > 1:
        fail(f"still moving after stop: {a} -> {b}")
    print("drive tilt, stop:", before, "->", mid, "-> stopped at", b)

    # The pan drive with a stopped tilt (06 01 0A 00 02 03), then stop.
    cam.pantilt(10, 0)
    time.sleep(0.4)
    c = cam.get_pantilt_position()
    cam.pantilt(0, 0)
    if abs(c[1] - b[1]) > 1 or c[0] - b[0] < 20:
        fail(f"pan drive: {b} -> {c} (tilt must stay, pan go right)")
    print("drive pan:", b, "->", c)

    # Presets: memory set, home, memory recall.
    time.sleep(0.4)
    here = cam.get_pantilt_position()
    cam.save_preset(4)
    cam.pantilt_home()
    wait_for(cam, (0, 0), 1, 5.0)
    cam.recall_preset(4)
    pos = wait_for(cam, here, 1, 5.0)
    print("preset 4: home, recalled to", pos)

    # Power on is acknowledged; the fixed lens reports zoom 0 and refuses to zoom with
    # "not executable" (an error with its meaning, not "syntax error").
    cam.set_power(True)
    if cam.get_zoom_position() != 0:
        fail("zoom position of a fixed lens")
    try:
        cam.zoom(3)
        fail("zoom accepted by a head without a lens")
    except ViscaException as e:
        if e.status_code != 0x41:
            fail(f"zoom refused with {e}, want 'Command not executable'")
        print("zoom:", e)

    # The library's one timeout: its reset reads a reply it never gets (it waits for
    # a payload of more than 2 bytes; cameras and the simulator answer 0x0201 01).
    if cam.num_missed_responses > 1:
        fail(f"{cam.num_missed_responses} responses missed")
    cam.close_connection()

    # What the head was told, in degrees (the simulator's log).
    log = open(sim_log).read()
    if not re.search(r"goto pan=17\.778 tilt=-5\.556", log):
        fail("the simulator did not log the absolute move at 17.778, -5.556 deg")
    rejected = log.count("rejected:")
    if rejected:
        fail(f"the simulator rejected {rejected} messages:\n" + log)
    print(f"simulator: absolute move at pan=17.778 tilt=-5.556 deg, 0 rejected, "
          f"{cam.num_missed_responses} missed response")


if __name__ == "__main__":
    main()
