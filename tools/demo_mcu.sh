# shellcheck shell=bash
# tools/demo --control-host mcu: the control host as firmware (issue 27). Sourced by
# tools/demo, whose variables it uses (out, build, map, from, ctrl_if, pids, nap ...).
#
# The image (build/firmware-arm/.../rig_control_host.elf, Cortex-M3) runs in
# qemu-system-arm -M lm3s6965evb inside the control host's namespace rig-ctrl:
#   UART0  its console, appended to OUT/control.log (the "[ctrl] ..." log as on Linux)
#   UART1  a pty: slcand (can-utils) and the kernel's slcan driver make it the SocketCAN
#          interface slcanfw, moved into rig-ctrl (the driver creates it in the root
#          namespace), where can-gw joins it to the control host's end of the cable
#          (vxcan1 or can1) both ways: the planner's bus, faults and all, unchanged
#   UART2  the robot process's serial socket \0rig-port-serial-rig (port wire framing)
# Its configuration sector (node, tick, start, the planner's map) is OUT/mcu-config.bin,
# written by `control_host mcu-config` and flashed by QEMU's -device loader at 0x20000.
# -icount shift=7: the image's clock counts instructions (128 ns each, a 7.8 MIPS core):
# its tick cost reads in instructions whatever the host's speed, and the run's outcome
# is the lockstep robot's either way.

mcu_elf="$build/firmware-arm/control_host/board/lm3s6965evb/rig_control_host.elf"
mcu_if=slcanfw

build_mcu_image() {
  cmake -S "$top" -B "$build/firmware-arm" -G Ninja \
    -DCMAKE_TOOLCHAIN_FILE="$top/cmake/arm-none-eabi-cortex-m3.cmake" >/dev/null
  cmake --build "$build/firmware-arm" --target rig_control_host >/dev/null
}

prepare_mcu() {
  [ -f "$mcu_elf" ] || { echo "demo: no firmware image $mcu_elf (build it: without --no-build the demo does)" >&2; exit 1; }
  "$build/control_host/control_host" mcu-config --map "$map" --start "$from" --out "$out/mcu-config.bin" ||
    { echo "demo: control_host mcu-config failed" >&2; exit 1; }
  : > "$out/qemu.log"; : > "$out/slcand.log"
}

# Waits (napping, capped at 60 s) until `$@` succeeds; false when it never did.
mcu_wait() {
  local i
  for ((i = 0; i < 600; i++)); do "$@" && return 0; kill -0 "$ctrl_pid" 2>/dev/null || return 1; nap; done
  return 1
}

start_control_mcu() {
  echo "[demo] firmware control host: qemu-system-arm -M lm3s6965evb $(basename "$mcu_elf")" >> "$out/control.log"
  local qemu_log_start; qemu_log_start=$(wc -l < "$out/qemu.log")
  ip netns exec rig-ctrl qemu-system-arm -M lm3s6965evb -display none -monitor none \
    -chardev file,id=console,path="$out/control.log",append=on -serial chardev:console \
    -serial pty \
    -chardev socket,id=robot,path=rig-port-serial-rig,abstract=on,reconnect=1 -serial chardev:robot \
    -icount shift=7 -device loader,file="$out/mcu-config.bin",addr=0x20000 \
    -kernel "$mcu_elf" >> "$out/qemu.log" 2>&1 &
  ctrl_pid=$!; pids+=($ctrl_pid)
  local pty=""
  mcu_pty() { pty="$(tail -n +"$((qemu_log_start + 1))" "$out/qemu.log" |
    sed -n 's/.*char device redirected to \(\/dev\/pts\/[0-9]*\) (label serial1).*/\1/p' | tail -n 1)"; [ -n "$pty" ]; }
  mcu_wait mcu_pty || { echo "demo: QEMU named no pty for the firmware's CAN line:" >&2; cat "$out/qemu.log" >&2; exit 1; }
  # The last incarnation's interface goes with its slcand; a new one of that name waits.
  mcu_wait bash -c "! ip link show $mcu_if >/dev/null 2>&1 && ! ip -n rig-ctrl link show $mcu_if >/dev/null 2>&1" ||
    { echo "demo: $mcu_if of the last incarnation did not go" >&2; exit 1; }
  slcand -o -s6 -F "$pty" "$mcu_if" >> "$out/slcand.log" 2>&1 &
  slcand_pid=$!; pids+=($slcand_pid)
  mcu_wait ip link show "$mcu_if" >/dev/null 2>&1 ||
    { echo "demo: slcand made no interface $mcu_if:" >&2; cat "$out/slcand.log" >&2; exit 1; }
  ip link set "$mcu_if" netns rig-ctrl
  ip -n rig-ctrl link set "$mcu_if" up
  ip netns exec rig-ctrl cangw -A -s "$mcu_if" -d "$ctrl_if"
  ip netns exec rig-ctrl cangw -A -s "$ctrl_if" -d "$mcu_if"
}

# SIGKILL: the board loses power (and its USB-CAN adapter with it: slcand goes too).
kill_control_mcu() {
  kill -KILL "$ctrl_pid" 2>/dev/null || true; wait "$ctrl_pid" 2>/dev/null || true
  kill -TERM "$slcand_pid" 2>/dev/null || true; wait "$slcand_pid" 2>/dev/null || true
}

# The firmware's RAM and flash from the ELF, as the budget test counts them
# (control_host/board/lm3s6965evb/README.md), and its tick cost from the last status line.
report_mcu() {
  echo "-- control host firmware ($(basename "$mcu_elf"), lm3s6965evb under qemu-system-arm -icount shift=7)"
  arm-none-eabi-size -A "$mcu_elf" | awk '
    $1 == ".isr_vector" || $1 == ".text" || $1 == ".ARM.exidx" || $1 == ".init_array" { flash += $2 }
    $1 == ".data" { flash += $2; ram += $2 } $1 == ".bss" || $1 == ".stack" { ram += $2 }
    END { ram += 64; printf "firmware memory: RAM %d B of 32768 (%.1f%%, reset record included), flash %d B of 131072 (%.1f%%)\n",
          ram, 100 * ram / 32768, flash, 100 * flash / 131072 }'
  local status; status="$(grep -E '^\[ctrl\] status:' "$out/control.log" | tail -n 1 || true)"
  [ -n "$status" ] && echo "firmware tick (board clock = instructions x 128 ns): ${status#*ticks }"
  grep -E '^(BOOT|MEMORY|STOPPED|CONFIG|ROBOT)' "$out/control.log" | sort | uniq -c | sed 's/^ */firmware console: /' || true
}
