#!/usr/bin/python3
"""Checks one learning run on the rig (the output folder of tools/demo --learn).

Oracles independent of the hosts' claims:
  - the arm's own log (arm-performed.log, written by the arm process before each answer):
    primitives 1..N, each performed exactly once, in order — the arm never acted twice,
    whatever was lost, duplicated or killed;
  - the planner's journal holds the same N primitives, the same actions in the same order
    (what the learner was told is what the arm did);
  - the trace over the link equals the committed golden trace of the in-process run
    (planning_host/learn/tests/fig4_trace.golden) byte for byte, and the learned rules equal
    an in-process run's, made here by the same binary without the link;
  - the kills happened where asked and each host resumed from its journal: the control host
    killed after the arm acted and before it could note it (recovered from the arm), the
    planner killed likewise (it replays its journal up to the kill).
Exit status 0 when everything holds; otherwise each broken expectation is printed.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

problems = []


def expect(cond, what):
    if not cond:
        problems.append(what)
    return cond


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="the demo's output folder")
    ap.add_argument("--kill-control-at", type=int, help="the primitive the control host was killed at")
    ap.add_argument("--kill-planner-at", type=int, help="the primitive the planning host was killed at")
    args = ap.parse_args()
    top = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    build = os.environ.get("RIG_BUILD_DIR", os.path.join(top, "build"))
    domains = os.path.join(top, "planning_host", "learn", "domains")
    out = args.out

    # The arm: 1..N, each once, in order.
    performed = [line.split(" ", 2) for line in read(os.path.join(out, "arm-performed.log")).splitlines()]
    numbers = [int(p[0]) for p in performed]
    expect(numbers == list(range(1, len(numbers) + 1)),
           f"the arm performed {numbers[:80]}, not 1..{len(numbers)} each once in order")
    expect(len(numbers) > 30, f"only {len(numbers)} primitives performed")
    # The planner's journal: the same primitives, actions and outcomes.
    journal = [line.split("\t", 1)[0].split(" ", 2) for line in read(os.path.join(out, "learn.journal")).splitlines()]
    expect(journal == performed,
           f"the planner's journal ({len(journal)} primitives) differs from what the arm did ({len(performed)})")

    # The trace and the learned rules against the in-process run.
    trace = "".join(line + "\n" for line in read(os.path.join(out, "learn-trace.txt")).splitlines()
                    if not line.startswith("link:"))
    golden = read(os.path.join(top, "planning_host", "learn", "tests", "fig4_trace.golden"))
    expect(trace == golden, "the trace over the link differs from fig4_trace.golden")
    with tempfile.TemporaryDirectory() as tmp:
        rules = os.path.join(tmp, "inproc.rules")
        run = subprocess.run([os.path.join(build, "planning_host", "planning_host"), "learn",
                              "--domain", os.path.join(domains, "paper-blocks.pddl"),
                              "--problem", os.path.join(domains, "fig4.pddl"),
                              "--goal", "puton(B D)", "--save-rules", rules],
                             capture_output=True, text=True)
        expect(run.returncode == 0, f"the in-process run exited {run.returncode}: {run.stderr}")
        expect(run.stdout == golden, "the in-process run's trace differs from the golden trace")
        expect(read(os.path.join(out, "learned.rules")) == read(rules),
               "the rules learned over the link differ from the in-process run's")
    expect("liftup(?M) requires forall ?X ~(ON ?X ?M)" in read(os.path.join(out, "learned.rules")),
           "learned.rules lacks the general liftup rule")

    # The kills, and how each host came back.
    control = read(os.path.join(out, "control.log"))
    plan = read(os.path.join(out, "plan.log"))
    final_trace = read(os.path.join(out, "learn-trace.txt"))
    stopped = re.findall(r"learn-world stopped: last primitive (\d+); (\d+) performed, (\d+) answered from memory, "
                         r"(\d+) recovered from the arm, .* link sent=\d+ retx=(\d+) .* dup=(\d+)", control)
    if args.kill_control_at:
        expect(f"control host killed (SIGKILL) at primitive {args.kill_control_at}" in control,
               f"the control host was not killed at primitive {args.kill_control_at}")
        expect(f"resumed from the journal after primitive {args.kill_control_at - 1}" in control,
               "the restarted control host did not resume from its journal one before the kill")
        expect(bool(stopped) and int(stopped[-1][3]) == 1,
               f"the restarted control host should have recovered exactly one primitive from the arm: {stopped}")
    if args.kill_planner_at:
        expect(f"planning host killed (SIGKILL) at primitive {args.kill_planner_at}" in plan,
               f"the planning host was not killed at primitive {args.kill_planner_at}")
        m = re.search(r"link: (\d+) primitives numbered, (\d+) replayed from the journal, \d+ sent again, "
                      r"(\d+) answered from the control host's memory", final_trace)
        # Replayed: exactly the primitives answered before the kill (the arm held primitive N's
        # answer until the planner was dead). Whether primitive N itself is then answered from
        # the control host's memory or as the held answer completes depends on whether the new
        # planner asks before the arm is released: a race both ways of which are exactly once
        # (the arm's log above), so neither is required here; link_executor_test covers both
        # deterministically.
        expect(m is not None and int(m.group(2)) == args.kill_planner_at - 1,
               "the restarted planner should replay the journal up to the kill: "
               f"{m.group(0) if m else 'no link line'}")
    if stopped:
        expect(int(stopped[-1][0]) == len(numbers), f"the control host's last primitive {stopped[-1][0]} != {len(numbers)}")
    # The faults reached the link (netem on both directions).
    expect(bool(stopped) and int(stopped[-1][4]) + int(stopped[-1][5]) > 0,
           "no retransmission or duplicate at the control host: did the faults apply?")
    decoded = read(os.path.join(out, "candump.decoded.txt"))
    expect("learn-assign" in decoded and "learn-report" in decoded,
           "the decoded candump shows no learn-assign / learn-report")

    for p in problems:
        print("check_learn: " + p)
    if not problems:
        print(f"check_learn: ok: {len(numbers)} primitives, each performed once by the arm; trace equals the golden "
              "trace; learned rules equal the in-process run's")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
