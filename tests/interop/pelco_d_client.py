#!/usr/bin/env python3
"""Drives colorservo-ptu-sim (Pelco-D over TCP) with the pyptzcontroller library, its
serial port replaced by pyserial's socket:// transport (a ser2net bridge), and checks
what the head did.

usage: pelco_d_client.py PORT SIM_LOG
Exit 0 when every step behaved as on a head, 1 with the failed step otherwise.
"""
import contextlib
import io
import re
import sys
import time

import serial
from ptz_control_lib import PtzControl


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def quiet(f, *a, **k):
    """The library prints every step (in Chinese); keep the test's output readable."""
    with contextlib.redirect_stdout(io.StringIO()):
        return f(*a, **k)


def near(p, want, tol):
    return p[0] is not None and p[1] is not None and \
        abs(p[0] - want[0]) <= tol and abs(p[1] - want[1]) <= tol


def wait_for(ptz, want, tol=0.05, timeout=6.0):
    t0 = time.monotonic()
    p = None
    while time.monotonic() - t0 < timeout:
        p = quiet(ptz.get_position)
        if near(p, want, tol):
            return p
        time.sleep(0.1)
    fail(f"position {p} did not reach {want} within {timeout} s")


def main():
    port, sim_log = int(sys.argv[1]), sys.argv[2]
    ptz = quiet(PtzControl, port=f"socket://127.0.0.1:{port}", address=1)
    ptz.serial_port = serial.serial_for_url(f"socket://127.0.0.1:{port}", timeout=0.5)

    p = quiet(ptz.get_position)
    if not near(p, (0.0, 0.0), 1e-9):
        fail(f"initial position {p}")
    print("query: position", p)

    # Absolute moves in the library's convention (pan 0..359.99, tilt up positive sent
    # as 36000 - 100 t): a self-consistent round trip through its own query.
    quiet(ptz.move_to_pan_tilt, 30.0, 10.0)
    p = wait_for(ptz, (30.0, 10.0))
    print("absolute move: reached", p)
    quiet(ptz.move_to_pan, 350.0)                 # 35000: -10 deg for the head
    p = wait_for(ptz, (350.0, 10.0))
    print("pan to 350: reached", p)

    # Speed move and stop.
    quiet(ptz.move, "right", 32)
    time.sleep(0.5)
    quiet(ptz.stop)
    time.sleep(0.5)
    a = quiet(ptz.get_position)
    time.sleep(0.3)
    b = quiet(ptz.get_position)
    if not (a[0] < 350.0 - 5 or a[0] < 20):       # right of -10 deg: wrapped below 350
        fail(f"right at speed 32 did not move: {a}")
    if not near(b, a, 0.02):
        fail(f"still moving after stop: {a} -> {b}")
    print("right, stop: at", b)

    # Presets; auxiliary on/off and the reboot command are taken without a reply.
    quiet(ptz.set_preset, 7)
    quiet(ptz.move_to_pan_tilt, 0.0, 0.0)
    wait_for(ptz, (0.0, 0.0))
    quiet(ptz.go_to_preset, 7)
    p = wait_for(ptz, b)
    print("preset 7: home, recalled to", p)
    for action, kw in (("aux_on", {"switch_id": 1}), ("aux_off", {"switch_id": 1})):
        if quiet(ptz._send_command, quiet(ptz._create_command, action, **kw), 7):
            fail(f"{action} answered: a Pelco-D receiver does not reply to it")

    # The library's blocking move: it polls the position until within 0.5 deg.
    if not quiet(ptz.move_to_position_precisely, 60.0, -20.0, timeout=10):
        fail("move_to_position_precisely(60, -20) timed out")
    print("move_to_position_precisely(60, -20): reached", quiet(ptz.get_position))
    ptz.serial_port.close()

    log = open(sim_log).read()
    # The head's own convention: tilt up positive, so the library's +10 is -10 here.
    if not re.search(r"goto pan=30\.000 tilt=-10\.000", log):
        fail("the simulator did not log the move to 30, -10 deg")
    if not re.search(r"auxiliary 1 set", log):
        fail("the simulator did not log the auxiliary command")
    rejected = log.count("rejected:")
    if rejected:
        fail(f"the simulator rejected {rejected} frames:\n" + log)
    print("simulator: goto pan=30.000 tilt=-10.000 deg for the library's (30, 10), "
          "aux logged, 0 rejected")


if __name__ == "__main__":
    main()
