# shellcheck shell=bash
# tools/demo's fleet run (--robots N or --robot NAME:FROM:TO, issue 13), sourced by tools/demo
# once the vxcan pair and candump are up: one robot process holding every body in one world
# (firmware_sim/fleet.hpp) and one control host per robot (node k for the k-th robot) in
# rig-ctrl, one planning host (planning_host fleet-serve) in rig-plan, all on the one pair.
# Uses tools/demo's variables (map, seed, blocks, out, build, plan_if, ctrl_if, pids,
# dump_pid, timeout_s, render, fleet_robots, fleet_draw, fleet_events, fleet_leave_after,
# console, truth_args, truth_dir, auth_args, auth_key, top) and its start_console_relay and nap.
# Authenticated (--auth, --auth-key-file): every host gets the one key; each control host
# keeps its epoch counter in KEY.node<N>.epoch, the planning host one in KEY.planner.epoch.

# The robots as NAME:X,Y,D:X,Y[,D], one a line: given, or drawn (seeded) by the fleet planner
# (the tasks only: whether the fleet can be planned, fleet-serve says).
fleet_tasks() {
  if [ "${#fleet_robots[@]}" -gt 0 ]; then
    printf '%s\n' "${fleet_robots[@]}"
    return
  fi
  "$build/planning_host/planning_host" fleet --map "$map" --robots "$fleet_draw" --seed "$seed" --planner alone |
    sed -n 's/^robot \([^ ]*\)  S(\([0-9]*,[0-9]*,[NESW]\)) -> S\{0,1\}(\([0-9,NESW]*\)):.*/\1:\2:\3/p'
}

# Control host i (node i+1) with its core memory in out/control.NAME.core (a restart resumes from it).
start_fleet_control() {
  ip netns exec rig-ctrl "$build/control_host/control_host" serve --iface "$ctrl_if" --robot "${names[$1]}" \
    --node "$(($1 + 1))" --map "$map" --start "${froms[$1]}" --core "$out/control.${names[$1]}.core" \
    "${auth_args[@]}" 2>> "$out/control.${names[$1]}.log" &
  ctrl_pids[$1]=$!; pids+=($!)
}

# --at [R/]WHEN:KIND:NAME (KIND kill-control, leave-control or join-control) and
# [R/]WHEN:wait:TAG:NAME as the robot's holds on robot R's schedule (R defaults to NAME; robot
# --robot-event R:WHEN:hold:HOLD): the k-th kill, leave or join is the hold KIND-k, a wait the
# hold wait-TAG; into hold_args, and hold_target[HOLD] is NAME. Refuses a robot not in the
# fleet (the array named by $1).
fleet_hold_args() {
  local -n fleet_names=$1
  hold_args=()
  declare -gA hold_target=()
  local k e who what when watcher r hold
  for k in "${!fleet_events[@]}"; do
    e="${fleet_events[k]}"; who="${e##*:}"; when="${e%%:*}"; what="${e#*:}"; what="${what%:*}"
    watcher="$who"
    [[ "$when" == */* ]] && { watcher="${when%%/*}"; when="${when#*/}"; }
    for r in "$who" "$watcher"; do
      [[ " ${fleet_names[*]} " == *" $r "* ]] ||
        { echo "demo: --at $e: no robot $r in the fleet (${fleet_names[*]})" >&2; return 1; }
    done
    if [[ "$what" == wait:* ]]; then hold="wait-${what#wait:}"; else hold="$what-$k"; fi
    hold_args+=(--robot-event "$watcher:$when:hold:$hold")
    hold_target["$hold"]="$who"
  done
}

# The robot's holds not yet acted on (robot-events.log "hold HOLD t=T robot=R"), each on the
# control host of its event's robot, hold_target[HOLD]: for wait-TAG wait until OUT/release-TAG
# exists (another program, e.g. the fleet browser test, acts on the console meanwhile), for
# the others fleet_act; then release the hold. The clock of every body stands still
# meanwhile, so the event lands at its position whatever the machine's speed.
fire_fleet_holds() {
  [ -e "$out/robot-events.log" ] || return 0
  local lines=() line hold who i
  mapfile -t lines < "$out/robot-events.log"
  for line in "${lines[@]}"; do
    [[ "$line" == "hold "* ]] || continue
    hold="${line#hold }"; hold="${hold%% *}"; who="${hold_target[$hold]}"
    [[ " ${fired_holds[*]} " == *" $hold "* ]] && continue
    fired_holds+=("$hold")
    for ((i = 0; i < ${#names[@]}; i++)); do [ "${names[i]}" = "$who" ] && break; done
    local t="${line#* t=}"
    if [[ "$hold" == wait-* ]]; then
      echo "demo: event wait ${hold#wait-} (robot $who held at sim ${t%% *} s): waiting for $out/release-${hold#wait-}" |
        tee -a "$out/events.log"
      until [ -e "$out/release-${hold#wait-}" ]; do
        kill -0 "$plan_pid" 2>/dev/null || break
        nap
      done
    else
      echo "demo: event ${hold%-*} $who (robot held at sim ${t%% *} s)" | tee -a "$out/events.log"
      fleet_act "${hold%-*}" "$i"
    fi
    "$top/tools/world" release "$hold" >> "$out/events.log" 2>&1 || echo "demo: could not release the robot's hold $hold" >&2
  done
}

# fleet_act KIND I: robot I's control host is SIGKILLed and started again (kill-control),
# SIGKILLed for good (leave-control), or started again (join-control). The demo does not wait
# for the planning host to take a robot to have left or to have it back: while the clock is
# held every control host waits for its next tick and sends no heartbeat, so after
# --leave-after seconds of a hold the planner would take them all to have left.
fleet_act() {
  local who="${names[$2]}"
  if [ "$1" != join-control ]; then
    kill -KILL "${ctrl_pids[$2]}" 2>/dev/null || true; wait "${ctrl_pids[$2]}" 2>/dev/null || true
  fi
  case "$1" in
    kill-control)
      echo "[demo] control host $who killed (SIGKILL); restarting" >> "$out/control.$who.log"
      start_fleet_control "$2" ;;
    leave-control)
      echo "[demo] control host $who killed (SIGKILL) for good" >> "$out/control.$who.log" ;;
    join-control)
      echo "[demo] control host $who started again: it joins the fleet" >> "$out/control.$who.log"
      start_fleet_control "$2" ;;
  esac
}

run_fleet() {
  local tasks=() t
  names=() froms=() tos=() fired_holds=()  # (global: start_fleet_control and fire_fleet_holds read them)
  local listed; listed="$(fleet_tasks)"  # (no process substitution: the VM has no /dev/fd)
  [ -n "$listed" ] && mapfile -t tasks <<< "$listed"
  [ "${#tasks[@]}" -gt 0 ] || { echo "demo: no robots (the map has too few decision points?)" >&2; return 1; }
  for t in "${tasks[@]}"; do
    names+=("${t%%:*}"); local rest="${t#*:}"; froms+=("${rest%%:*}"); tos+=("${rest#*:}")
  done
  local n=${#names[@]} robot_args=() plan_args=() i
  for ((i = 0; i < n; i++)); do
    robot_args+=(--robot "${names[i]}:${froms[i]}")
    plan_args+=(--robot "${names[i]}:${froms[i]}:${tos[i]}")
  done
  local block_args=() b
  for b in "${blocks[@]}"; do block_args+=(--block "$b"); done
  fleet_hold_args names || return 1
  block_args+=("${hold_args[@]}")
  rm -f "$out"/truth.*.log "$out"/control.*.log "$out"/control.*.core "$out"/report.json "$out"/plan.log \
    "$out"/robot-events.log "$out"/events.log "$out"/release-* "$out"/console-relay.log
  printf '%s\n' "${tasks[@]}" > "$out/fleet-tasks.txt"  # the tasks as given or drawn, for checkers
  echo "demo: $n robots on $(basename "$map"): $(printf '%s ' "${tasks[@]}")(blocked: ${blocks[*]:-none})"
  ip netns exec rig-ctrl "$build/firmware_sim/robot" --map "$map" "${robot_args[@]}" "${block_args[@]}" \
    --seed "$seed" --time-scale 0 --truth-log "$out/truth.log" "${truth_args[@]}" --event-log "$out/robot-events.log" \
    2> "$out/robot.log" &
  local robot_pid=$!; pids+=("$robot_pid")
  until grep -q "robots in one world" "$out/robot.log" 2>/dev/null; do
    kill -0 "$robot_pid" 2>/dev/null || { echo "demo: the robot exited at start:" >&2; cat "$out/robot.log" >&2; return 1; }
    sleep 0.1
  done
  ctrl_pids=()
  for ((i = 0; i < n; i++)); do start_fleet_control "$i"; done
  local status=0 console_args=()
  # shellcheck disable=SC2154  # console: tools/demo's (--console)
  if [ "$console" != none ]; then
    # Each robot's truth, as the robot process offers it (--pose-file FILE: FILE.NAME a robot).
    # shellcheck disable=SC2154  # console_token: tools/demo's (the run's console token)
    console_args=(--console "$console" --console-token-file "$console_token")
    # shellcheck disable=SC2154  # truth_dir: tools/demo's
    for ((i = 0; i < n; i++)); do console_args+=(--console-truth "${names[i]}:$truth_dir/pose.txt.${names[i]}"); done
  fi
  ip netns exec rig-plan timeout "$timeout_s" "$build/planning_host/planning_host" fleet-serve --iface "$plan_if" \
    --map "$map" "${plan_args[@]}" --history "$out/history.map" --report "$out/report.json" "${console_args[@]}" \
    --leave-after "$fleet_leave_after" "${auth_args[@]}" 2> "$out/plan.log" &
  plan_pid=$!; pids+=("$plan_pid")  # (global: fire_fleet_holds reads it)
  start_console_relay
  # The harness's poll (the robot holds the simulation until the demo acts, so the poll's
  # period changes no outcome); tools/demo's nap starts no process.
  while kill -0 "$plan_pid" 2>/dev/null; do
    fire_fleet_holds
    nap
  done
  wait "$plan_pid" || status=$?
  for p in "${ctrl_pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${ctrl_pids[@]}"; do wait "$p" 2>/dev/null || true; done
  kill "$robot_pid" 2>/dev/null || true; wait "$robot_pid" 2>/dev/null || true
  kill "$dump_pid" 2>/dev/null || true; wait "$dump_pid" 2>/dev/null || true
  "$build/tools/candecode" "${auth_args[@]}" "$out/candump.log" > "$out/candump.decoded.txt" 2>/dev/null || true
  write_mcap  # tools/demo's
  local truths=()
  for ((i = 0; i < n; i++)); do truths+=(--robot-truth "$out/truth.${names[i]}.log"); done
  local block_draw=(); for b in "${blocks[@]}"; do block_draw+=(--block "$b"); done
  # shellcheck disable=SC2154  # render: tools/demo's (--no-render)
  [ "$render" = 1 ] && { "$build/tools/render_run" --map "$map" "${truths[@]}" "${block_draw[@]}" --out "$out/run.png" \
    --title "$n robots, one bus: $(basename "$map")" > /dev/null || echo "demo: render_run failed" >&2; }
  {
    echo "fleet run: $n robots on $(basename "$map"), planning host exit status $status"
    echo "link authentication: $( [ -n "$auth_key" ] && echo "on (key file $auth_key)" || echo off)"
    for ((i = 0; i < n; i++)); do
      echo "robot ${names[i]} (node $((i + 1))): ${froms[i]} -> ${tos[i]}: $(grep "^\[fleet\] robot ${names[i]}: \(goal reached\|not at its goal\|left the fleet\)" "$out/plan.log" | tail -n 1 | sed 's/^\[fleet\] robot [^:]*: //')"
    done
    "$build/firmware_sim/fleet_truth" "$out"/truth.*.log 2>&1 || true
    [ -s "$out/mcap.log" ] && echo "recording: $(tail -n 1 "$out/mcap.log")"
  } | tee "$out/report.txt"
  echo "demo: outputs in $out (run.mcap, run.png, report.txt, report.json, plan.log, control.NAME.log, truth.NAME.log, candump.log)"
  return "$status"
}
