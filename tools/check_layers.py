#!/usr/bin/env python3
"""check_layers: the include edges between the rig's folders point one way.

Every `#include "FOLDER/..."` in a folder's library code (not its tests/, bench/ or the
top-level tests/ and fuzz/, which may use anything to build a fixture) must name a folder
that the table below allows for it. A forbidden edge is printed as FILE:LINE: the include
and why, and the exit status is 1. The table is the architecture: change it on purpose.

usage: tools/check_layers.py [--root DIR]
"""
import argparse
import pathlib
import re
import sys

# folder -> folders its library code may include (itself always). The order of the
# layers, bottom up: util; route and strips (the STRIPS/PDDL world both the learner and the
# robot's manipulator use); hal and link; foxglove; camera_emu; firmware_sim; the two hosts;
# sim_harness (the executive on the simulated body); tools and record.
ALLOWED = {
    "util": set(),
    "route": {"util"},
    "strips": set(),
    "hal": {"util", "route"},
    "link": {"util", "route"},
    "camera_emu": {"util", "route", "hal"},
    "firmware_sim": {"util", "route", "strips", "hal", "camera_emu"},
    "control_host": {"util", "route", "hal", "link"},
    # the Foxglove schemas, the planner's stream payloads and the live server (issue 31):
    # one code for run.mcap (record) and the planner's live view (planning_host).
    "foxglove": {"util", "route", "link"},
    "planning_host": {"util", "route", "strips", "link", "foxglove"},
    "sim_harness": {"util", "route", "hal", "camera_emu", "firmware_sim", "control_host"},
    "tools": {"util", "route", "link"},
    # run.mcap (issue 31): reads a run's artefacts of every layer below, renders the
    # camera's view from the truth; nothing below includes it.
    "record": {"util", "route", "hal", "link", "camera_emu", "firmware_sim", "foxglove"},
}
# Code that only builds fixtures, measurements and fuzz targets: free to include anything.
TEST_PARTS = {"tests", "bench"}
FREE_FOLDERS = {"tests", "fuzz"}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"/]+)/')
SOURCE_SUFFIXES = {".cpp", ".hpp", ".h", ".cc"}


def forbidden_edges(root):
    """Yields (path, line number, included folder, reason) for every forbidden edge."""
    for path in sorted(root.rglob("*")):
        if path.suffix not in SOURCE_SUFFIXES or not path.is_file():
            continue
        rel = path.relative_to(root)
        folder = rel.parts[0]
        if folder.startswith("build") or folder.startswith("."):
            continue
        if folder in FREE_FOLDERS or TEST_PARTS.intersection(rel.parts[1:-1]):
            continue
        if folder not in ALLOWED:
            yield rel, 0, "-", f"folder '{folder}' is not in tools/check_layers.py's table"
            continue
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            target = m.group(1)
            if target == folder or target in ALLOWED[folder]:
                continue
            if target not in ALLOWED and target not in FREE_FOLDERS:
                continue  # not one of ours (e.g. a third-party "CLI/..." path)
            yield rel, number, target, f"{folder}/ may include only {sorted(ALLOWED[folder] | {folder})}"


def main():
    parser = argparse.ArgumentParser(description="Checks that include edges between folders point one way.")
    parser.add_argument("--root", default=str(pathlib.Path(__file__).resolve().parent.parent),
                        help="the source tree (default: this checkout)")
    args = parser.parse_args()
    root = pathlib.Path(args.root)
    if not root.is_dir():
        print(f"check_layers: --root {root}: not a directory", file=sys.stderr)
        return 2
    bad = list(forbidden_edges(root))
    for rel, number, target, why in bad:
        print(f"{rel}:{number}: includes {target}/: {why}")
    if bad:
        print(f"check_layers: {len(bad)} forbidden include edge(s)", file=sys.stderr)
        return 1
    print(f"check_layers: every include edge between {len(ALLOWED)} folders points one way")
    return 0


if __name__ == "__main__":
    sys.exit(main())
