#!/usr/bin/env bash
# scenario.sh OUT_DIR -- DEMO_ARGS... -- CHECK_ARGS...
# One end-to-end `can` test: runs tools/demo natively (this test runs where SocketCAN
# exists: inside tools/canvm here) into OUT_DIR, then checks the run with check_run.py
# (check_learn.py when the demo ran with --learn, check_fleet.py with --robot/--robots).
# Fails loudly when there is no CAN: tools/canbus cannot bring the channel up.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
top="$(cd "$here/../.." && pwd)"
out="$1"; shift
[ "${1:-}" = "--" ] && shift
demo=(); while [ $# -gt 0 ] && [ "$1" != "--" ]; do demo+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
rm -rf "$out"; mkdir -p "$out"
"$top/tools/demo" --lane native --no-build --no-render --out "$out" "${demo[@]}"
rc=$?
if [ "$rc" != 0 ]; then
  echo "scenario: tools/demo exited $rc; last lines of its logs:"
  for f in plan.log control.log robot.log arm.log events.log report.txt; do
    [ -f "$out/$f" ] && { echo "--- $f"; tail -n 15 "$out/$f"; }
  done
  exit 1
fi
# RIG_CHECK_MCAP=1: run.mcap read by @mcap/core (record/tests/check_mcap.mjs) against this
# run's candump.log, with the channels this kind of run has (record/run_recording.hpp).
if [ "${RIG_CHECK_MCAP:-0}" = 1 ]; then
  if [ -s "$out/fleet-tasks.txt" ]; then
    topics="/map,/tf,/can/frames"
    while IFS=: read -r name _; do topics+=",/$name/truth/pose,/$name/camera/image"; done < "$out/fleet-tasks.txt"
    [ -s "$out/operator.log" ] && topics+=",/log"
  else
    topics="/map,/routes,/deq,/belief/pose,/truth/pose,/tf,/camera/image,/log,/can/frames"
    grep -q '"type":"estimate"' "$out/trace.json" && topics+=",/estimate/poses"
  fi
  node "$top/record/tests/check_mcap.mjs" --mcap "$out/run.mcap" --candump "$out/candump.log" \
    --topics "$topics" --min-chunks 2 || { echo "scenario: run.mcap does not hold the run"; exit 1; }
fi
checker=check_run.py
for a in "${demo[@]}"; do
  [ "$a" = --learn ] && checker=check_learn.py
  { [ "$a" = --robot ] || [ "$a" = --robots ]; } && checker=check_fleet.py
done
exec /usr/bin/python3 "$here/$checker" --out "$out" "$@"
