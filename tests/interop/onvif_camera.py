#!/usr/bin/env python3
"""tests/interop/onvif_camera.py — a third-party ONVIF PTZ camera for the interop test:
ipycam's own ONVIF HTTP handler, ONVIF service and digital-PTZ controller (PyPI
ipycam, not written here), served on a loopback port without its video streaming.

usage: onvif_camera.py LOG   prints "port N" on stdout once listening; every 10 ms
                             appends "t pan tilt" (ipycam's generic units, ±1) to LOG;
                             stops when stdin closes
"""
import os
import socketserver
import sys
import threading
import time

from ipycam.camera import IPCamera
from ipycam.config import CameraConfig
from ipycam.http import IPCameraHTTPHandler


class Server(socketserver.ThreadingMixIn, socketserver.TCPServer):
    allow_reuse_address = True
    daemon_threads = True


def main():
    log = open(sys.argv[1], "w", buffering=1)
    os.chdir(os.path.dirname(os.path.abspath(sys.argv[1])))   # its presets file
    cam = IPCamera(CameraConfig())          # ONVIF service + PTZ controller, not started
    IPCameraHTTPHandler.camera = cam
    srv = Server(("127.0.0.1", 0), IPCameraHTTPHandler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    print("port %d" % srv.server_address[1], flush=True)
    done = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), done.set()), daemon=True).start()
    t0 = time.monotonic()
    while not done.is_set():
        st = cam.ptz.get_status()
        log.write("%.3f %.5f %.5f\n" % (time.monotonic() - t0, st["pan"], st["tilt"]))
        time.sleep(0.01)
    srv.shutdown()
    cam.ptz.stop()


if __name__ == "__main__":
    main()
