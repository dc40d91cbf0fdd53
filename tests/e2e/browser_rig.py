"""browser_rig: what the browser tests of the operator console share (browser_console.py,
one robot; browser_fleet.py, a fleet): the rig started by tools/demo (inside tools/canvm
with the console's port forwarded out of the VM and the rig-plan namespace, or natively
where the kernel has CAN), waits on the rig's files, headless Chromium, and reading the
page in one script call (the page redraws on every snapshot: an element found a moment
ago may have been replaced). Every wait is for a state of the page or of the run, with a
deadline only for failure.

The console obeys only its token (planning_host/console/console_token.hpp): tools/demo
writes it to OUT/console.token; the tests open the page as tools/demo prints its URL
(#token=...), send it with their own requests (X-Console-Token) and give the file to
tools/operator. The console's port is the same inside the VM as on this machine: the
console answers only requests whose Host names its own address."""
import argparse
import json
import os
import pathlib
import subprocess
import time
import urllib.error
import urllib.request

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.support.ui import WebDriverWait

TOP = pathlib.Path(__file__).resolve().parents[2]
DEADLINE_S = 900  # for failure only: a VM run on a loaded machine takes minutes


def can_native():
    if os.geteuid() != 0:
        return False
    r = subprocess.run(["ip", "link", "add", "dev", "rigprobe0", "type", "vxcan", "peer", "name", "rigprobe1"],
                       capture_output=True)
    if r.returncode != 0:
        return False
    subprocess.run(["ip", "link", "del", "rigprobe0"], capture_output=True)
    return True


def start_rig(demo_args, out, port, lane):
    """tools/demo with `demo_args`, its console on this machine's `port`; returns the process."""
    out.mkdir(parents=True, exist_ok=True)
    for f in out.glob("release-*"):
        f.unlink()
    (out / "robot-events.log").unlink(missing_ok=True)
    lane = lane if lane != "auto" else ("native" if can_native() else "vm")
    (out / "console.token").unlink(missing_ok=True)
    demo = [str(TOP / "tools/demo"), "--lane", "native", "--no-build", "--no-render", "--out", str(out),
            "--console", f"127.0.0.1:{port}"] + demo_args
    if lane == "vm":
        cmd = [str(TOP / "tools/canvm"), "--timeout", str(DEADLINE_S), "--forward", f"{port}:{port}", "--"] + demo
    else:
        cmd = demo
    log = open(out / "browser-rig.log", "w")
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)


def wait_for_file_line(path, prefix, proc, who="browser_console"):
    end = time.monotonic() + DEADLINE_S
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise SystemExit(f"{who}: the rig ended (exit {proc.returncode}) before '{prefix}'")
        try:
            if any(line.startswith(prefix) for line in path.read_text().splitlines()):
                return
        except FileNotFoundError:
            pass
        time.sleep(0.2)
    raise SystemExit(f"{who}: no '{prefix}' in {path}")


def console_token(out, proc=None):
    """The run's console token (OUT/console.token, written by tools/demo at its start)."""
    end = time.monotonic() + DEADLINE_S
    while time.monotonic() < end:
        if proc is not None and proc.poll() is not None:
            raise SystemExit(f"the rig ended (exit {proc.returncode}) before writing {out}/console.token")
        try:
            token = (out / "console.token").read_text().strip()
            if token:
                return token
        except FileNotFoundError:
            pass
        time.sleep(0.2)
    raise SystemExit(f"no {out}/console.token")


def chrome(*extra_args):
    opts = Options()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1500,1000",
                *extra_args):
        opts.add_argument(arg)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)


def text(driver, element_id):
    return driver.execute_script(f"const e = document.getElementById('{element_id}'); return e ? e.textContent : '';")


def shown(driver, element_id):
    return driver.execute_script(f"return !document.getElementById('{element_id}').hidden;")


def post_status(port, body, token, length=None):
    """The HTTP status of POST /api/command with this body and token (and a forged Content-Length)."""
    req = urllib.request.Request(f"http://127.0.0.1:{port}/api/command", data=body, method="POST",
                                 headers={"X-Console-Token": token})
    if length is not None:
        req.add_header("Content-Length", str(length))
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.load(r)
    except urllib.error.HTTPError as e:
        return e.code, json.load(e)


def end_rig(rig, out, holds):
    """Releases every hold (a test that failed midway leaves none held), ends the rig if it
    still runs, and returns its exit status."""
    for h in holds:
        (out / f"release-{h}").touch()
    if rig.poll() is None:
        rig.terminate()
        rig.wait()
    return rig.returncode


class Checks:
    """A test's findings: expect() notes every check that failed and goes on; verdict()
    prints them (or the test's ok line) and gives the exit status."""

    def __init__(self, who):
        self.who = who
        self.problems = []

    def expect(self, ok, what):
        if not ok:
            self.problems.append(what)
        return ok

    def verdict(self, ok_line):
        for p in self.problems:
            print(f"{self.who}: {p}")
        if not self.problems:
            print(f"{self.who}: ok ({ok_line()})")
        return 1 if self.problems else 0


def parse_args(doc, name, port):
    """The tests' options (--out, --port, --lane); returns them and the out folder."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--out", default=str(TOP / "build/e2e" / name))
    ap.add_argument("--port", type=int, default=port, help="the console's port on this machine")
    ap.add_argument("--lane", default="auto", choices=["auto", "vm", "native"])
    a = ap.parse_args()
    return a, pathlib.Path(a.out)


def get_status(port, token):
    """GET /api/status with this token: (HTTP status, the JSON body)."""
    req = urllib.request.Request(f"http://127.0.0.1:{port}/api/status", headers={"X-Console-Token": token})
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.load(r)
    except urllib.error.HTTPError as e:
        return e.code, json.load(e)


def open_console(driver, port, token):
    """Opens the console's page with the URL tools/demo prints (the token in its fragment)
    and waits until it is live with the map drawn; returns the page's wait (a deadline for
    failure only)."""
    page = WebDriverWait(driver, 120, poll_frequency=0.1)
    driver.get(f"http://127.0.0.1:{port}/#token={token}")
    page.until(lambda d: text(d, "conn") == "live")
    page.until(lambda d: d.execute_script("return document.querySelectorAll('#map rect[data-cell]').length") > 50)
    return page
