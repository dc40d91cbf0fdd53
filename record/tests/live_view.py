#!/usr/bin/python3
"""live_view: run_mcap --foxglove, the live view, against a Foxglove WebSocket client.

Starts `run_mcap --foxglove 127.0.0.1:PORT` on an empty run folder, connects headless
Chromium with live_client.html (subprotocol foxglove.websocket.v1), which subscribes to
every advertised channel; then writes a real run's candump.log into the folder line by
line as candump would, and a pose into the pose file. Checks: the subprotocol was taken,
serverInfo and advertise came with the three channels and their schemas, every CAN frame
arrived once, in order, with its bus timestamp, id and data, the pose and the map arrived;
the server refuses a non-loopback address and stops on SIGTERM with status 0. Waits are
bounded (60 s) and only for things to arrive, never on their timing.

usage: live_view.py --run-mcap BIN --map FILE --candump LOG
"""
import argparse
import pathlib
import re
import socket
import subprocess
import sys
import tempfile
import time

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.support.ui import WebDriverWait

HERE = pathlib.Path(__file__).resolve().parent
passed = failed = 0


def check(ok, what):
    global passed, failed
    if ok:
        passed += 1
    else:
        failed += 1
        print(f"FAIL: {what}")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def frames_of(path):
    out = []
    for line in pathlib.Path(path).read_text().splitlines():
        m = re.match(r"^\((\d+)\.(\d{6})\) \S+ ([0-9A-Fa-f]+)#(?:#[0-9A-Fa-f])?([0-9A-Fa-f]*)", line)
        out.append((str(int(m[1]) * 10**9 + int(m[2]) * 1000), int(m[3], 16) & 0x1FFFFFFF,
                    list(bytes.fromhex(m[4]))))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run-mcap", required=True)
    ap.add_argument("--map", required=True)
    ap.add_argument("--candump", required=True)
    args = ap.parse_args()
    refused = subprocess.run([args.run_mcap, "--run", ".", "--map", args.map, "--foxglove", "0.0.0.0:1"],
                             capture_output=True, text=True, timeout=60)
    check(refused.returncode == 1 and "loopback" in refused.stderr, f"0.0.0.0 refused: {refused.stderr.strip()}")
    lines = pathlib.Path(args.candump).read_text().splitlines(keepends=True)
    expected = frames_of(args.candump)
    with tempfile.TemporaryDirectory() as tmp:
        run = pathlib.Path(tmp)
        port = free_port()
        server = subprocess.Popen([args.run_mcap, "--run", str(run), "--map", args.map, "--block", "7,9",
                                   "--foxglove", f"127.0.0.1:{port}", "--pose-file", str(run / "pose.txt")],
                                  stdout=subprocess.PIPE, text=True)
        check("foxglove.websocket.v1" in server.stdout.readline(), "the server says where it serves")
        opts = Options()
        for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
            opts.add_argument(arg)
        driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
        try:
            driver.get(f"file://{HERE / 'live_client.html'}?port={port}")
            WebDriverWait(driver, 60).until(lambda d: d.execute_script("return window.live.subscribed"))
            live = driver.execute_script("return window.live")
            check(live["protocol"] == "foxglove.websocket.v1", f"subprotocol {live['protocol']}")
            check(live["serverInfo"] is not None, "serverInfo first")
            schemas = {c["topic"]: (c["schemaName"], c["encoding"], c["schemaEncoding"]) for c in live["channels"]}
            check(schemas == {"/map": ("foxglove.SceneUpdate", "json", "jsonschema"),
                              "/can/frames": ("rig.CanFrame", "json", "jsonschema"),
                              "/truth/pose": ("foxglove.PoseInFrame", "json", "jsonschema")}, f"advertised {schemas}")
            with open(run / "candump.log", "w") as log:  # candump writes the log as the run goes
                for line in lines:
                    log.write(line)
                    log.flush()
            (run / "pose.txt").write_text("12.345 1.5000 -4.5000 -1.5708 pose\nworld 1\n")
            WebDriverWait(driver, 60).until(lambda d: d.execute_script(
                f"return window.live.can.length >= {len(expected)} && window.live.poses.length >= 1"
                " && (window.live.messages['/map'] ?? 0) >= 1"))
            time.sleep(0.3)  # anything more that would arrive (a duplicate) arrives now
            live = driver.execute_script("return window.live")
        finally:
            driver.quit()
            server.terminate()
            rc = server.wait(timeout=30)
        got = [(c["t"], c["id"], c["data"]) for c in live["can"]]
        check(len(got) == len(expected), f"{len(got)} CAN messages, candump.log has {len(expected)}")
        wrong = [i for i, (a, b) in enumerate(zip(got, expected)) if list(a) != list(b)]
        check(not wrong, f"CAN messages {wrong[:5]} differ from candump.log")
        check(live["poses"][0] == {"x": 1.5, "y": -4.5, "z": 0.0}, f"pose {live['poses'][:1]}")
        check(not live["errors"], f"client errors {live['errors']}")
        check(rc == 0, f"the server stopped with status {rc} on SIGTERM")
    print(f"live_view: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
