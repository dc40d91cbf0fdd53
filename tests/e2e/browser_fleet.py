#!/usr/bin/python3
"""browser_fleet: the operator console of a fleet in a real headless Chromium during a real run.

Three robots whose routes cross on maps/etl1975.map (a 3,3,E -> 15,15; b 15,3,W -> 3,15;
c 9,15,N -> 9,3; no faults), run by tools/demo --robot ... (planning_host fleet-serve with
its console) as browser_console.py runs one robot (browser_rig.py). The robot process
freezes every body's clock at two moments (--at WHEN:wait:TAG:NAME), and meanwhile
Chromium, driven by Selenium:
  1. as c enters (9,12) on its first go-ahead: sees the map once and every robot drawn in
     its own colour (the map message's), the fleet's table with a row per robot and a DEQ_E
     per robot; a command without a robot's name is refused naming the robots; it chooses
     c in the robot selector and clicks Pause (accepted: "hand-over paused: c"); it also
     sees every robot's true pose (the robot process's truth files), c's within a cell of
     (9,12);
  2. as a enters (15,12), on its last go-ahead: c has ended the step it was on and waits at
     S(9,9,N), paused, nothing handed (no queued or running DEQ_E entry), while a has moved
     on; every robot's DEQ_E has changed since (1); it types `c: goal 15,9,E` (accepted)
     and resumes c with the key R (accepted).
tools/operator, on this machine, prints every robot's status (one robot's with its name)
and refuses a robot the fleet has not. Then the run must end with every robot at its goal, c's the new one: fleet-serve's report
says c stands on S(15,9,E), its log holds the accepted commands and more than one fleet
plan, and c's truth log (the simulator's) ends within a cell of (15,9).
Every wait is for a state of the page or of the run, with a deadline only for failure.

usage: tests/e2e/browser_fleet.py [--out DIR] [--port N] [--lane auto|vm|native]
exit status: 0 pass, 1 fail.
"""
import json
import subprocess
import sys

from selenium.webdriver.common.by import By

from browser_rig import (DEADLINE_S, TOP, Checks, chrome, console_token, end_rig, open_console, parse_args, post_status,
                         shown, start_rig, text, wait_for_file_line)

ROBOTS = ["a:3,3,E:15,15", "b:15,3,W:3,15", "c:9,15,N:9,3"]
NAMES = [r.split(":")[0] for r in ROBOTS]


def fleet_view(d):
    """Per robot: its drawn colour and place, its table row, its DEQ_E rows (id, status)."""
    return d.execute_script("""
      const out = {};
      for (const name of arguments[0]) {
        const c = document.getElementById('robot-' + name);
        const row = document.querySelector(`#fleet-table tr[data-robot='${name}']`);
        out[name] = {
          fill: c ? c.getAttribute('fill') : null, state: c ? c.dataset.state : null,
          row: row ? [...row.cells].map(td => td.textContent) : null,
          deqe: [...document.querySelectorAll(`#fleet-robot-${name} tbody tr`)].map(r => [r.dataset.id, r.className]),
        };
      }
      return out;""", NAMES)


def last_cell(truth_log):
    """The last pose of a truth log ('t_s x_m y_m theta_rad' lines), as map cells."""
    rows = [l.split() for l in truth_log.read_text().splitlines() if l and not l.startswith("#")]
    x_m, y_m = float(rows[-1][1]), float(rows[-1][2])
    return x_m / 0.5, -y_m / 0.5


def operator(port, out, *words):
    """tools/operator against the console, with the run's token file: (exit status, output)."""
    r = subprocess.run([str(TOP / "tools/operator"), "--console", f"127.0.0.1:{port}", "--token-file",
                        str(out / "console.token"), *words],
                       capture_output=True, text=True, timeout=120)
    return r.returncode, r.stdout + r.stderr


def main():
    a, out = parse_args(__doc__, "browser_fleet", 18471)
    args = [x for r in ROBOTS for x in ("--robot", r)]
    rig = start_rig(args + ["--block", "none", "--at", "enter=9,12:wait:fleet1:c", "--at", "enter=15,12:wait:fleet2:a"],
                    out, a.port, a.lane)
    checks = Checks("browser_fleet")
    expect = checks.expect

    seen1 = seen2 = None
    try:
        wait_for_file_line(out / "robot-events.log", "hold wait-fleet1", rig, "browser_fleet")
        token = console_token(out, rig)
        code, body = post_status(a.port, b"pause", token)
        expect(code == 200 and body.get("accepted") is False and "robots: a, b, c" in body.get("text", ""),
               f"a command without a robot's name: {code} {body}")
        rc, said = operator(a.port, out, "status")
        expect(rc == 0 and all(f"robot {n} (node {k + 1}): step " in said for k, n in enumerate(NAMES)),
               f"tools/operator status: {rc} {said!r}")
        rc, said = operator(a.port, out, "d:", "pause")
        expect(rc == 2 and "no robot 'd' in the fleet (robots: a, b, c)" in said, f"tools/operator d: pause: {rc} {said!r}")
        driver = chrome()
        try:
            page = open_console(driver, a.port, token)
            colours = driver.execute_script(
                "return fetch('/api/status', {headers: {'X-Console-Token': arguments[0]}})"
                ".then(r => r.json()).then(s => s.robots.map(r => r.colour));", token)
            page.until(lambda d: all(v["fill"] and v["row"] and v["deqe"] for v in fleet_view(d).values()))
            seen1 = fleet_view(driver)
            expect([seen1[n]["fill"] for n in NAMES] == colours and len(set(colours)) == 3,
                   f"robots drawn in {[seen1[n]['fill'] for n in NAMES]}, the fleet's colours are {colours}")
            expect(shown(driver, "fleet") and not shown(driver, "single"), "the page does not show the fleet's panels")
            # The simulator's truth, one ring a robot: c's where the clock stands, entering (9,12).
            page.until(lambda d: d.execute_script("return document.querySelectorAll('#layer-truth circle').length") == 3)
            tx, ty = driver.execute_script("const c = document.querySelector('#truth-c circle');"
                                           "return [parseFloat(c.getAttribute('cx')), parseFloat(c.getAttribute('cy'))];")
            expect(abs(tx - 9) <= 0.5 and abs(ty - 12) <= 1, f"c's truth is drawn at ({tx:.2f},{ty:.2f}), not near (9,12)")
            driver.save_screenshot(str(out / "fleet-held1.png"))
            driver.execute_script("document.getElementById('robot-select').value = 'c';")
            driver.find_element(By.ID, "pause").click()
            page.until(lambda d: shown(d, "paused") and "c" in text(d, "paused"))
            answer = text(driver, "answer")
            expect(answer.startswith("accepted: c: pause"), f"pause answer: {answer!r}")
            (out / "release-fleet1").touch()  # a drives on; the clock freezes again as a enters (15,12)
            wait_for_file_line(out / "robot-events.log", "hold wait-fleet2", rig, "browser_fleet")

            def c_waits(d):
                v = fleet_view(d)
                return v["c"]["state"] == "9,9,N" and all(st not in ("queued", "running") for _, st in v["c"]["deqe"]) \
                    and v["a"]["state"] not in (None, "3,3,E", "9,3,E")
            page.until(c_waits)
            seen2 = fleet_view(driver)
            expect(seen2["c"]["row"][6] == "paused", f"c's row: {seen2['c']['row']}")
            rc, said = operator(a.port, out, "c:", "status")
            expect(rc == 0 and "robot c (node 3): step 8/24, driving" in said and "hand-over paused" in said
                   and "robot a " not in said, f"tools/operator c: status: {rc} {said!r}")
            for n in NAMES:
                expect(seen2[n]["deqe"] != seen1[n]["deqe"], f"robot {n}'s DEQ_E did not change: {seen1[n]['deqe']}")
            driver.save_screenshot(str(out / "fleet-held2.png"))
            line = driver.find_element(By.ID, "command")
            line.send_keys("c: goal 15,9,E")
            driver.find_element(By.ID, "send").click()
            page.until(lambda d: text(d, "answer").startswith("accepted: c: goal 15,9,E"))
            driver.find_element(By.TAG_NAME, "body").send_keys("r")
            page.until(lambda d: not shown(d, "paused"))
            answer = text(driver, "answer")
            expect(answer.startswith("accepted: c: resume"), f"resume answer: {answer!r}")
        finally:
            driver.quit()
        (out / "release-fleet2").touch()
        rig.wait(timeout=DEADLINE_S)
    finally:
        end_rig(rig, out, ("fleet1", "fleet2"))
    expect(rig.returncode == 0, f"the rig exited {rig.returncode} (see {out}/browser-rig.log)")
    if rig.returncode == 0:
        report = json.load(open(out / "report.json"))
        robots = {r["name"]: r for r in report["robots"]}
        expect(report["outcome"] == "goal" and all(r["at_goal"] for r in robots.values()), f"report: {report}")
        expect(robots["c"]["present"] == "S(15,9,E)", f"c ends at {robots['c']['present']}, not S(15,9,E)")
        expect(report["fleet_plans"] >= 2, f"{report['fleet_plans']} fleet plans: no re-plan for c's goal")
        log = (out / "plan.log").read_text()
        for what in ("[plan c] operator pause: ", "[fleet] operator c: goal S(15,9,E): accepted", "[plan c] operator resume: "):
            expect(what in log, f"plan.log lacks '{what}'")
        x, y = last_cell(out / "truth.c.log")
        expect(abs(x - 15) <= 1 and abs(y - 9) <= 1, f"c's truth ends at ({x:.2f},{y:.2f}), not near (15,9)")
    return checks.verdict(lambda: (
        f"3 robots drawn in their colours, c paused and waiting at S(9,9,N) while a moved on to "
        f"{seen2['a']['state']}, every DEQ_E changed, c's new goal S(15,9,E) reached; report and truth agree"))


if __name__ == "__main__":
    sys.exit(main())
