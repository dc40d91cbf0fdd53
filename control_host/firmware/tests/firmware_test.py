#!/usr/bin/env python3
"""firmware_test: the control-host firmware image (issue 27), checked from the Linux side.

Steps (one per CTest test; `build` is the others' fixture):
  build    configure build/firmware-arm with cmake/arm-none-eabi-cortex-m3.cmake (warnings
           are errors) and build the image
  budget   RAM and flash from arm-none-eabi-size and the linker map against the budget
           (<= 32 KiB RAM, <= 128 KiB flash); prints where the bytes go
  no-heap  the no-heap guard: a probe that calls malloc, one that uses new and one that
           calls printf must each FAIL to link with the guard's message; the same
           skeleton without them must link
  bench    the image under qemu-system-arm -M lm3s6965evb until it prints DONE; its VISION,
           ACTION and EXEC lines are held against the Linux build of the same bench
           (firmware_reference) field by field
  resets   the reset record: after DONE, 'f' provokes a hard fault, 'w' a hang and 's' a
           stack overflow; each must come back as a BOOT line naming the cause (hard-fault
           with UNDEFINSTR, watchdog, hard-fault with STKERR: the stack sits at the bottom
           of SRAM), the image starting over each time

Waits are keyed to what the image prints (DONE, BOOT ...), each capped so a hung image
fails rather than hangs the suite. A missing tool fails the step; nothing here skips.
"""
import argparse
import os
import queue
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

IMAGE = "control_host/board/lm3s6965evb/rig_firmware.elf"
MAP = "control_host/board/lm3s6965evb/rig_firmware.map"
# Every image the board builds, each held to the budget: the bench and link-check image
# (rig_firmware, the QEMU tests below) and the control host itself (rig_control_host,
# tools/demo --control-host mcu and the mcu lane).
IMAGES = ("rig_firmware", "rig_control_host")
RAM_BUDGET = 32 * 1024
FLASH_BUDGET = 128 * 1024
PDP12_CORE = 12 * 1024
# QEMU's instruction-counted clock: 2^7 ns per instruction (7.8 MIPS), about what the
# LM3S6965 does at the 12.5 MHz it runs at after reset; virtual time then follows the
# instructions executed (deterministic tick times) and idle time is skipped (sleep=off).
QEMU = ["qemu-system-arm", "-M", "lm3s6965evb", "-display", "none", "-monitor", "none",
        "-serial", "stdio", "-icount", "shift=7,sleep=off"]
# Caps on each wait [s]: the bench takes about 20 s of wall time under TCG on an idle core.
WAIT_DONE_S = 240
WAIT_BOOT_S = 60


def fail(msg):
    print(f"firmware_test: FAIL: {msg}")
    sys.exit(1)


def need(tool):
    if shutil.which(tool) is None:
        fail(f"{tool} not found (tools/install-deps installs it)")


def run(cmd, **kw):
    print("+ " + " ".join(cmd), flush=True)
    return subprocess.run(cmd, text=True, capture_output=True, **kw)


def configure(args):
    need("arm-none-eabi-g++")
    need("cmake")
    if os.path.exists(os.path.join(args.build, "build.ninja")):
        return
    r = run(["cmake", "-S", args.source, "-B", args.build, "-G", "Ninja",
             f"-DCMAKE_TOOLCHAIN_FILE={args.source}/cmake/arm-none-eabi-cortex-m3.cmake",
             "-DRIG_WERROR=ON"])
    if r.returncode != 0:
        print(r.stdout, r.stderr)
        fail("configuring the firmware build failed")


def step_build(args):
    configure(args)
    r = run(["cmake", "--build", args.build, "--target", *IMAGES])
    print(r.stdout[-4000:], r.stderr[-4000:])
    if r.returncode != 0:
        fail("building the image failed")
    print("firmware_test: image built")


# ---- budget ---------------------------------------------------------------------------

def section_sizes(elf):
    need("arm-none-eabi-size")
    r = run(["arm-none-eabi-size", "-A", "-d", elf])
    if r.returncode != 0:
        fail(r.stderr)
    sizes = {}
    for line in r.stdout.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1].isdigit():
            sizes[parts[0]] = (int(parts[1]), int(parts[2]))
    return sizes


def map_symbols(path, sections):
    """(section, size, symbol or object) of each input section in `sections`, from the map."""
    out = []
    current = None
    pending = None
    with open(path) as f:
        lines = f.read().split("Linker script and memory map", 1)[-1].splitlines()
    for line in lines:
        m = re.match(r"^(\.\S+)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)", line)
        if m and not line.startswith(" "):
            current = m.group(1)
            continue
        if current not in sections:
            continue
        # " .bss._ZN...  0xADDR  0xSIZE  object" or the name alone on a line, numbers next
        m = re.match(r"^ (\.\S+)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*)$", line)
        if m:
            out.append((current, int(m.group(3), 16), m.group(1), m.group(4)))
            pending = None
            continue
        m = re.match(r"^ (\.\S+)\s*$", line)
        if m:
            pending = m.group(1)
            continue
        m = re.match(r"^\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*)$", line)
        if m and pending:
            out.append((current, int(m.group(2), 16), pending, m.group(3)))
            pending = None
    return out


def demangle(names):
    if not names or shutil.which("arm-none-eabi-c++filt") is None:
        return names
    r = subprocess.run(["arm-none-eabi-c++filt"], input="\n".join(names), text=True,
                       capture_output=True)
    return r.stdout.splitlines() if r.returncode == 0 else names


def short_object(obj):
    obj = obj.replace("\\", "/")
    m = re.search(r"\(([^)]+)\)$", obj)
    if m:  # archive member: lib.a(member.o)
        return os.path.basename(obj.split("(")[0]) + ":" + m.group(1)
    return os.path.basename(obj).replace(".cpp.obj", ".cpp")


def step_budget(args):
    for image in IMAGES:
        print(f"==== {image}")
        budget_one(os.path.join(args.build, f"control_host/board/lm3s6965evb/{image}.elf"),
                   os.path.join(args.build, f"control_host/board/lm3s6965evb/{image}.map"))


def budget_one(elf, mapfile):
    for p in (elf, mapfile):
        if not os.path.exists(p):
            fail(f"{p} missing (the build step makes it)")
    s = section_sizes(elf)
    flash_parts = [".isr_vector", ".text", ".ARM.exidx", ".init_array", ".data"]
    ram_parts = [".stack", ".data", ".bss"]
    flash = sum(s.get(n, (0, 0))[0] for n in flash_parts)
    ram = sum(s.get(n, (0, 0))[0] for n in ram_parts) + 64  # + the reset record
    print("section sizes (arm-none-eabi-size -A):")
    for n in flash_parts + [".stack", ".bss"]:
        if n in s:
            print(f"  {n:12s} {s[n][0]:7d} B at 0x{s[n][1]:08x}")
    print(f"  reset record      64 B (top of the RAM budget, outside every section)")
    print(f"FLASH {flash} B of {FLASH_BUDGET} B budget ({100.0 * flash / FLASH_BUDGET:.1f} %)")
    print(f"RAM   {ram} B of {RAM_BUDGET} B budget ({100.0 * ram / RAM_BUDGET:.1f} %); "
          f"the PDP-12's core was {PDP12_CORE} B: {ram - PDP12_CORE:+d} B")

    entries = map_symbols(mapfile, {".data", ".bss"})
    names = demangle([e[2].split(".", 2)[-1] if e[2].count(".") >= 2 else e[2] for e in entries])
    rows = sorted(((e[1], names[i], e[0], short_object(e[3])) for i, e in enumerate(entries)
                   if e[1] > 0), reverse=True)
    print("RAM by object (linker map, .data and .bss; >= 16 B):")
    other = 0
    for size, name, sec, obj in rows:
        if size >= 16:
            print(f"  {size:6d} B  {sec:5s}  {name[:60]:60s} {obj}")
        else:
            other += size
    print(f"  {other:6d} B  smaller objects")
    print(f"  {s.get('.stack', (0, 0))[0]:6d} B  stack  main stack (RIG_STACK_BYTES in lm3s6965evb.ld)")
    by_object = {}
    for sec, size, _, obj in map_symbols(mapfile, {".isr_vector", ".text", ".ARM.exidx"}):
        key = short_object(obj)
        by_object[key] = by_object.get(key, 0) + size
    print("FLASH by object file (linker map, code and constants; >= 512 B):")
    rest = 0
    for obj, size in sorted(by_object.items(), key=lambda kv: -kv[1]):
        if size >= 512:
            print(f"  {size:6d} B  {obj}")
        else:
            rest += size
    print(f"  {rest:6d} B  smaller objects")
    print(f"  {s.get('.data', (0, 0))[0]:6d} B  initial values of .data")
    if flash > FLASH_BUDGET:
        fail(f"flash {flash} B over the {FLASH_BUDGET} B budget")
    if ram > RAM_BUDGET:
        fail(f"RAM {ram} B over the {RAM_BUDGET} B budget")
    # The map must say nothing of a heap.
    text = open(mapfile).read()
    for sym in ("_malloc_r", "__malloc_free_list", "_Znwj"):
        if re.search(r"^\s+0x[0-9a-f]+\s+" + re.escape(sym) + r"$", text, re.M):
            fail(f"{sym} is in the image (the no-heap guard should have failed the link)")
    print(f"firmware_test: budget ok: {os.path.basename(elf)}: RAM {ram} B <= {RAM_BUDGET} B, "
          f"flash {flash} B <= {FLASH_BUDGET} B")


# ---- no heap --------------------------------------------------------------------------

GUARD = "rig_no_heap__malloc_new_or_stdio_reached_see_board_README"


def step_no_heap(args):
    configure(args)
    r = run(["cmake", "--build", args.build, "--target", "no_heap_probe_none"])
    if r.returncode != 0:
        print(r.stdout[-3000:], r.stderr[-3000:])
        fail("no_heap_probe_none (no allocation) did not link: the probes are broken")
    print("  no_heap_probe_none: links (as it must)")
    for probe in ("malloc", "new", "printf"):
        r = run(["cmake", "--build", args.build, "--target", f"no_heap_probe_{probe}"])
        out = r.stdout + r.stderr
        if r.returncode == 0:
            fail(f"no_heap_probe_{probe} linked: the no-heap guard let {probe} through")
        if GUARD not in out:
            print(out[-3000:])
            fail(f"no_heap_probe_{probe} failed for another reason than the guard")
        print(f"  no_heap_probe_{probe}: link fails with undefined reference to `{GUARD}' (as it must)")
    print("firmware_test: no-heap guard ok")


# ---- QEMU -----------------------------------------------------------------------------

class Image:
    """The image under QEMU; lines of its console arrive on a queue."""

    def __init__(self, args, image=IMAGE, extra=(), qemu=None):
        need("qemu-system-arm")
        elf = os.path.join(args.build, image)
        if not os.path.exists(elf):
            fail(f"{elf} missing (the build step makes it)")
        self.proc = subprocess.Popen((qemu or QEMU) + list(extra) + ["-kernel", elf], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self.lines = queue.Queue()
        self.log = []
        self.qemu_said = []  # QEMU's own messages (stderr), not the image's console
        threading.Thread(target=self._read, daemon=True).start()
        threading.Thread(target=self._read_stderr, daemon=True).start()

    def _read(self):
        for raw in self.proc.stdout:
            line = raw.decode(errors="replace").rstrip("\r\n")
            self.lines.put(line)
        self.lines.put(None)

    def _read_stderr(self):
        for raw in self.proc.stderr:
            self.qemu_said.append(raw.decode(errors="replace").rstrip())

    def wait_for(self, pattern, cap_s, what):
        """Lines up to and including the first matching `pattern`."""
        got = []
        deadline = time.monotonic() + cap_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                self.stop()
                print("\n".join(self.log[-40:] + ["qemu: " + q for q in self.qemu_said]))
                fail(f"no {what} within {cap_s} s")
            try:
                line = self.lines.get(timeout=left)
            except queue.Empty:
                continue
            if line is None:
                print("\n".join(self.log[-40:] + ["qemu: " + q for q in self.qemu_said]))
                fail(f"QEMU ended before {what} (exit {self.proc.wait()})")
            self.log.append(line)
            got.append(line)
            if re.search(pattern, line):
                return got

    def send(self, text):
        self.proc.stdin.write(text.encode())
        self.proc.stdin.flush()

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()


NUMBER = re.compile(r"^-?\d+\.\d+$")


def fields(line):
    parts = line.split()
    return parts[0], parts[1] if len(parts) > 1 and "=" not in parts[1] else "", \
        dict(p.split("=", 1) for p in parts[1:] if "=" in p)


def compare(image_lines, reference_lines):
    """Field-by-field: integers and flags exactly, decimals within 1e-5 (VISION) or 1e-3
    (the closed loop's ACTION/EXEC). Returns (problems, exact_lines)."""
    problems = []
    exact = 0
    if len(image_lines) != len(reference_lines):
        problems.append(f"{len(image_lines)} lines from the image, {len(reference_lines)} from the reference")
    for a, b in zip(image_lines, reference_lines):
        if a == b:
            exact += 1
        ka, na, fa = fields(a)
        kb, nb, fb = fields(b)
        if (ka, na) != (kb, nb) or fa.keys() != fb.keys():
            problems.append(f"line differs in shape:\n  image:     {a}\n  reference: {b}")
            continue
        tol = 1e-5 if ka == "VISION" else 1e-3
        for k in fa:
            if k == "bits":
                continue  # reported by the exact count, not held (libm may differ in an ulp)
            va, vb = fa[k], fb[k]
            vals_a, vals_b = va.split(","), vb.split(",")
            for x, y in zip(vals_a, vals_b):
                if NUMBER.match(x) and NUMBER.match(y):
                    if abs(float(x) - float(y)) > tol:
                        problems.append(f"{ka} {na} {k}: image {va}, reference {vb} (tolerance {tol})")
                elif x != y:
                    problems.append(f"{ka} {na} {k}: image {va}, reference {vb}")
    return problems, exact


def step_bench(args):
    if not args.reference:
        fail("bench needs --reference (the firmware_reference program)")
    ref = subprocess.run([args.reference], text=True, capture_output=True)
    if ref.returncode != 0:
        print(ref.stdout, ref.stderr)
        fail("the Linux reference run did not end ok")
    t0 = time.monotonic()
    img = Image(args)
    try:
        lines = img.wait_for(r"^DONE", WAIT_DONE_S, "DONE")
    finally:
        img.stop()
    wall = time.monotonic() - t0
    print("image console:")
    for line in lines:
        print("  " + line)
    if not lines[0].startswith("BOOT ") or "reset=power-on" not in lines[0]:
        fail(f"first line is not a power-on BOOT line: {lines[0]}")
    if lines[-1] != "DONE ok":
        fail(f"the image's bench did not end ok: {lines[-1]}")
    keep = ("VISION", "SIPHASH", "ACTION", "EXEC", "DONE")
    mine = [l for l in lines if l.split(" ", 1)[0] in keep]
    theirs = [l for l in ref.stdout.splitlines() if l.split(" ", 1)[0] in keep]
    problems, exact = compare(mine, theirs)
    timing = next((l for l in lines if l.startswith("TIMING")), "")
    memory = next((l for l in lines if l.startswith("MEMORY")), "")
    print(f"run report: {timing}")
    print(f"run report: {memory}")
    print(f"run report: wall time to DONE {wall:.1f} s under QEMU")
    sizes = section_sizes(os.path.join(args.build, IMAGE))
    ram = sum(sizes.get(n, (0, 0))[0] for n in (".stack", ".data", ".bss")) + 64
    flash = sum(sizes.get(n, (0, 0))[0] for n in (".isr_vector", ".text", ".ARM.exidx", ".init_array", ".data"))
    print(f"run report: image RAM {ram} B of {RAM_BUDGET} (PDP-12 core {PDP12_CORE}), flash {flash} B of {FLASH_BUDGET}")
    print(f"run report: {exact} of {len(theirs)} lines identical to the Linux build's, byte for byte")
    if problems:
        for p in problems:
            print("  " + p)
        fail(f"{len(problems)} difference(s) between the image and the Linux build")
    m = re.search(r"overruns=(\d+)", timing)
    if not m:
        fail("no TIMING line")
    report_tick_cost(timing, next((l for l in ref.stdout.splitlines() if l.startswith("TIMING")), ""))
    print("firmware_test: the image's bench matches the Linux build's")


# Under -icount shift=7 (QEMU) the image's clock advances 2^7 ns per instruction.
NS_PER_INSTRUCTION = 2 ** 7
TICK_US = 50_000


def report_tick_cost(image_timing, linux_timing):
    """The executive's work per tick, median and worst, on the image (in its clock's
    microseconds and so in instructions) beside the Linux build's on this host."""
    if not linux_timing:
        fail("the Linux reference printed no TIMING line")
    img, lin = fields(image_timing)[2], fields(linux_timing)[2]
    for name, t in (("image", img), ("Linux build", lin)):
        for k in ("ticks", "max_work_us", "median_work_us", "sampled", "unsampled"):
            if k not in t:
                fail(f"{name}'s TIMING line has no {k}: {t}")
        if int(t["sampled"]) != int(t["ticks"]) or int(t["unsampled"]) != 0:
            fail(f"{name}: {t['sampled']} of {t['ticks']} ticks sampled")
        if int(t["median_work_us"]) > int(t["max_work_us"]):
            fail(f"{name}: median above the worst: {t}")
    def insns(us):
        return int(us) * 1000 // NS_PER_INSTRUCTION
    tick_insns = TICK_US * 1000 // NS_PER_INSTRUCTION
    print(f"run report: tick work, image (QEMU -icount shift=7, {NS_PER_INSTRUCTION} ns an instruction): "
          f"median {img['median_work_us']} us = {insns(img['median_work_us'])} instructions, "
          f"worst {img['max_work_us']} us = {insns(img['max_work_us'])} instructions, "
          f"of the 50 ms tick's {tick_insns} ({100 * insns(img['max_work_us']) / tick_insns:.1f} % at worst)")
    ratio = int(img["median_work_us"]) / max(1, int(lin["median_work_us"]))
    print(f"run report: tick work, Linux build on this host: median {lin['median_work_us']} us, "
          f"worst {lin['max_work_us']} us; image/Linux median {ratio:.0f}x")


def step_resets(args):
    img = Image(args)
    try:
        boot = img.wait_for(r"^BOOT ", WAIT_BOOT_S, "the first BOOT line")[-1]
        if "reset=power-on" not in boot:
            fail(f"first start is not a power-on: {boot}")
        img.wait_for(r"^DONE", WAIT_DONE_S, "DONE")
        img.send("f")
        boot = img.wait_for(r"^BOOT ", WAIT_BOOT_S, "a BOOT line after the hard fault")[-1]
        print("after 'f': " + boot)
        m = re.search(r"reset=(\S+) cfsr=0x([0-9a-f]+)", boot)
        if not m or m.group(1) != "hard-fault":
            fail(f"the reset after a hard fault is not recorded as one: {boot}")
        if not int(m.group(2), 16) & (1 << 16):
            fail(f"CFSR lacks UNDEFINSTR (bit 16): {boot}")
        if "resets=1" not in boot:
            fail(f"reset count is not 1: {boot}")
        img.wait_for(r"^DONE", WAIT_DONE_S, "DONE after the fault reset")
        img.send("w")
        img.wait_for(r"^HANG", WAIT_BOOT_S, "HANG")
        boot = img.wait_for(r"^BOOT ", WAIT_BOOT_S, "a BOOT line after the hang")[-1]
        print("after 'w': " + boot)
        if "reset=watchdog" not in boot or "resets=2" not in boot:
            fail(f"the hang did not end in a recorded watchdog reset: {boot}")
        img.wait_for(r"^DONE", WAIT_DONE_S, "DONE after the watchdog reset")
        img.send("s")
        boot = img.wait_for(r"^BOOT ", WAIT_BOOT_S, "a BOOT line after the stack overflow")[-1]
        print("after 's': " + boot)
        m = re.search(r"reset=(\S+) cfsr=0x([0-9a-f]+)", boot)
        if not m or m.group(1) != "hard-fault" or not int(m.group(2), 16) & (1 << 12) \
                or "resets=3" not in boot:
            fail(f"the stack overflow is not recorded as a hard fault with CFSR.STKERR: {boot}")
    finally:
        img.stop()
    print("firmware_test: fault, watchdog and stack-overflow resets recorded")


# ---- the control host image: configuration, robot port, power loss ----------------------

CONTROL_IMAGE = "control_host/board/lm3s6965evb/rig_control_host.elf"


def step_resume(args):
    """rig_control_host.elf against a real robot process over UART2 (no CAN needed: the
    link stays down and the executive idles). An erased configuration sector stops it with
    a CONFIG line; with one flashed, it serves; SIGKILL of QEMU (the power cut) and a new
    QEMU: it resumes from the core image in the robot port's battery-backed RAM, with a new
    link epoch from the boot record there."""
    for tool in ("robot", "control_host"):
        if not getattr(args, tool) or not os.path.exists(getattr(args, tool)):
            fail(f"--{tool} missing")
    with tempfile.TemporaryDirectory() as tmp:
        cfg = os.path.join(tmp, "cfg.bin")
        r = run([args.control_host, "mcu-config", "--map", os.path.join(args.source, "maps/etl1975.map"),
                 "--start", "3,3,S", "--node", "3", "--out", cfg])
        if r.returncode != 0:
            fail(f"control_host mcu-config failed: {r.stderr}")
        name = f"fwtest-{os.getpid()}"
        robot = subprocess.Popen([args.robot, "--name", name, "--world", name + "-world", "--map",
                                  os.path.join(args.source, "maps/etl1975.map"), "--start", "3,3,S",
                                  "--time-scale", "0"], stderr=subprocess.PIPE)
        try:
            line = robot.stderr.readline().decode()  # its start-up line: the port listens
            if "port @rig-port-" not in line:
                fail(f"the robot did not start: {line}")
            port = ["-serial", "null", "-chardev",
                    f"socket,id=robot,path=rig-port-serial-{name},abstract=on,reconnect=1",
                    "-serial", "chardev:robot"]
            # sleep=on: while the image waits for the robot its clock follows the host's (with
            # sleep=off an idle wait would race through its 30 s time-out at once).
            qemu = [("shift=7" if a == "shift=7,sleep=off" else a) for a in QEMU]
            erased = Image(args, CONTROL_IMAGE, port, qemu)
            got = erased.wait_for(r"^CONFIG ", WAIT_BOOT_S, "the CONFIG line of an erased sector")
            erased.stop()
            if "erased sector" not in got[-1]:
                fail(f"an erased sector: {got[-1]}")
            flashed = port + ["-device", f"loader,file={cfg},addr=0x20000"]
            epochs = []
            for boot in range(2):
                img = Image(args, CONTROL_IMAGE, flashed, qemu)
                # Its first status line comes from the link service, after the core image's
                # first write (between the ticks, which the idle executive holds).
                got = img.wait_for(r"^\[ctrl\] status:", WAIT_BOOT_S, f"boot {boot + 1} serving")
                img.proc.kill()  # SIGKILL: the board loses power
                img.proc.wait()
                serving = [l for l in got if l.startswith("[ctrl] serving on")]
                if not serving or "(node 3," not in serving[0]:
                    fail(f"boot {boot + 1}: no serving line with node 3: {got}")
                epochs.append(int(re.search(r"epoch (\d+)", serving[0]).group(1)))
                resumed = [l for l in got if "resumed from core memory" in l]
                if boot == 0 and resumed:
                    fail(f"the first boot resumed from an empty RAM: {resumed}")
                if boot == 1 and not resumed:
                    fail(f"the second boot did not resume from core memory: {got}")
                print("\n".join(l for l in got if not l.startswith("[ctrl] status")))
            if epochs[1] == epochs[0]:
                fail(f"the link epoch did not change across the power cut: {epochs}")
        finally:
            robot.terminate()
            robot.wait(timeout=10)
    print("firmware_test: control host image ok: CONFIG refused when erased; resumed from the port's RAM "
          f"after SIGKILL, epochs {epochs}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--source", required=True)
    p.add_argument("--build", required=True)
    p.add_argument("--reference")
    p.add_argument("--robot")
    p.add_argument("--control-host", dest="control_host")
    p.add_argument("step", choices=["build", "budget", "no-heap", "bench", "resets", "resume"])
    args = p.parse_args()
    {"build": step_build, "budget": step_budget, "no-heap": step_no_heap,
     "bench": step_bench, "resets": step_resets, "resume": step_resume}[args.step](args)


if __name__ == "__main__":
    main()
