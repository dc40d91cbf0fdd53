#!/usr/bin/env python3
"""The layering checks of issue 9, as tests that can fail.

  layers   tools/check_layers.py passes on this tree, and fails, naming file and line, on
           a copy of it with one forbidden edge planted (the executive including the
           simulator), so the check is known to bite.
  binary   the control_host binary needs no OpenCV library and holds no code of the
           simulator (firmware_sim's rig::sim, camera_emu's renderer) or of OpenCV.

usage: layers_test.py layers SOURCE_DIR | binary CONTROL_HOST
"""
import pathlib
import shutil
import subprocess
import sys
import tempfile


def fail(why):
    print(f"FAIL: {why}")
    sys.exit(1)


def check_layers(source):
    checker = source / "tools" / "check_layers.py"
    ok = subprocess.run([sys.executable, checker, "--root", source], capture_output=True, text=True)
    if ok.returncode != 0:
        fail(f"check_layers on the tree:\n{ok.stdout}{ok.stderr}")
    with tempfile.TemporaryDirectory() as tmp:
        copy = pathlib.Path(tmp) / "tree"
        for folder in ("control_host", "firmware_sim", "hal"):
            shutil.copytree(source / folder, copy / folder)
        planted = copy / "control_host" / "executive.cpp"
        lines = planted.read_text().splitlines()
        lines.insert(1, '#include "firmware_sim/sim.hpp"')
        planted.write_text("\n".join(lines) + "\n")
        bad = subprocess.run([sys.executable, checker, "--root", copy], capture_output=True, text=True)
        if bad.returncode != 1:
            fail(f"a planted control_host -> firmware_sim include passed (status {bad.returncode})")
        if "control_host/executive.cpp:2: includes firmware_sim/" not in bad.stdout:
            fail(f"the planted edge was not named by file and line:\n{bad.stdout}")
    print("check_layers passes on the tree and names a planted forbidden edge")


def check_binary(binary):
    needed = subprocess.run(["readelf", "-d", binary], capture_output=True, text=True, check=True).stdout
    libs = [line.split("[", 1)[1].rstrip("]") for line in needed.splitlines() if "(NEEDED)" in line]
    if not libs:
        fail(f"readelf found no NEEDED entries in {binary}: not a dynamic executable?")
    opencv = [lib for lib in libs if "opencv" in lib]
    if opencv:
        fail(f"control_host needs {opencv}")
    symbols = subprocess.run(["nm", "-C", "--defined-only", binary], capture_output=True, text=True, check=True).stdout
    defined = [line.split(" ", 2)[-1] for line in symbols.splitlines()]
    if not any("rig::control::Executive" in s for s in defined):
        fail("no rig::control::Executive symbol: is this the control host (or is it stripped)?")
    foreign = [s for s in defined if s.startswith(("rig::sim::", "rig::camera::CameraEmu", "cv::"))]
    if foreign:
        fail(f"control_host holds simulator or OpenCV code, e.g. {foreign[:3]}")
    print(f"control_host needs {len(libs)} libraries, none of OpenCV, and holds no simulator code")


def main():
    if len(sys.argv) != 3 or sys.argv[1] not in ("layers", "binary"):
        print(__doc__, file=sys.stderr)
        return 2
    if sys.argv[1] == "layers":
        check_layers(pathlib.Path(sys.argv[2]))
    else:
        check_binary(sys.argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main())
