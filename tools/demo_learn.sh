# demo_learn.sh: `tools/demo --learn`, sourced by tools/demo once the cable is up (it uses
# its variables: top, build, out, plan_if, ctrl_if, auth_args, fault, pids, dump_pid,
# learn_events). PAPER.md §3.2 on the rig: the arm (firmware_sim's arm, the true world)
# and control_host learn-world in rig-ctrl, planning_host learn --link in rig-plan.
# Kills are keyed to protocol events: the arm holds its answer to primitive N (--hold-at)
# until the demo has killed and restarted the host, then it is released.

run_learn() {
  local domains="$top/planning_host/learn/domains"
  local dom="$domains/paper-blocks.pddl" prob="$domains/fig4.pddl" goal="puton(B D)"
  # Any other domain (--learn-domain): the PDDL learner, which writes the learned domain.
  local learned="$out/learned.rules" save_args=()
  if [ -n "$learn_domain" ]; then
    dom="$learn_domain"; prob="$learn_problem"; goal="$learn_goal"; learned="$out/learned.pddl"
    save_args=(--save-domain "$learned")
  else
    save_args=(--save-rules "$learned")
  fi
  local goal_args=() goal_text="the problem's goal"
  [ -n "$goal" ] && goal_args=(--goal "$goal") && goal_text="$goal"
  rm -f "$out"/{arm.log,arm-performed.log,learn.journal,control.journal,learn-trace.txt,learn-trace.json} \
        "$out"/{learned.rules,learned.pddl,experiments.png,events.log,plan.log,control.log} "$out"/learn-trace.*.txt \
        "$out"/release-arm-*
  local hold_args=() e n
  for e in "${learn_events[@]}"; do n="${e%%:*}"; hold_args+=(--hold-at "${n#primitive=}"); done
  [ "${#hold_args[@]}" -gt 0 ] && hold_args+=(--hold-dir "$out")
  ip netns exec rig-ctrl "$build/firmware_sim/arm" --domain "$dom" --problem "$prob" \
    --log "$out/arm-performed.log" "${hold_args[@]}" 2> "$out/arm.log" &
  arm_pid=$!; pids+=($arm_pid)
  until grep -q "serving @rig-arm-" "$out/arm.log" 2>/dev/null; do
    kill -0 "$arm_pid" 2>/dev/null || { echo "demo: the arm exited at start:" >&2; cat "$out/arm.log" >&2; return 1; }
    sleep 0.1
  done
  : > "$out/control.log"; : > "$out/plan.log"
  start_learn_control() {
    ip netns exec rig-ctrl "$build/control_host/control_host" learn-world --iface "$ctrl_if" \
      --journal "$out/control.journal" "${auth_args[@]}" 2>> "$out/control.log" &
    ctrl_pid=$!; pids+=($ctrl_pid)
  }
  incarnation=0
  start_learner() {
    incarnation=$((incarnation + 1))
    ip netns exec rig-plan "$build/planning_host/planning_host" learn --domain "$dom" --problem "$prob" \
      "${goal_args[@]}" --link "$plan_if" --journal "$out/learn.journal" --trace-json "$out/learn-trace.json" \
      "${save_args[@]}" > "$out/learn-trace.$incarnation.txt" 2>> "$out/plan.log" &
    plan_pid=$!; pids+=($plan_pid)
  }
  echo "demo: learning on the rig: $goal_text on $(basename "$dom") / $(basename "$prob"), faults: ${fault:-none}"
  local t0 t1; t0=$(date +%s.%N)
  start_learn_control
  start_learner
  local holds_done=0 n_holds what
  set +e
  while kill -0 "$plan_pid" 2>/dev/null; do
    n_holds=$(grep -c '^\[arm\] hold ' "$out/arm.log")
    while [ "$n_holds" -gt "$holds_done" ]; do
      holds_done=$((holds_done + 1))
      n="$(grep '^\[arm\] hold ' "$out/arm.log" | sed -n "${holds_done}p" | awk '{print $3}')"
      for e in "${learn_events[@]}"; do
        [ "${e%%:*}" = "primitive=$n" ] || continue
        what="${e#*:}"
        echo "demo: event $what (the arm performed primitive $n and holds its answer)" | tee -a "$out/events.log"
        case "$what" in
          kill-control)
            kill -KILL "$ctrl_pid" 2>/dev/null; wait "$ctrl_pid" 2>/dev/null
            echo "[demo] control host killed (SIGKILL) at primitive $n; restarting" >> "$out/control.log"
            start_learn_control ;;
          kill-planner)
            kill -KILL "$plan_pid" 2>/dev/null; wait "$plan_pid" 2>/dev/null
            echo "[demo] planning host killed (SIGKILL) at primitive $n; restarting" >> "$out/plan.log"
            start_learner ;;
        esac
      done
      touch "$out/release-arm-$n"
    done
    sleep 0.1
  done
  wait "$plan_pid"; local plan_rc=$?
  t1=$(date +%s.%N)
  kill -TERM "$ctrl_pid" 2>/dev/null; wait "$ctrl_pid" 2>/dev/null
  kill -TERM "$arm_pid" 2>/dev/null; wait "$arm_pid" 2>/dev/null
  sleep 0.2; kill "$dump_pid" 2>/dev/null; wait "$dump_pid" 2>/dev/null
  set -e
  # The last incarnation's output is the whole trace (a restarted learner replays its journal).
  cp "$out/learn-trace.$incarnation.txt" "$out/learn-trace.txt"
  "$build/tools/candecode" "${auth_args[@]}" "$out/candump.log" > "$out/candump.decoded.txt" || echo "demo: candecode failed" >&2
  if [ "$render" = 1 ]; then
    "$build/tools/render_learn" --journal "$out/learn.journal" --out "$out/experiments.png" \
      --title "learning on the rig: $goal_text, $(basename "$prob"), faults: ${fault:-none}" || echo "demo: render_learn failed" >&2
  fi
  {
    echo "run: learning, $goal_text on $(basename "$dom") / $(basename "$prob"), faults: ${fault:-none} ($plan_if <-> $ctrl_if)"
    echo "planning host exit status: $plan_rc; wall time: $(awk "BEGIN { printf \"%.1f\", $t1 - $t0 }") s; incarnations: $incarnation"
    echo "frames on the channel: $(wc -l < "$out/candump.log")"
    echo "primitives performed by the arm: $(wc -l < "$out/arm-performed.log")"
    [ -f "$out/events.log" ] && { echo "-- events"; cat "$out/events.log"; }
    echo "-- learned"
    cat "$learned" 2>/dev/null
    grep -E '^(summary|link):' "$out/learn-trace.txt"
    echo "-- control host"
    grep -E '^\[ctrl\] learn-world' "$out/control.log"
    echo "-- arm"
    grep -E '^\[arm\] stopped' "$out/arm.log"
  } > "$out/report.txt"
  echo "demo: outputs in $out:"
  for f in learn-trace.txt learned.rules learned.pddl experiments.png report.txt learn-trace.json arm-performed.log learn.journal candump.log candump.decoded.txt; do
    [ -e "$out/$f" ] && echo "  $out/$f"
  done
  return $plan_rc
}
