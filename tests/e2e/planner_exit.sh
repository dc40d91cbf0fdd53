#!/usr/bin/env bash
# planner_exit.sh OUT_DIR: a run ends when its planner ends (issue 30, point 4). Three runs
# of tools/demo, each keyed to a process event, none to a sleep:
#   1. fleet-serve refuses its tasks at once (two robots, one goal cell): exit 1;
#   2. serve refuses its goal at once (off the routes): exit 1;
#   3. fleet-serve SIGKILLed mid-run, once plan.log shows its first fleet plan: exit 137.
# Each time: the demo's exit status is the planner's, its last line is
# "demo: planning host exit status N: <the planner's last line>", the rest stopped within
# 5 s of the planner (out/stop.txt), and no process the demo started is alive when it ends.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
top="$(cd "$here/../.." && pwd)"
base="$1"
fail=0
bad() { echo "planner_exit: $*"; fail=1; }

# check NAME STATUS EXPECTED: the demo's status, last line, stop record and survivors.
check() {
  local name=$1 rc=$2 want=$3 out="$base/$1" last plan_last p secs
  [ "$rc" = "$want" ] || bad "$name: the demo exited $rc, the planner's status is $want"
  last="$(tail -n 1 "$out/stdout.txt")"
  plan_last="$(grep -v '^[[:space:]]*$' "$out/plan.log" | tail -n 1)"
  [ "$last" = "demo: planning host exit status $want: $plan_last" ] ||
    bad "$name: last line '$last', not the planner's status and its last line '$plan_last'"
  secs="$(sed -n 's/.*stopped in \([0-9.]*\) s.*/\1/p' "$out/stop.txt" 2>/dev/null)"
  [ -n "$secs" ] || { bad "$name: no stop record"; secs=999; }
  awk "BEGIN { exit !($secs <= 5) }" || bad "$name: the rest took $secs s to stop ($(cat "$out/stop.txt"))"
  [ -f "$out/pids.txt" ] || bad "$name: no list of the demo's processes"
  [ -f "$out/pids.txt" ] && while read -r p; do
    [ -n "$p" ] && kill -0 "$p" 2>/dev/null && bad "$name: process $p ($(tr '\0' ' ' < "/proc/$p/cmdline")) outlived the demo"
  done < "$out/pids.txt"
  echo "planner_exit: $name: exit $rc, $(cat "$out/stop.txt"); last line: $last"
}

demo() {  # demo NAME ARGS...: runs tools/demo into BASE/NAME, its stdout into stdout.txt
  local name=$1; shift
  rm -rf "${base:?}/$name"; mkdir -p "$base/$name"
  "$top/tools/demo" --lane native --no-build --no-render --console none --out "$base/$name" "$@" > "$base/$name/stdout.txt" 2>&1
}

demo fleet_refused --robot a:3,3,E:15,15 --robot b:15,3,W:15,15; check fleet_refused $? 1
demo serve_refused --from 3,3,S --to 4,4,E; check serve_refused $? 1

# 3: the demo in the background; the kill when plan.log names the first fleet plan.
out="$base/fleet_killed"; rm -rf "$out"; mkdir -p "$out"
"$top/tools/demo" --lane native --no-build --no-render --console none --out "$out" \
  --robot a:3,3,E:15,15 --robot b:15,3,W:3,15 > "$out/stdout.txt" 2>&1 &
demo_pid=$!
# (polled: this shell's one wait on a log line; the line, not the period, decides)
until grep -q '^\[fleet\] plan 1:' "$out/plan.log" 2>/dev/null; do
  kill -0 "$demo_pid" 2>/dev/null || break
  sleep 0.1
done
tpid="$(cat "$out/plan.pid")"  # timeout's; fleet-serve is its child
pkill -KILL -P "$tpid"
wait "$demo_pid"; check fleet_killed $? 137
exit $fail
