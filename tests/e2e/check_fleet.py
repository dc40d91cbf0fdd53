#!/usr/bin/env python3
"""check_fleet.py --out DIR --robot NAME:X,Y [--robot ...] [options]

Checks a fleet run of tools/demo (--robot/--robots): several robots, one planning host
(planning_host fleet-serve), one robot process with every body. Independent of the
planner where it can be: each robot's goal is checked on the simulator's truth log (the
body's last pose), the bodies' distance by fleet_truth over every truth log, and the
planner's report only for what only it knows (its result, retransmissions, waits).
Exit 0 when every check holds; otherwise each failed check is printed, exit 1.
"""
import argparse
import glob
import json
import os
import subprocess
import sys

CELL_M = 0.5  # route::kCellPitch_m


def last_pose_cell(path):
    last = None
    with open(path) as f:
        for line in f:
            if not line.strip() or line.startswith("#"):
                continue
            parts = line.split()
            if len(parts) >= 5 and parts[4] == "tick":
                last = (float(parts[1]), float(parts[2]))
    if last is None:
        return None
    return (round(last[0] / CELL_M), round(-last[1] / CELL_M))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--robot", action="append", default=[], help="NAME:X,Y, a robot and its goal cell")
    ap.add_argument("--min-retransmissions", type=int, default=0,
                    help="the planner's sessions retransmitted at least this many frames in all (loss acted)")
    ap.add_argument("--min-waits", type=int, default=0, help="robots' steps that waited for another robot")
    a = ap.parse_args()
    build = os.environ.get("RIG_BUILD_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "build"))
    failed = []

    def check(ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            failed.append(what)

    with open(os.path.join(a.out, "report.json")) as f:
        report = json.load(f)
    check(report["outcome"] == "goal", "the planning host's outcome is goal (got %s)" % report["outcome"])
    by_name = {r["name"]: r for r in report["robots"]}
    check(len(by_name) == len(a.robot), "%d robots in the report (got %d)" % (len(a.robot), len(by_name)))
    for spec in a.robot:
        name, cell = spec.split(":")
        goal = tuple(int(v) for v in cell.split(","))
        r = by_name.get(name)
        check(r is not None and r["at_goal"], "robot %s at its goal by the planner's report" % name)
        truth = os.path.join(a.out, "truth.%s.log" % name)
        at = last_pose_cell(truth) if os.path.exists(truth) else None
        check(at == goal, "robot %s's body ends on %s by its truth log (got %s)" % (name, goal, at))
    logs = sorted(glob.glob(os.path.join(a.out, "truth.*.log")))
    ft = subprocess.run([os.path.join(build, "firmware_sim", "fleet_truth")] + logs, capture_output=True, text=True)
    check(ft.returncode == 0, "fleet_truth: no two bodies closer than one body length (%s)" % ft.stdout.strip())
    retrans = sum(r["frames_retransmitted"] for r in report["robots"])
    check(retrans >= a.min_retransmissions,
          "the planner's sessions retransmitted %d frames (at least %d)" % (retrans, a.min_retransmissions))
    check(report["waits_for_others"] >= a.min_waits,
          "%d steps waited for another robot (at least %d)" % (report["waits_for_others"], a.min_waits))
    print("check_fleet: %d checks failed" % len(failed) if failed else "check_fleet: all checks hold")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
