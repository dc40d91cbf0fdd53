#!/usr/bin/python3
"""Checks one rig run (the output folder of tools/demo) against what must hold.

Truth comes from the simulator's truth log, not from the hosts' own claims: every action
the planner saw reported must have started and ended exactly once on the real robot, one
after another, none that the planner did not see, and the robot must really stand on the
goal. Exit status 0 when everything holds; otherwise each broken expectation is printed.
"""
import argparse
import json
import math
import re
import sys

CELL_PITCH_M = 0.5  # route/route.hpp kCellPitch_m
HEADING = {"E": 0.0, "N": math.pi / 2, "W": math.pi, "S": -math.pi / 2}

problems = []


def expect(cond, what):
    if not cond:
        problems.append(what)
    return cond


def parse_state(text):
    x, y, d = text.split(",")
    return int(x), int(y), d


def read_truth(path):
    ticks, events = [], []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.strip() or line.startswith("#"):
                continue
            parts = line.split()
            t, x, y, th, kind = float(parts[0]), float(parts[1]), float(parts[2]), float(parts[3]), parts[4]
            if kind == "tick":
                ticks.append((t, x, y, th))
            else:
                events.append({"kind": kind, "id": int(parts[5]), "action": parts[6],
                               "ok": parts[7] == "ok", "x": x, "y": y, "line": n})
    return ticks, events


def read_operator_log(out):
    """[(cmd, t_sent, t_answer, rc, answer)] from tools/demo's operator.log."""
    rows, sent = [], None
    try:
        lines = open(f"{out}/operator.log").read().splitlines()
    except FileNotFoundError:
        return rows
    for line in lines:
        kind, t, rest = line.split(" ", 2)
        if kind == "sent":
            sent = (rest, float(t))
        elif kind == "answer" and sent:
            m = re.match(r"rc=(\d+) (.*)", rest)
            rows.append((sent[0], sent[1], float(t), int(m.group(1)), m.group(2)))
            sent = None
    return rows


def frame_time(line):
    m = re.match(r"^\((\d+\.\d+)\)", line)
    return float(m.group(1)) if m else None


def check_operator(a, out, decoded, ticks, trace):
    """Operator commands keyed to the simulation: accepted, and their effect on the wire."""
    rows = read_operator_log(out)
    for cmd in a.operator:
        got = [r for r in rows if r[0] == cmd]
        expect(bool(got), f"operator.log has no answer to '{cmd}': {rows}")
        for r in got:
            expect(r[3] == 0, f"operator '{cmd}' was not accepted (exit {r[3]}): {r[4]}")
    frames = [(frame_time(line), line) for line in decoded if frame_time(line) is not None]
    if a.cancel_after_operator:
        got = [r for r in rows if r[0] == a.cancel_after_operator]
        expect(bool(got), f"operator.log has no '{a.cancel_after_operator}'")
        if got:
            t = got[0][1]
            before = [line for ft, line in frames if ft < t and " cancel tag=" in line]
            after = [line for ft, line in frames if ft >= t and " cancel tag=" in line]
            expect(not before, f"a Cancel went out before '{a.cancel_after_operator}': {before[:2]}")
            expect(bool(after), f"no Cancel on the wire after '{a.cancel_after_operator}'")
    if a.no_assign_while_paused:
        pauses = [r for r in rows if r[0] == "pause" and r[3] == 0]
        expect(bool(pauses), "no accepted pause in operator.log")
        for p in pauses:
            resume = next((r for r in rows if r[0] == "resume" and r[1] > p[2]), None)
            end = resume[1] if resume else float("inf")
            window = [line for ft, line in frames if p[2] <= ft < end]
            assigns = [line for line in window if "action-assign" in line]
            expect(bool(window), f"no frames on the wire during the pause at {p[2]}: the check would prove nothing")
            expect(not assigns, f"{len(assigns)} action-assign frames during the pause: {assigns[:2]}")
            asked = [line for line in window if "action-request" in line]
            expect(bool(asked), "the control host asked for no action during the pause: the check would prove nothing")
            if resume:
                later = [line for ft, line in frames if ft >= resume[2] and "action-assign" in line]
                expect(bool(later), "no action-assign after the resume: the hand-over never came back")
    for c in a.never_enters:
        x, y = map(int, c.split(","))
        hits = [t for t, tx, ty, _ in ticks if round(tx / CELL_PITCH_M) == x and round(-ty / CELL_PITCH_M) == y]
        expect(not hits, f"the robot entered ({x},{y}) at sim {hits[:1]}")
    notes = [e.get("note", "") for e in trace if e["type"] == "replan"]
    for n in a.replan_note:
        expect(any(n in x for x in notes), f"no re-plan because of '{n}': {notes}")


def check_answered(spec, out, decoded, trace):
    """--answered N:CHOICE: the planner asked question N, waited (nothing handed out between
    the question and the answer, in the trace and on the wire), and used the operator's
    CHOICE, which is not what it would have chosen alone."""
    n, choice = spec.split(":", 1)
    n = int(n)
    qs = [i for i, e in enumerate(trace) if e["type"] == "question" and e["id"] == n]
    ans = [i for i, e in enumerate(trace) if e["type"] == "answer" and e["id"] == n]
    expect(len(qs) == 1, f"the trace has {len(qs)} questions #{n}")
    expect(len(ans) == 1, f"the trace has {len(ans)} answers to question #{n}")
    if len(qs) != 1 or len(ans) != 1:
        return
    q, a = trace[qs[0]], trace[ans[0]]
    expect(choice in q["choices"], f"'{choice}' is not among question {n}'s choices {q['choices']}")
    expect(q["automatic"] != choice, f"the planner would have chosen '{choice}' alone: the check proves nothing")
    expect(a["choice"] == choice, f"question {n} was answered '{a['choice']}', not '{choice}'")
    between = [e for e in trace[qs[0]:ans[0]] if e["type"] == "transfer"]
    expect(not between, f"{len(between)} actions handed out while question {n} was open: {between[:2]}")
    if re.fullmatch(r"\d+,\d+,[NESW]", choice):
        x, y, d = choice.split(",")
        want = {"x": int(x), "y": int(y), "dir": d}
        expect(a["state"] == want, f"the answer's state {a['state']} is not {want}")
        replan = next((e for e in trace[ans[0]:] if e["type"] == "replan"), None)
        expect(replan is not None and replan["state"] == want,
               f"the planner did not re-plan from the operator's {choice}: {replan}")
    # On the wire: no ActionAssign from the moment tools/demo saw the question until it sent
    # the answer (the link kept running meanwhile: frames in that window).
    seen = [float(line.split()[1]) for line in open(f"{out}/operator.log") if line.startswith(f"question ") and line.split()[2] == str(n)]
    rows = [r for r in read_operator_log(out) if r[0] == f"answer {n} {choice}"]
    expect(bool(seen) and bool(rows), f"operator.log has no question {n} seen and answered: {seen} {rows}")
    if seen and rows:
        expect(rows[0][3] == 0, f"the answer was refused (exit {rows[0][3]}): {rows[0][4]}")
        window = [line for line in decoded if (ft := frame_time(line)) is not None and seen[0] <= ft < rows[0][1]]
        expect(bool(window), f"no frames on the wire while question {n} was open: the check would prove nothing")
        assigns = [line for line in window if "action-assign" in line]
        expect(not assigns, f"{len(assigns)} action-assign frames while question {n} was open: {assigns[:2]}")


def angle_diff(a, b):
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def auth_on_the_wire(decoded, forged=0):
    """The Auth frames of a decoded candump log of an authenticated run (candecode
    --auth-key-file): (their number, how many checked ok, what is wrong). At least 40% of
    the frames must be Auth frames and at least half of the genuine ones (all but the
    `forged` a forging node added, tools/demo --forge-auth) check out with the key."""
    auth = sum(1 for l in decoded if " auth for=" in l)
    # candecode checked them with the key (tools/demo passes it): netem may separate a frame
    # from its Auth frame, but a wrong key or a broken MAC would leave none ok.
    ok = sum(1 for l in decoded if " auth for=" in l and "[mac ok]" in l)
    wrong = []
    if auth * 5 < len(decoded) * 2:
        wrong.append(f"only {auth} of {len(decoded)} frames on the wire are Auth frames")
    if ok * 2 < auth - forged:
        wrong.append(f"only {ok} of {auth} Auth frames ({forged} of them forged) check out with the key (candecode)")
    return auth, ok, wrong


def check_auth(out, report, decoded, forged=0):
    """Authenticated run: every host incarnation said so at its start, the planner sent
    Auth frames and verified MACs, at least 40% of the frames on the wire are Auth frames,
    and at least half of those check out with the key (candecode --auth-key-file, which
    pairs each with the frame before it: netem's loss and jitter break some pairs)."""
    link = report.get("link", {})
    expect(link.get("auth_sent", 0) > 0, f"the planner sent no Auth frames: {link}")
    expect(link.get("auth_verified", 0) > 0, f"the planner verified no MAC: {link}")
    for log, tag in (("plan.log", "[plan] serving on"), ("control.log", "[ctrl] serving on")):
        lines = [l for l in open(f"{out}/{log}").read().splitlines() if l.startswith(tag)]
        expect(lines and all("authenticated" in l for l in lines),
               f"{log}: not every start says 'authenticated': {lines}")
    auth, ok, wire_problems = auth_on_the_wire(decoded, forged)
    for p in wire_problems:
        expect(False, p)
    # Figures for the log, on stderr: tools/campaign reads every stdout line as a verdict.
    print(f"check_run: {out}: authenticated: {link.get('auth_sent')} Auth frames sent, "
          f"{link.get('auth_verified')} MACs verified by the planner, {auth} of {len(decoded)} frames are "
          f"Auth frames, {ok} of them checked ok by candecode; dropped: {link.get('frame_errors', {})}",
          file=sys.stderr)


def check_flood(out, report):
    """Both flooders sent every kind; each host counted what reached it by kind."""
    sent = {}
    for side in ("plan", "ctrl"):
        try:
            stats = json.load(open(f"{out}/flood-{side}.json"))
        except (FileNotFoundError, json.JSONDecodeError) as e:
            expect(False, f"flood-{side}.json: {e}")
            continue
        for kind in ("noise", "bad-crc", "bad-length", "bad-field", "stale-tag", "replay"):
            expect(stats.get(kind, 0) > 0, f"the {side} side's flooder sent no {kind} frames: {stats}")
            sent[kind] = sent.get(kind, 0) + stats.get(kind, 0)
    errors = report["link"].get("frame_errors", {})
    # What reaches the planner's endpoint of each kind is counted under its reason.
    for reason in ("bad-crc", "wrong-length", "bad-field", "stale-session"):
        expect(errors.get(reason, 0) > 0, f"the planning host counted no {reason} frames: {errors}")
    expect(report["link"].get("duplicates_dropped", 0) > 0, "the planning host dropped no replayed duplicates")
    control = open(f"{out}/control.log").read()
    counters = re.findall(r"\[ctrl\] link counters: (.*)", control)
    expect(bool(counters), "the control host printed no link counters")
    if counters:
        ctrl = {k: int(v) for k, v in re.findall(r"([a-z-]+)=(\d+)", counters[-1].split(" errors:")[-1])}
        for reason in ("bad-crc", "wrong-length", "bad-field", "stale-session"):
            expect(ctrl.get(reason, 0) > 0, f"the control host counted no {reason} frames: {counters[-1]}")
        dup = re.search(r" dup=(\d+)", counters[-1])
        expect(dup is not None and int(dup.group(1)) > 0, "the control host dropped no replayed duplicates")
    ticks = re.findall(r"(\d+) ticks, (\d+) overruns", control)
    if ticks:
        n, over = map(int, ticks[-1])
        # Reported, not asserted: overruns are wall-clock work time, so a loaded machine
        # makes more of them whatever the link does (no test depends on machine speed).
        print(f"check_run: {out}: flood sent {sum(sent.values())} frames {sent}; control host "
              f"{over} overruns in {n} ticks ({100.0 * over / max(n, 1):.2f}%)")


def check_forged_auth(out, report, decoded):
    """A forging node answered every genuine Auth frame with a forged one (tools/demo
    --forge-auth): it forged throughout the run, and the hosts counted the forgeries (a
    failed MAC check, bad-mac, or an Auth frame that met no frame, unexpected-mac) without
    losing the run: the goal and every other check hold as without it."""
    try:
        stats = json.load(open(f"{out}/forge.json"))
    except (FileNotFoundError, json.JSONDecodeError) as e:
        expect(False, f"forge.json: {e}")
        return
    forged = stats.get("forged", 0)
    # Throughout the run: it answered at least half of the genuine Auth frames on the wire
    # (a share of the run's own frames, not a count that a faster machine would not reach).
    genuine = sum(1 for l in decoded if " auth for=" in l) - forged
    expect(forged > 0 and forged * 2 >= genuine,
           f"the forging node forged {forged} Auth frames for {genuine} genuine ones: {stats}")
    errors = report["link"].get("frame_errors", {})
    planner = errors.get("bad-mac", 0) + errors.get("unexpected-mac", 0)
    control = open(f"{out}/control.log").read()
    counters = re.findall(r"\[ctrl\] link counters: (.*)", control)
    expect(bool(counters), "the control host printed no link counters")
    ctrl = {}
    if counters:
        ctrl = {k: int(v) for k, v in re.findall(r"([a-z-]+)=(\d+)", counters[-1].split(" errors:")[-1])}
    host = ctrl.get("bad-mac", 0) + ctrl.get("unexpected-mac", 0)
    expect(planner > 0, f"the planning host counted no forged Auth frame: {errors}")
    expect(host > 0, f"the control host counted no forged Auth frame: {counters[-1:] }")
    # Each forgery is counted once by the host it was aimed at, except the few still
    # waiting (at most kAuthWaitSlots per host) when a host stopped.
    expect(planner + host + 8 >= forged,
           f"{forged} forged Auth frames, but only {planner} + {host} counted by the hosts")
    print(f"check_run: {out}: {forged} forged Auth frames; counted by the planning host {planner} "
          f"({errors}), by the control host {host}")


def check_controllers(out, report, cable_pulled):
    """Both controllers are named with their bus state in report.txt; the transport counters are
    in report.json, and a pulled cable shows as failed socket calls at the planner's end."""
    text = open(f"{out}/report.txt").read()
    for dev in ("can0", "can1"):
        expect(re.search(rf"^{dev}: can state ERROR-ACTIVE", text, re.M) is not None,
               f"report.txt does not show {dev} ERROR-ACTIVE at the end of the run")
    expect(re.search(r"^\[ctrl\] transport counters: sent=[1-9]", text, re.M) is not None,
           "report.txt has no transport counters of the control host")
    t = report.get("transport")
    if not expect(isinstance(t, dict), "report.json has no transport counters"):
        return
    expect(t["frames_sent"] > 0 and t["frames_received"] > 0, f"the planner's socket sent or received nothing: {t}")
    if cable_pulled:
        expect(t["send_failed"] + t["receive_failed"] > 0,
               f"can0 went down but the planner's socket reported no failure: {t}")


SEQUENCED = re.compile(r"^\((\d+\.\d+)\) \S+ [0-9A-F]{3} (up|down) +n(\d+) [a-z-]+ tag=(\d) seq=(\d+)\b")
FRAME_DIR = re.compile(r"^\((\d+\.\d+)\) \S+ [0-9A-F]{3} (up|down) ")
ACK = re.compile(r"^\((\d+\.\d+)\) \S+ [0-9A-F]{3} (up|down) +n(\d+) ack tag=(\d) next=(\d+) sack=([0-9A-F]{4})")


def ack_covers(nxt, sack, seq):
    """An Ack (next expected, selective bits) confirms seq (6-bit numbers, PROTOCOL.md §3.1, §12.4)."""
    behind = (nxt - seq) % 64
    if 1 <= behind <= 32:
        return True
    ahead = (seq - nxt - 1) % 64
    return ahead < 15 and bool(sack >> ahead & 1)


def retransmissions_and_ack_latency(decoded_lines):
    """The sequenced frames repeated in the log (Up: the control host's, Down: the planner's),
    and for each repeat the receiver's Ack latency [ms] (first transmission to the first Ack
    confirming it: same node and tag, the other direction) and whether that Ack was on the
    cable before the repeat (the sender had not read it yet: it stalled)."""
    first_sent, repeats, acks = {}, [], []
    last_down = 0.0  # the planner's last frame on the cable: after it, the planner has left
    for line in decoded_lines:
        d = FRAME_DIR.match(line)
        if d and d[2] == "down":
            last_down = max(last_down, float(d[1]))
        m = SEQUENCED.match(line)
        if m:
            key = line.split(") ", 1)[1].replace(" (repeat)", "").strip()
            if "(repeat)" not in line:
                first_sent[key] = float(m[1])
            elif key in first_sent:
                repeats.append((float(m[1]), first_sent[key], m[2], int(m[3]), int(m[4]), int(m[5])))
            continue
        a = ACK.match(line)
        if a:
            acks.append((float(a[1]), a[2], int(a[3]), int(a[4]), int(a[5]), int(a[6], 16)))
    out = []
    for t, t0, d, node, tag, seq in repeats:
        covering = [ta for ta, ad, an, at, nxt, sack in acks
                    if ta > t0 and ad != d and an == node and at == tag and ack_covers(nxt, sack, seq)]
        out.append({"dir": d, "latency_ms": (covering[0] - t0) * 1e3 if covering else None,
                    "after_ack": bool(covering) and covering[0] < t,
                    "after_planner_left": d == "up" and t > last_down})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", required=True, help="the run's output folder")
    ap.add_argument("--goal", required=True, help="X,Y,D")
    ap.add_argument("--failures", type=int, help="exact number of failed actions")
    ap.add_argument("--min-failures", type=int, default=0)
    ap.add_argument("--replans", type=int, help="exact number of re-plans in the trace")
    ap.add_argument("--failure-then-replan", action="store_true",
                    help="candump shows the failure report, then the cancel, then new actions")
    ap.add_argument("--planner-restarts", type=int, help="exact number of planner restarts seen by the control host")
    ap.add_argument("--control-restarts", type=int, help="exact number of control host restarts from core memory")
    ap.add_argument("--history-cell", action="append", default=[], help="X,Y the history map must record")
    ap.add_argument("--event", action="append", default=[],
                    help="WHEN:WHAT as given to the robot (e.g. enter=4,9:block:8,9) that must have fired")
    ap.add_argument("--flood", action="store_true",
                    help="a hostile node flooded the bus (tools/demo --flood): both hosts counted and "
                    "dropped its frames by kind")
    ap.add_argument("--auth", action="store_true",
                    help="the link was authenticated (tools/demo --auth): both hosts said so, the "
                         "planner verified MACs, and the candump log carries Auth frames")
    ap.add_argument("--forged-auth", action="store_true",
                    help="a node forged an Auth frame after every genuine one (tools/demo "
                         "--forge-auth): it answered at least half the genuine Auth frames, and the "
                         "hosts counted every forgery")
    ap.add_argument("--true-blocks", help="X,Y;X,Y... the cells blocked in the real world: every "
                    "history finding must be one of them ('' for none)")
    ap.add_argument("--operator", action="append", default=[],
                    help="CMD given through the console (tools/demo --at WHEN:operator:CMD) that the "
                    "planner must have accepted")
    ap.add_argument("--cancel-after-operator", metavar="CMD",
                    help="a Cancel goes out on the wire after CMD was sent, and none before it")
    ap.add_argument("--no-assign-while-paused", action="store_true",
                    help="between each accepted pause and the next resume no action-assign is on the wire")
    ap.add_argument("--never-enters", action="append", default=[], metavar="X,Y",
                    help="the robot's true pose never enters this cell")
    ap.add_argument("--replan-note", action="append", default=[],
                    help="a text some re-plan's note in the trace contains")
    ap.add_argument("--goals-reached", type=int,
                    help="an interactive run: the number of goals reached (goal events in the trace)")
    ap.add_argument("--answered", action="append", default=[], metavar="N:CHOICE",
                    help="the planner asked question N (--ask-operator), waited, and used the operator's CHOICE")
    ap.add_argument("--controllers", action="store_true",
                    help="the run was on the CAN controllers (tools/demo --bus controllers): the report "
                    "shows both controllers' state and the planner's transport counters")
    ap.add_argument("--cable-pulled", action="store_true",
                    help="with --controllers: the planner's controller went down mid-run and its socket "
                    "said so (failed sends or receives counted)")
    ap.add_argument("--no-retransmissions", action="store_true",
                    help="a fault-free run: neither host retransmitted a frame (adaptive RTO, delayed "
                    "acks: link/PROTOCOL.md §12.4) and the decoded log shows no (repeat). For a run "
                    "on an idle machine only (a host stalled longer than its RTO retransmits): not "
                    "used by the CI scenarios, which must not depend on machine speed")
    ap.add_argument("--retransmissions-harmless", action="store_true",
                    help="a fault-free run on a loaded machine: every retransmission in the decoded log "
                    "reached its receiver and was dropped there as a duplicate (the planner's "
                    "duplicates_dropped equals the control host's repeats, the control host's dup= the "
                    "planner's), so nothing was delivered twice; prints the count and the receivers' "
                    "Ack latencies (hosts that do not read their sockets for longer than the peer's RTO "
                    "make it retransmit; link/PROTOCOL.md §12.4)")
    ap.add_argument("--fd", action="store_true",
                    help="the run was on CAN FD (tools/demo --fd, link/PROTOCOL.md §15): every frame in "
                    "candump.log is a CAN FD frame (ID##F...) and candecode decoded every one")
    a = ap.parse_args()
    out = a.out
    gx, gy, gd = parse_state(a.goal)

    report = json.load(open(f"{out}/report.json"))
    expect(report["outcome"] == "goal", f"planner outcome is {report['outcome']!r}, not 'goal'")
    expect(report["present"] == f"S({gx},{gy},{gd})", f"planner's present state {report['present']} is not the goal")

    if a.fd:
        lines = [l.split() for l in open(f"{out}/candump.log") if l.strip()]
        frames = [l[2] for l in lines if len(l) >= 3]
        classic = [f for f in frames if "##" not in f]
        expect(frames != [], "candump.log holds no frames")
        expect(not classic, f"{len(classic)} classic CAN frames on a CAN FD run: {classic[:3]}")
        decoded = [l for l in open(f"{out}/candump.decoded.txt") if l.strip() and l.startswith("(")]
        expect(len(decoded) >= len(frames), f"candecode decoded {len(decoded)} lines of {len(frames)} frames")

    if a.no_retransmissions:
        n = report["link"]["frames_retransmitted"]
        expect(n == 0, f"the planner retransmitted {n} frames in a fault-free run")
        ctrl = re.findall(r"link \d+ frames sent, (\d+) retransmitted", open(f"{out}/control.log").read())
        expect(ctrl != [], "control.log has no link counters line")
        expect(all(int(c) == 0 for c in ctrl), f"the control host retransmitted {ctrl} frames in a fault-free run")
        repeats = [l for l in open(f"{out}/candump.decoded.txt") if "(repeat)" in l]
        expect(not repeats, f"{len(repeats)} repeated frames in the decoded log: {repeats[:3]}")

    if a.retransmissions_harmless:
        reps = retransmissions_and_ack_latency(open(f"{out}/candump.decoded.txt").read().splitlines())
        # A repeat sent after the planner's last frame went to nobody (the planner had left
        # the bus: it waits for the control host's last request, at most 5 s).
        gone = [r for r in reps if r["after_planner_left"]]
        up = [r for r in reps if r["dir"] == "up" and not r["after_planner_left"]]
        down = [r for r in reps if r["dir"] == "down"]
        planner_dups = report["link"]["duplicates_dropped"]
        expect(planner_dups == len(up), f"the control host's {len(up)} repeats reached the planner, which dropped "
                                        f"{planner_dups} duplicates (a fault-free run: they must be equal)")
        ctrl_dups = re.findall(r"link counters: .* dup=(\d+) ", open(f"{out}/control.log").read())
        expect(ctrl_dups != [], "control.log has no link counters line")
        expect(all(int(c) == len(down) for c in ctrl_dups),
               f"the planner's {len(down)} repeats against the control host's dropped duplicates {ctrl_dups}")
        late = sorted(r["latency_ms"] for r in reps if r["latency_ms"] is not None)
        print(f"check_run: {len(up)} control-host and {len(down)} planner retransmissions, each dropped as a "
              f"duplicate; {sum(r['after_ack'] for r in reps)} went out after their Ack was on the cable (the sender "
              f"had stalled); the receivers' Acks of those frames came {', '.join(f'{x:.0f}' for x in late) or '-'} "
              f"ms after the frame; {len(gone)} control-host repeats after the planner had left the bus")

    trace = json.load(open(f"{out}/trace.json"))
    # The planner's ids, as the control host and the robot know them on the link.
    wire = {int(k): v for k, v in report.get("wire_ids", {}).items()}
    execs = [e for e in trace if e["type"] == "exec"]
    for e in execs:
        expect(e["id"] in wire, f"planner action {e['id']} has no link id in report.json")
        e["id"] = wire.get(e["id"], e["id"])
    reported = [e["id"] for e in execs]
    expect(len(reported) == len(set(reported)), f"the planner took in a report twice: {reported}")
    fails = [e for e in execs if e["result"] == "fail"]
    if a.failures is not None:
        expect(len(fails) == a.failures, f"{len(fails)} failed actions, expected {a.failures}: {fails}")
    expect(len(fails) >= a.min_failures, f"{len(fails)} failed actions, expected at least {a.min_failures}")
    replans = [e for e in trace if e["type"] == "replan"]
    if a.replans is not None:
        expect(len(replans) == a.replans, f"{len(replans)} re-plans, expected {a.replans}")
    history_cells = {tuple(e["finding"]["cell"]) for e in trace if e["type"] == "history"}
    for c in a.history_cell:
        x, y = map(int, c.split(","))
        expect((x, y) in history_cells, f"history map does not record ({x},{y}): {sorted(history_cells)}")

    # The simulator's truth: each reported action started and ended once, in order.
    ticks, events = read_truth(f"{out}/truth.log")
    started, ended, running = [], [], None
    for ev in events:
        if ev["kind"] == "start":
            expect(running is None, f"truth.log:{ev['line']}: action {ev['id']} started while {running} ran")
            running = ev["id"]
            started.append(ev["id"])
        else:
            expect(running == ev["id"], f"truth.log:{ev['line']}: action {ev['id']} ended but {running} was running")
            running = None
            ended.append(ev)
    expect(running is None, f"action {running} never ended on the robot")
    expect(len(started) == len(set(started)), f"an action executed twice on the robot: {started}")
    expect(sorted(started) == sorted(reported),
           f"robot executed {sorted(started)} but the planner took in reports for {sorted(reported)}")
    expect(started == sorted(started), f"robot executed actions out of order: {started}")
    truth_ok = {ev["id"]: ev["ok"] for ev in ended}
    for e in execs:
        if e["id"] in truth_ok:
            expect(truth_ok[e["id"]] == (e["result"] == "ok"),
                   f"action {e['id']}: robot says {'ok' if truth_ok[e['id']] else 'failed'}, planner got {e['result']}")

    # The robot really stands on the goal, facing its direction.
    expect(bool(ticks), "truth log has no poses")
    if ticks:
        _, x, y, th = ticks[-1]
        dist = math.hypot(x - gx * CELL_PITCH_M, y + gy * CELL_PITCH_M)
        expect(dist < 0.2, f"the robot stands {dist:.2f} m from the goal cell ({x:.2f}, {y:.2f})")
        expect(angle_diff(th, HEADING[gd]) < 0.4, f"the robot faces {math.degrees(th):.0f} deg, not {gd}")

    # Protocol view: the decoded candump log of the planner's end.
    decoded = open(f"{out}/candump.decoded.txt").read().splitlines()
    def first(pattern, after=-1):
        for i, line in enumerate(decoded):
            if i > after and re.search(pattern, line):
                return i
        return None
    fail_lines = {m.group(1) for line in decoded
                  for m in [re.search(r"exec-report .* aid=(\d+) fail ", line)] if m}
    if a.failures is not None:
        expect(len(fail_lines) == a.failures, f"candump shows failed reports for aids {sorted(fail_lines)}")
    if a.failure_then_replan:
        i = first(r"exec-report .* fail ")
        j = first(r" cancel tag=", i if i is not None else -1)
        expect(i is not None, "no failed exec-report in the candump log")
        expect(j is not None, "no cancel after the failed exec-report in the candump log")
        if i is not None and j is not None:
            failed_aid = int(re.search(r"aid=(\d+)", decoded[i]).group(1))
            k = None
            for n, line in enumerate(decoded[j:], j):
                m = re.search(r"action-assign .* aid=(\d+)", line)
                if m and int(m.group(1)) > failed_aid:
                    k = n
                    break
            expect(k is not None, "no new action-assign after the cancel in the candump log")
    if a.planner_restarts is not None:
        control = open(f"{out}/control.log").read()
        n = control.count("planner restarted")
        expect(n == a.planner_restarts, f"control host saw {n} planner restarts, expected {a.planner_restarts}")

    if a.control_restarts is not None:
        control = open(f"{out}/control.log").read()
        n = control.count("resumed from core memory")
        expect(n == a.control_restarts, f"control host resumed {n} times from core memory, expected {a.control_restarts}")

    # Nothing the control host confirmed as cancelled ran on the robot.
    for line in decoded:
        m = re.search(r"cancel-confirm .* first=(\d+) count=(\d+) cancelled=(\d+)", line)
        if m and m.group(2) == m.group(3):
            first_id, count = int(m.group(1)), int(m.group(2))
            ran = [i for i in started if first_id <= i < first_id + count]
            expect(not ran, f"actions {ran} ran on the robot after their cancellation was confirmed")

    # The history map holds only true findings: every cell it records is blocked in the
    # real world (a finding made from a misjudged position would outlive the run).
    if a.true_blocks is not None:
        truth_blocked = {tuple(map(int, c.split(","))) for c in a.true_blocks.split(";") if c}
        false_findings = sorted(c for c in history_cells if c not in truth_blocked)
        expect(not false_findings, f"history map records free cells as blocked: {false_findings}")

    # Events keyed to the simulation (tools/demo --at WHEN:EVENT): each must have fired,
    # and a world edit must have been accepted by the world.
    try:
        robot_events = open(f"{out}/robot-events.log").read().splitlines()
    except FileNotFoundError:
        robot_events = []
    for line in robot_events:
        expect(not line.startswith("unfired"), f"robot-events.log: {line} (its moment never came)")
        expect(": error" not in line, f"robot-events.log: {line}")
    for e in a.event:
        expect(any(line.startswith("fired ") and f" {e}:" in line for line in robot_events),
               f"event {e} did not fire: {robot_events}")

    if a.flood:
        check_flood(out, report)
    if a.auth:
        forged = 0
        if a.forged_auth:  # the forger's twins are Auth frames too, and never check out
            try:
                forged = json.load(open(f"{out}/forge.json")).get("forged", 0)
            except (FileNotFoundError, json.JSONDecodeError):
                pass  # check_forged_auth names the missing file
        check_auth(out, report, decoded, forged)
    if a.forged_auth:
        check_forged_auth(out, report, decoded)
    if a.controllers:
        check_controllers(out, report, a.cable_pulled)

    check_operator(a, out, decoded, ticks, trace)
    if a.goals_reached is not None:
        n = sum(1 for e in trace if e["type"] == "goal")
        expect(n == a.goals_reached, f"{n} goals reached in the trace, expected {a.goals_reached}")
    for spec in a.answered:
        check_answered(spec, out, decoded, trace)

    for p in problems:
        print(f"check_run: {out}: {p}")
    if not problems:
        print(f"check_run: {out}: ok ({len(started)} actions, {len(fails)} failed, {len(replans)} re-plans)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
