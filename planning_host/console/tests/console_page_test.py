#!/usr/bin/python3
"""console_page_test: the console's page in headless Chromium, without a rig: the page's
drawing functions are fed messages by hand, as a planning host would send them.

A fleet robot's name is whatever `planning_host fleet-serve --robot NAME:...` was given;
the page put it into innerHTML, so a name like <img src=x onerror=...> ran its script in
the console's origin (which holds the token and may command the robot). Here names made of
HTML must come out as text: no element made from them, no script run, the name readable
as given in the fleet table and the robot's panel.

usage: console_page_test.py [--web DIR]   (default: the page beside this test)
exit status: 0 pass, 1 fail.
"""
import argparse
import pathlib
import sys

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service

EVIL = ['<img src=x onerror="window.pwned=1">', '"><svg onload="window.pwned=2"></svg>']


def robot(i, name):
    s = {"x": 1, "y": 1, "dir": "N"}
    return {"name": name, "node": i + 1, "colour": "#c00",
            "robot": {"planner": {"present": s, "goal": s, "paused": False}, "route": [], "deq_e": [], "deq_p": [],
                      "link": {"state": "none"}, "truth": None, "world": None},
            "fleet": {"step": 0, "steps": 1, "current": None, "phase": "between", "waits_for": [], "at_goal": False,
                      "goal": "S(1,1,N)", "in_conflict": False}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--web", default=str(pathlib.Path(__file__).resolve().parents[1] / "web"))
    a = ap.parse_args()
    opts = Options()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        opts.add_argument(arg)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    problems = []
    try:
        driver.get((pathlib.Path(a.web) / "index.html").resolve().as_uri())
        snapshot = {"type": "snapshot", "robots": [robot(i, n) for i, n in enumerate(EVIL)],
                    "fleet": {"plans": 1, "steps_started": 0, "waits_for_others": 0, "findings_shared": 0,
                              "replan_due": False, "unreachable_reason": "", "finished": False, "history": []},
                    "console": {"clients": 1, "dropped": 0, "refused": 0}}
        driver.execute_script("""
          drawMap({type: "map", width: 5, height: 5, routes: [[1, 1]], decision_points: [],
                   robots: arguments[0].robots.map((r) => ({name: r.name, node: r.node, colour: r.colour}))});
          drawSnapshot(arguments[0]);""", snapshot)
        driver.execute_script("return new Promise((done) => setTimeout(done, 300));")  # an img's onerror is async
        seen = driver.execute_script("""
          return {pwned: window.pwned === undefined ? null : window.pwned,
                  imgs: document.querySelectorAll('img').length,
                  svgs: document.querySelectorAll('svg').length,
                  table: document.getElementById('fleet-table').textContent,
                  panels: [...document.querySelectorAll('.fleet-robot h3')].map((h) => h.textContent),
                  options: [...document.querySelectorAll('#robot-select option')].map((o) => o.textContent)};""")
        if seen["pwned"] is not None:
            problems.append(f"a robot's name ran as script (window.pwned = {seen['pwned']})")
        if seen["imgs"] or seen["svgs"] != 1:  # the map's own svg only
            problems.append(f"a robot's name made elements: {seen['imgs']} img, {seen['svgs']} svg")
        for n in EVIL:
            if f"{n} (node" not in seen["table"]:
                problems.append(f"the fleet table lacks the name as text {n!r}: {seen['table']!r}")
            if f"{n}: DEQ_E — handed actions" not in seen["panels"]:
                problems.append(f"the robot panels lack the name as text {n!r}: {seen['panels']}")
        if seen["options"] != EVIL:
            problems.append(f"the robot selector: {seen['options']}")
    finally:
        driver.quit()
    for p in problems:
        print(f"console_page_test: {p}")
    if not problems:
        print("console_page_test: ok (robot names made of HTML drawn as text)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
