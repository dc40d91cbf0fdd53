#!/usr/bin/env python3
"""check_fleet.py --out DIR --robot NAME:X,Y [--robot ...] [options]

Checks a fleet run of tools/demo (--robot/--robots): several robots, one planning host
(planning_host fleet-serve), one robot process with every body. Independent of the
planner where it can be: each robot's goal is checked on the simulator's truth log (the
body's last pose), the bodies' distance by fleet_truth over every truth log, every action
started and ended once per robot on its truth log, a --kill's hold on the robot's event log
and its body's truth pose at that moment, and the planner's report only for what only it
knows (its result, retransmissions, waits, the killed robot's restart).
Exit 0 when every check holds; otherwise each failed check is printed, exit 1.
"""
import argparse
import glob
import json
import math
import os
import subprocess
import sys

from check_run import auth_on_the_wire, read_truth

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


def action_problems(path):
    """What breaks "every action starts once and ends once before the next starts" on a
    truth log (the simulator's record of the control host's probes), or []."""
    _, events = read_truth(path)
    problems, started, running = [], set(), None
    for ev in events:
        if ev["kind"] == "start":
            if running is not None:
                problems.append("line %d: action %d started while %d ran" % (ev["line"], ev["id"], running))
            if ev["id"] in started:
                problems.append("line %d: action %d started twice" % (ev["line"], ev["id"]))
            started.add(ev["id"])
            running = ev["id"]
        else:
            if running != ev["id"]:
                problems.append("line %d: action %d ended but %s was running" % (ev["line"], ev["id"], running))
            running = None
    if running is not None:
        problems.append("action %d never ended" % running)
    if not started:
        problems.append("no action ran")
    return problems


def cell_at(path, t_s):
    """The cell of the body's tick pose nearest time t_s on its truth log."""
    ticks, _ = read_truth(path)
    if not ticks:
        return None
    _, x, y, _ = min(ticks, key=lambda tick: abs(tick[0] - t_s))
    return (round(x / CELL_M), round(-y / CELL_M))


def check_kill(check, out, report, spec):
    """--kill NAME:X,Y: robot NAME's hold fired as its body entered (X,Y) (the robot's
    event log, and the body's truth pose then), the control host was killed there and
    resumed from its core memory, and the planner saw NAME's control host restart."""
    name, cell = spec.split(":")
    where = tuple(int(v) for v in cell.split(","))
    events_path = os.path.join(out, "robot-events.log")
    lines = open(events_path).read().splitlines() if os.path.exists(events_path) else []
    holds = [ln for ln in lines if ln.startswith("hold kill-control-") and ln.endswith(" robot=" + name)]
    fired = [ln for ln in lines if ln.startswith("fired %s: " % name) and "enter=%d,%d:hold:kill-control-" % where in ln]
    check(len(holds) == 1 and len(fired) == 1,
          "robot %s's hold fired once on entering %s (robot-events.log: %s)" % (name, where, holds + fired))
    check(not any(ln.startswith("unfired events remain") for ln in lines), "no robot's event stayed unfired")
    if holds:
        t_s = float(holds[0].split(" t=")[1].split()[0])
        at = cell_at(os.path.join(out, "truth.%s.log" % name), t_s)
        check(at == where, "robot %s's body stood on %s at the hold (t=%.3f s) by its truth log (got %s)"
              % (name, where, t_s, at))
    control = open(os.path.join(out, "control.%s.log" % name)).read()
    check(control.count("killed (SIGKILL)") == 1 and control.count("resumed from core memory") == 1,
          "robot %s's control host was killed once and resumed once from its core memory" % name)
    r = next((r for r in report["robots"] if r["name"] == name), None)
    check(r is not None and r["peer_restarts"] >= 1,
          "the planner's session of robot %s saw its control host restart (%s)" % (name, r and r["peer_restarts"]))


def hold_time(lines, kind, name=None):
    """The simulated time of the one hold of KIND (robot-events.log; on robot NAME's schedule
    when given), or None."""
    holds = [ln for ln in lines if ln.startswith("hold %s-" % kind) and (name is None or ln.endswith(" robot=" + name))]
    return float(holds[0].split(" t=")[1].split()[0]) if len(holds) == 1 else None


def check_leave(check, out, report, spec):
    """--leave NAME:X,Y: robot NAME's control host was SIGKILLed for good as its body entered
    (X,Y) (tools/demo --at enter=X,Y:leave-control:NAME), the planning host took NAME to have
    left and planned the others around it, the body stood still from then until NAME's
    control host joined again (--at [R/]WHEN:join-control:NAME, the one join), and the
    planner had it back."""
    name, cell = spec.split(":")
    where = tuple(int(v) for v in cell.split(","))
    events_path = os.path.join(out, "robot-events.log")
    lines = open(events_path).read().splitlines() if os.path.exists(events_path) else []
    t_leave, t_join = hold_time(lines, "leave-control", name), hold_time(lines, "join-control")
    check(t_leave is not None and t_join is not None and t_leave < t_join,
          "robot %s left once and joined once, in that order (holds at %s and %s s)" % (name, t_leave, t_join))
    truth = os.path.join(out, "truth.%s.log" % name)
    if t_leave is not None:
        at = cell_at(truth, t_leave)
        check(at == where, "robot %s's body stood on %s as it left (t=%.3f s) by its truth log (got %s)"
              % (name, where, t_leave, at))
    if t_leave is not None and t_join is not None:
        # With its wheels off the body coasts to rest (the drive's motor lag, firmware_sim/diff_drive)
        # within half a second, then stands.
        ticks, _ = read_truth(truth)
        away = [(t, x, y) for t, x, y, _ in ticks if t_leave <= t <= t_join]
        rest = [(x, y) for t, x, y in away if t >= t_leave + 0.5]

        def spread(points):
            return max((math.hypot(x - points[0][0], y - points[0][1]) for x, y in points), default=0.0)
        coast, moved = spread([(x, y) for _, x, y in away]), spread(rest)
        check(rest and coast < 0.1 and moved < 0.002,
              "robot %s's body came to rest and stood while it was gone (%d ticks; coasted %.3f m, then moved %.4f m)"
              % (name, len(away), coast, moved))
    plan = open(os.path.join(out, "plan.log")).read()
    check("[fleet] robot %s left" % name in plan and "robot %s has left: planned around" % name in plan,
          "the planning host took robot %s to have left and planned the others around it" % name)
    check("[fleet] robot %s is back" % name in plan, "the planning host had robot %s back" % name)
    check(report.get("leaves", 0) >= 1 and report.get("rejoins", 0) >= 1,
          "the report counts the leave and the rejoin (%s, %s)" % (report.get("leaves"), report.get("rejoins")))


def check_auth(check, out, report):
    """--auth: the fleet ran authenticated (tools/demo --auth): the planning host and every
    control host incarnation said so at its start, every robot's session sent Auth frames
    and verified MACs, and the Auth frames on the wire check out with the key (candecode)."""
    check(report.get("authenticated") is True, "the planning host's report says authenticated")
    for r in report["robots"]:
        check(r.get("auth_sent", 0) > 0 and r.get("auth_verified", 0) > 0,
              "robot %s's session sent Auth frames and verified MACs (sent %s, verified %s, bad-mac %s)"
              % (r["name"], r.get("auth_sent"), r.get("auth_verified"), r.get("bad_mac")))
    starts = [ln for ln in open(os.path.join(out, "plan.log")).read().splitlines() if ln.startswith("[fleet] serving")]
    check(starts and all("authenticated" in ln for ln in starts), "the planning host says authenticated: %s" % starts)
    for r in report["robots"]:
        log = os.path.join(out, "control.%s.log" % r["name"])
        lines = [ln for ln in open(log).read().splitlines() if ln.startswith("[ctrl] serving on")] if os.path.exists(log) else []
        check(lines and all("authenticated" in ln for ln in lines),
              "every start of robot %s's control host says authenticated: %s" % (r["name"], lines))
    decoded = [ln for ln in open(os.path.join(out, "candump.decoded.txt")) if ln.strip() and ln.startswith("(")]
    auth, ok, wrong = auth_on_the_wire(decoded)
    check(not wrong, "%d of %d frames on the wire are Auth frames, %d of them check out with the key %s"
          % (auth, len(decoded), ok, wrong))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--robot", action="append", default=[], help="NAME:X,Y, a robot and its goal cell")
    ap.add_argument("--tasks", help="FILE: the robots and their goals as tools/demo gave or drew them "
                    "(one NAME:X,Y,D:X,Y[,D] a line), besides any --robot; without --robot and --tasks: "
                    "OUT/fleet-tasks.txt, the tasks tools/demo --robots N drew")
    ap.add_argument("--min-retransmissions", type=int, default=0,
                    help="the planner's sessions retransmitted at least this many frames in all (loss acted)")
    ap.add_argument("--min-waits", type=int, default=0, help="robots' steps that waited for another robot")
    ap.add_argument("--leave", action="append", default=[],
                    help="NAME:X,Y, robot NAME's control host was SIGKILLed for good as it entered (X,Y) "
                    "(--at enter=X,Y:leave-control:NAME) and later joined again (join-control)")
    ap.add_argument("--kill", action="append", default=[],
                    help="NAME:X,Y, robot NAME's control host was SIGKILLed as it entered (X,Y) (tools/demo "
                    "--at enter=X,Y:kill-control:NAME) and resumed")
    ap.add_argument("--auth", action="store_true",
                    help="the fleet ran authenticated (tools/demo --auth): every host said so, every session "
                    "verified MACs, the Auth frames on the wire check out with the key")
    a = ap.parse_args()
    if not a.robot and not a.tasks:
        a.tasks = os.path.join(a.out, "fleet-tasks.txt")
    if a.tasks:
        for line in open(a.tasks).read().split():
            name, _, goal = line.split(":")
            a.robot.append("%s:%s" % (name, ",".join(goal.split(",")[:2])))
    if not a.robot:
        ap.error("no robots in %s" % a.tasks)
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
        problems = action_problems(truth) if os.path.exists(truth) else ["no truth log"]
        check(not problems, "robot %s: every action started and ended once on its truth log %s" % (name, problems))
    for spec in a.kill:
        check_kill(check, a.out, report, spec)
    for spec in a.leave:
        check_leave(check, a.out, report, spec)
    if a.auth:
        check_auth(check, a.out, report)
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
