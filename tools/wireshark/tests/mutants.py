#!/usr/bin/python3
"""The comparison must catch a wrong decoder: each mutant below is a copy of the
dissector or of the DBC with one plausible mistake, and compare_decoders.py must fail on
it with a disagreement (exit 1), where it passes on the real file.

  mutants.py tshark|tshark-mac|tshark-fd|dbc --log LOG --candecode BIN --file tools/wireshark/rig.lua|link/rig.dbc
"""
import argparse
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))

# (what, text in the file, its replacement)
MUTANTS = {
    "tshark": [
        ("action id one bit short", "bit32.band(w, 0x7FF)", "bit32.band(w, 0x3FF)"),
        ("another CRC polynomial", "bit32.lshift(c, 1), 0x2F)", "bit32.lshift(c, 1), 0x2D)"),
        ("E and W swapped", 'local HEADINGS = { [0] = "N", "E", "S", "W" }',
         'local HEADINGS = { [0] = "N", "W", "S", "E" }'),
        ("a cancel of 0 actions accepted", "if first >= ACTION_ID_MODULUS or count == 0 then",
         "if first >= ACTION_ID_MODULUS then"),
        ("repeats not marked", "if not NO_REPEATS[t.name] and is_repeat(pinfo, id, tvb) then",
         "if false and is_repeat(pinfo, id, tvb) then"),
        ("ResyncState displacement 12 bits", "signed(bit32.band(w, 0x1FFF), 13)",
         "signed(bit32.band(w, 0x0FFF), 12)"),
    ],
    # with --key-file: the MAC check. (Not among them: mistakes in unwrapping a counter past
    # 64 or in telling the ack stream from the sequenced one; a demo run's streams stay below
    # 64 frames, where those give the same values. candecode_test's ChecksAuthFramesWithTheKey
    # holds candecode to the wrap.)
    "tshark-mac": [
        ("epochs in the wrong order", "for _, e in ipairs({ planner_epoch, host_epoch }) do",
         "for _, e in ipairs({ host_epoch, planner_epoch }) do"),
        ("the MAC over the crc8 byte too", "== 0x1F and #data or #data - 1",
         "== 0x1F and #data or #data"),
        ("no counter in the MAC", "for i = 0, 6 do msg[#msg + 1] = math.floor(counter / 2 ^ (8 * i)) % 256 end",
         "for _ = 0, 6 do msg[#msg + 1] = 0 end"),
        ("one SipHash round short", "  round(); round(); round(); round()\n", "  round(); round(); round()\n"),
    ],
    # on a log with CAN FD frames (random_frames.py --fd): the length rules of §15
    "tshark-fd": [
        ("SegmentData above 8 bytes refused on CAN FD",
         'if len > 8 and not (fd and fd_len_ok(len) and len <= 64 and t.name == "segment-data") then',
         "if len > 8 then"),
        ("a CAN FD frame told by its BRS flag (an FD frame without bit-rate switch is FD too)",
         "classify(id, tvb, len, canfd_brs() ~= nil)", "classify(id, tvb, len, flag(canfd_brs))"),
    ],
    "dbc": [
        ("ExecReport displacement unsigned", " SG_ disp_cm : 40|15@1- ", " SG_ disp_cm : 40|15@1+ "),
        ("ActionAssign y one byte late", " SG_ y : 40|16@1+ ", " SG_ y : 48|16@1+ "),
        ("heartbeat status names shifted", ' hb_status 0 "starting" 1 "ready"', ' hb_status 0 "ready" 1 "starting"'),
        ("ActionRequest without its free slots", ' SG_ req_free : 16|8@1+ (1,0) [0|255] "" planner\n', ""),
    ],
}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=sorted(MUTANTS))
    ap.add_argument("--log", required=True)
    ap.add_argument("--candecode", required=True)
    ap.add_argument("--file", required=True, help="the real dissector or DBC")
    ap.add_argument("--key-file", help="tshark-mac: the log's key")
    a = ap.parse_args()
    original = open(a.file).read()
    option = "--dbc" if a.what == "dbc" else "--lua"
    compare = [sys.executable, os.path.join(HERE, "compare_decoders.py"), a.what.split("-")[0],
               "--log", a.log, "--candecode", a.candecode]
    if a.key_file:
        compare += ["--key-file", a.key_file]
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        for what, old, new in MUTANTS[a.what]:
            if old not in original:
                failures.append(f"mutant '{what}': its text is not in {a.file} (update mutants.py)")
                continue
            path = os.path.join(tmp, os.path.basename(a.file))
            with open(path, "w") as f:
                f.write(original.replace(old, new))
            run = subprocess.run(compare + [option, path], capture_output=True, text=True)
            last = run.stdout.strip().splitlines()[-1:] or [run.stderr.strip()]
            if run.returncode != 1 or not last[0].startswith("FAIL"):
                failures.append(f"mutant '{what}' was not caught (exit {run.returncode}): {last[0]}")
            else:
                print(f"caught: {what}: {run.stdout.splitlines()[0]}")
    for f in failures:
        print(f)
    print(f"{'FAIL' if failures else 'ok'}: {len(MUTANTS[a.what]) - len(failures)} of "
          f"{len(MUTANTS[a.what])} mutants of {a.file} caught")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
