#!/usr/bin/python3
"""Holds the ecosystem decoders to the reference decoder, frame by frame.

  compare_decoders.py tshark --log LOG --candecode BIN --lua tools/wireshark/rig.lua
  compare_decoders.py dbc    --log LOG --candecode BIN --dbc link/rig.dbc

The oracle is `candecode --json` (the rig's own codec, link/messages.cpp, and
PROTOCOL.md). `tshark`: runs Wireshark's tshark with the Lua dissector on the candump -L
log and checks that every frame has exactly the rig.* fields candecode gives it, with the
same values, and the Info column is candecode's line (PROTOCOL.md §7); a frame outside the
rig's range must not be claimed. Repeats (retransmissions) must be marked where candecode
marks them, and with --key-file each Auth frame's MAC check (ok, BAD, no frame before it)
must be candecode's. `dbc`: loads the DBC with canmatrix and decodes every
well-formed single-frame message of the log; the message found for the id must be named
after the frame's type, direction and node, and every signal must equal candecode's field
of the same name, every field of the message having its signal.

--expect-types a,b,...: each of these types must occur in the log (so a log that lacks
them cannot pass by having nothing to compare). --expect-fd (tshark): every frame must be
read as a CAN FD frame (Wireshark's canfd dissector), as on a --fd run's cable. Exit 0 when all holds; otherwise each
disagreement is printed (at most 20) and the exit status is 1.
"""
import argparse
import json
import logging
import os
import shutil
import subprocess
import sys
import tempfile

# Fields candecode gives that a DBC signal cannot: they come from the id (the DBC message
# itself), or are computed rather than carried.
DBC_FROM_ID_OR_COMPUTED = {"code", "prio", "type", "dir", "node", "crc_calc", "far", "error"}
DBC_TYPES = {"ack", "cancel", "cancel-confirm", "block-ack", "auth", "action-assign", "action-request",
             "exec-report", "resync-state", "heartbeat"}


def candecode_records(candecode, log, key_file):
    key = ["--auth-key-file", key_file] if key_file else []
    run = subprocess.run([candecode, "--json"] + key + [log], capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"compare: candecode --json {log} exited {run.returncode}: {run.stderr.strip()}")
    return [json.loads(line) for line in run.stdout.splitlines()]


def same(expected, shown):
    """candecode's JSON value against tshark's -T fields text of the same field."""
    if isinstance(expected, bool):
        return shown == ("1" if expected else "0")
    if isinstance(expected, int):
        try:
            return int(shown, 0) == expected
        except ValueError:
            return False
    return shown == expected


class Report:
    def __init__(self):
        self.problems = []

    def add(self, what):
        self.problems.append(what)

    def finish(self, summary):
        for p in self.problems[:20]:
            print(p)
        if len(self.problems) > 20:
            print(f"... and {len(self.problems) - 20} more")
        print(("FAIL: " if self.problems else "ok: ") + summary)
        return 1 if self.problems else 0


def check_types(records, expect, report):
    seen = {}
    for r in records:
        t = r["fields"].get("type")
        if t and "error" not in r["fields"]:
            seen[t] = seen.get(t, 0) + 1
    for t in expect:
        if t not in seen:
            report.add(f"the log has no well-formed {t} frame (--expect-types)")
    return seen


def rig_field_names(lua):
    """The dissector's rig.* fields that carry a value (not its expert-info items)."""
    run = subprocess.run(["tshark", "-G", "fields", "-X", f"lua_script:{lua}"],
                         capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"compare: tshark -G fields with {lua} exited {run.returncode}: {run.stderr.strip()}")
    names = [cols[2] for cols in (line.split("\t") for line in run.stdout.splitlines())
             if len(cols) > 4 and cols[0] == "F" and cols[4] == "rig" and cols[3] != "FT_NONE"]
    if not names:
        sys.exit(f"compare: {lua} registers no rig.* field (tshark -G fields)")
    return names


def compare_tshark(a, records, report):
    if shutil.which("tshark") is None:
        sys.exit("compare: tshark is not installed (tools/install-deps installs it)")
    names = rig_field_names(a.lua)
    key = ["-o", f"rig.key_file:{a.key_file}"] if a.key_file else []
    cmd = ["tshark", "-X", f"lua_script:{a.lua}"] + key + ["-r", a.log, "-T", "fields",
           "-E", "separator=\t", "-E", "occurrence=a", "-E", "aggregator=|",
           "-e", "frame.time_epoch", "-e", "frame.protocols", "-e", "_ws.col.Info"]
    for n in names:
        cmd += ["-e", n]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"compare: tshark exited {run.returncode}: {run.stderr.strip()}")
    rows = run.stdout.split("\n")
    if rows and rows[-1] == "":
        rows.pop()
    if len(rows) != len(records):
        report.add(f"tshark shows {len(rows)} frames, candecode {len(records)}")
    for n, (row, rec) in enumerate(zip(rows, records), 1):
        cols = row.split("\t")
        where = f"frame {n} ({rec['line']})"
        if len(cols) != 3 + len(names):
            report.add(f"{where}: tshark gave {len(cols)} columns, not {3 + len(names)}")
            continue
        if abs(float(cols[0]) - float(rec["time"])) > 5e-7:
            report.add(f"{where}: time {cols[0]} in tshark, {rec['time']} in candecode")
        shown = {name[len("rig."):]: v for name, v in zip(names, cols[3:]) if v != ""}
        want = rec["fields"]
        repeat = shown.pop("repeat", "0") == "1"
        if repeat != rec["repeat"]:
            report.add(f"{where}: a repeat in {'tshark' if repeat else 'candecode'} only")
        mac = shown.pop("auth.mac_check", None)
        if mac != rec.get("mac"):
            report.add(f"{where}: MAC check {mac!r} in tshark, {rec.get('mac')!r} in candecode")
        protocols = cols[1].split(":")
        if a.expect_fd and "canfd" not in protocols:
            report.add(f"{where}: not a CAN FD frame in tshark (protocols {cols[1]}; --expect-fd)")
        claimed = "rig" in protocols
        if not want:
            if claimed or shown:
                report.add(f"{where}: not a rig frame, but the dissector decoded it: {shown}")
            continue
        if not claimed:
            report.add(f"{where}: the dissector did not decode it (protocols {cols[1]})")
            continue
        for k in sorted(set(want) | set(shown)):
            if k not in shown:
                report.add(f"{where}: rig.{k} missing in tshark (candecode: {want[k]!r})")
            elif k not in want:
                report.add(f"{where}: rig.{k}={shown[k]!r} in tshark, candecode has no {k}")
            elif not same(want[k], shown[k]):
                report.add(f"{where}: rig.{k}={shown[k]!r} in tshark, {want[k]!r} in candecode")
        if cols[2] != rec["line"] + (" (repeat)" if rec["repeat"] else "") + (f" [mac {mac}]" if mac else ""):
            report.add(f"{where}: Info column {cols[2]!r}")
    return len(rows)


def dbc_message_name(fields):
    return f"{fields['type']}_{fields['dir']}_n{fields['node']}".replace("-", "_")


def compare_dbc(a, records, report):
    # canmatrix warns on import about the formats Debian's package leaves out (xls, arxml ...)
    logging.getLogger("canmatrix").setLevel(logging.ERROR)
    try:
        import canmatrix.formats  # Debian python3-canmatrix
    except ImportError:
        sys.exit("compare: canmatrix is not installed (tools/install-deps installs python3-canmatrix)")
    matrices = canmatrix.formats.loadp(a.dbc)
    if len(matrices) != 1:
        sys.exit(f"compare: {a.dbc} holds {len(matrices)} matrices, not one")
    db = next(iter(matrices.values()))
    decoded = 0
    for n, rec in enumerate(records, 1):
        fields = rec["fields"]
        if fields.get("type") not in DBC_TYPES or "error" in fields:
            continue
        where = f"frame {n} ({rec['line']})"
        can_id, data = int(rec["id"], 16), bytes.fromhex(rec["data"])
        frame = db.frame_by_id(canmatrix.ArbitrationId(can_id))
        if frame is None:
            report.add(f"{where}: no message with id {can_id:#05x} in {a.dbc}")
            continue
        if frame.name != dbc_message_name(fields):
            report.add(f"{where}: id {can_id:#05x} is {frame.name} in {a.dbc}, not {dbc_message_name(fields)}")
        if frame.size != len(data):
            report.add(f"{where}: {frame.name} is {frame.size} bytes in {a.dbc}, the frame {len(data)}")
            continue
        signals = frame.decode(data)
        decoded += 1
        # A signal is named as candecode's field, '.' written '_' (DBC names are identifiers).
        key_of = {k.replace(".", "_"): k for k in fields}
        got = {key_of.get(name, name): value for name, value in signals.items()}
        for key in sorted(set(got) | (set(fields) - DBC_FROM_ID_OR_COMPUTED)):
            if key not in got:
                report.add(f"{where}: {frame.name} has no signal for {key} (candecode: {fields[key]!r})")
                continue
            if key not in fields:
                report.add(f"{where}: signal {key} of {frame.name} is not a field of candecode's")
                continue
            if not dbc_value_matches(got[key], fields[key]):
                report.add(f"{where}: signal {key} of {frame.name} = {shown_dbc(got[key])}, "
                           f"candecode {fields[key]!r}")
    return decoded


def dbc_value_matches(sig, expected):
    if isinstance(expected, str) and isinstance(sig.named_value, str):
        return sig.named_value == expected
    raw = int(sig.raw_value)
    if isinstance(expected, str):  # bytes as hex: a little-endian signal of their length
        return raw.to_bytes(len(expected) // 2, "little").hex() == expected
    return raw == int(expected) and float(sig.phys_value) == float(int(expected))


def shown_dbc(sig):
    return f"raw {sig.raw_value} named {sig.named_value!r}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["tshark", "dbc"])
    ap.add_argument("--log", required=True, help="a candump -L log")
    ap.add_argument("--candecode", required=True, help="the candecode binary")
    ap.add_argument("--lua", help="the dissector (tshark)")
    ap.add_argument("--dbc", help="the DBC file (dbc)")
    ap.add_argument("--expect-types", default="", help="types that must occur, comma-separated")
    ap.add_argument("--expect-fd", action="store_true",
                    help="tshark: every frame of the log must be a CAN FD frame (a --fd run, PROTOCOL.md §15)")
    ap.add_argument("--key-file", help="the link's key: Auth frames are checked (candecode --auth-key-file, "
                                       "tshark -o rig.key_file:)")
    a = ap.parse_args()
    if (a.what == "tshark") != (a.lua is not None) or (a.what == "dbc") != (a.dbc is not None):
        ap.error("tshark takes --lua, dbc takes --dbc")
    tmp = tempfile.TemporaryDirectory()
    if a.key_file:  # candecode takes only a key file of mode 0600, which git does not keep
        shutil.copy(a.key_file, os.path.join(tmp.name, "link.key"))
        a.key_file = os.path.join(tmp.name, "link.key")
        os.chmod(a.key_file, 0o600)
    records = candecode_records(a.candecode, a.log, a.key_file)
    report = Report()
    if not records:
        report.add(f"{a.log} holds no frame")
    seen = check_types(records, [t for t in a.expect_types.split(",") if t], report)
    if a.what == "tshark":
        n = compare_tshark(a, records, report)
        summary = f"tshark + {a.lua} on {n} frames agrees with candecode"
    else:
        n = compare_dbc(a, records, report)
        summary = f"{a.dbc} decodes {n} single-frame messages as candecode does"
    types = ", ".join(f"{t} {c}" for t, c in sorted(seen.items()))
    return report.finish(f"{summary} (well-formed frames by type: {types})")


if __name__ == "__main__":
    sys.exit(main())
