# shellcheck shell=bash
# tools/demo's fleet run (--robots N or --robot NAME:FROM:TO, issue 13), sourced by tools/demo
# once the vxcan pair and candump are up: one robot process holding every body in one world
# (firmware_sim/fleet.hpp) and one control host per robot (node k for the k-th robot) in
# rig-ctrl, one planning host (planning_host fleet-serve) in rig-plan, all on the one pair.
# Uses tools/demo's variables (map, seed, blocks, out, build, plan_if, ctrl_if, pids,
# dump_pid, timeout_s, render, fleet_robots, fleet_draw).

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

run_fleet() {
  local tasks=() names=() froms=() tos=() t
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
  rm -f "$out"/truth.*.log "$out"/control.*.log "$out"/report.json "$out"/plan.log
  echo "demo: $n robots on $(basename "$map"): $(printf '%s ' "${tasks[@]}")(blocked: ${blocks[*]:-none})"
  ip netns exec rig-ctrl "$build/firmware_sim/robot" --map "$map" "${robot_args[@]}" "${block_args[@]}" \
    --seed "$seed" --time-scale 0 --truth-log "$out/truth.log" 2> "$out/robot.log" &
  local robot_pid=$!; pids+=("$robot_pid")
  until grep -q "robots in one world" "$out/robot.log" 2>/dev/null; do
    kill -0 "$robot_pid" 2>/dev/null || { echo "demo: the robot exited at start:" >&2; cat "$out/robot.log" >&2; return 1; }
    sleep 0.1
  done
  local ctrl_pids=()
  for ((i = 0; i < n; i++)); do
    ip netns exec rig-ctrl "$build/control_host/control_host" serve --iface "$ctrl_if" --robot "${names[i]}" \
      --node "$((i + 1))" --map "$map" --start "${froms[i]}" 2> "$out/control.${names[i]}.log" &
    ctrl_pids+=($!); pids+=($!)
  done
  local status=0
  ip netns exec rig-plan timeout "$timeout_s" "$build/planning_host/planning_host" fleet-serve --iface "$plan_if" \
    --map "$map" "${plan_args[@]}" --history "$out/history.map" --report "$out/report.json" 2> "$out/plan.log" ||
    status=$?
  for p in "${ctrl_pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${ctrl_pids[@]}"; do wait "$p" 2>/dev/null || true; done
  kill "$robot_pid" 2>/dev/null || true; wait "$robot_pid" 2>/dev/null || true
  kill "$dump_pid" 2>/dev/null || true; wait "$dump_pid" 2>/dev/null || true
  "$build/tools/candecode" "$out/candump.log" > "$out/candump.decoded.txt" 2>/dev/null || true
  local truths=()
  for ((i = 0; i < n; i++)); do truths+=(--robot-truth "$out/truth.${names[i]}.log"); done
  local block_draw=(); for b in "${blocks[@]}"; do block_draw+=(--block "$b"); done
  # shellcheck disable=SC2154  # render: tools/demo's (--no-render)
  [ "$render" = 1 ] && { "$build/tools/render_run" --map "$map" "${truths[@]}" "${block_draw[@]}" --out "$out/run.png" \
    --title "$n robots, one bus: $(basename "$map")" > /dev/null || echo "demo: render_run failed" >&2; }
  {
    echo "fleet run: $n robots on $(basename "$map"), planning host exit status $status"
    for ((i = 0; i < n; i++)); do
      echo "robot ${names[i]} (node $((i + 1))): ${froms[i]} -> ${tos[i]}: $(grep "^\[fleet\] robot ${names[i]}: \(goal reached\|not at its goal\)" "$out/plan.log" | tail -n 1 | sed 's/^\[fleet\] robot [^:]*: //')"
    done
    "$build/firmware_sim/fleet_truth" "$out"/truth.*.log 2>&1 || true
  } | tee "$out/report.txt"
  echo "demo: outputs in $out (run.png, report.txt, report.json, plan.log, control.NAME.log, truth.NAME.log, candump.log)"
  return "$status"
}
