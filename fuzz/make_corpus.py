#!/usr/bin/env python3
"""make_corpus: writes fuzz/corpus/<target>/ seeds from real inputs in the tree.

Sources: maps/*.map, the link/PROTOCOL.md session transcript (the candump log that
LinkSession.TranscriptMatchesProtocolMd produces), firmware_sim/examples/*.overlay,
planning_host/learn/worlds/*.world, planning_host/learn/domains/*.pddl, the history-map and journal formats of their headers
and unit tests, and a valid core-memory image. Deterministic: run it again and nothing
changes. Usage: fuzz/make_corpus.py   (from anywhere)
"""
import pathlib, re, struct

top = pathlib.Path(__file__).resolve().parent.parent
corpus = top / "fuzz" / "corpus"

def put(target, name, data):
    d = corpus / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())

# The candump transcript of PROTOCOL.md §8 (id#data pairs), and line 150's example.
proto = (top / "link" / "PROTOCOL.md").read_text()
frames = re.findall(r"^\((\d+\.\d+)\) ([0-9A-F]{3})#([0-9A-F]*)", proto, re.M)
frames.append(("0.000000", "103", "A9D2D4FFFFFF0329"))
log = "".join(f"({t}) vcan0 {i}#{d}\n" for t, i, d in frames)
put("candump", "protocol_transcript.log", log)
put("candump", "kinds.log",
    "(1700000000.123456) vcan0 123#DEADBEEF\n(1700000000.123456) vcan0 1234ABCD#00\n"
    "(1700000000.123456) vcan0 123#R\n(1700000000.123456) vcan0 123#R5\n"
    "(1700000000.123456) vcan0 20000080#0000000000000000\n"
    "(1700000000.123456) vcan0 123#DEADBEEF T\n(1.5) can1 7FF#0102030405060708 R\n\n")

# decode_frame: [flags][id lo][id hi][len][data...]; flags 0 keeps the real CRC.
for n, (_, i, d) in enumerate(frames):
    data = bytes.fromhex(d)
    idv = int(i, 16)
    put("decode_frame", f"protocol_{n}", bytes([0, idv & 0xFF, idv >> 8, len(data)]) + data)
    put("decode_frame", f"protocol_{n}_crcfix", bytes([8, idv & 0xFF, idv >> 8, len(data)]) + data)

# session: op bytes (see fuzz_session.cpp): time, sends, deliveries both ways, faults.
handshake = bytes([0, 10]) + bytes([2, 0x82] * 6)
put("session", "handshake_and_assign", handshake + bytes([10, 0, 10, 2, 0x82, 2, 0x82, 0, 40]))
put("session", "both_ways", handshake + bytes([10, 12, 2, 0x82, 0, 30, 2, 0x82, 12, 10, 5, 2, 0x82, 0, 100]))
put("session", "faults", handshake + bytes([10, 10, 10, 6, 7, 8, 1, 5, 0, 7, 9, 0, 0x23, 0x01, 3, 1, 2, 3, 14, 10, 2, 0, 50, 0x8E, 15, 12, 0, 9, 15, 2, 0x82]))
# session_auth: the same ops on a keyed link, and the attacker's (0x70 | what, see
# fuzz_session_auth.cpp): a forged Auth after each genuine one, a forged frame between a
# frame and its Auth frame, a forged restart, a forged sequenced frame, replays.
for name, ops in [("forged_auth_after_genuine", [0x70, 2, 0x78, 0x82] * 8),
                  ("forged_between", [10, 0x72, 1, 2, 2, 2, 0x82, 0x82] * 4),
                  ("forged_restart", [0x75, 0, 0, 0x7D, 0, 0, 10, 2, 2, 0x82, 0x82]),
                  ("forged_sequenced_and_replay", [10, 2, 2, 0x76, 3, 0, 0x77, 0, 0x7F, 1, 0x82, 0x82, 0, 90])]:
    put("session_auth", name, handshake * 3 + bytes(ops))

# reassembly: [n][segments...][message]
start = bytes([0x80 | 0x40, 3]) + struct.pack("<HH", 0, 0xFFFF)
put("reassembly", "empty_start", bytes([1]) + start + b"hello, planner")
put("reassembly", "two_segments", bytes([2, 0x80, 1]) + struct.pack("<HH", 5, 0) + bytes([0x41, 4]) + b"abcde" + b"x" * 40)

for m in sorted((top / "maps").glob("*.map")):
    put("route_map", m.name, m.read_bytes())
put("route_map", "small.map", "; comment\n#####\n#.#.#\n#-+|#\n #  \n")

put("history_map", "one_finding.history",
    "; history map\nblocked 7 9 from=3,9,E along=2..4 reason=obstacle distance_m=1.400 when=2026-12-14T17:03:05Z source=exec\n")
put("history_map", "operator.history", "blocked 12 3 from=12,0,S along=0..0 reason=obstacle distance_m=0.000 when=t source=operator\r\n")

put("journal", "question.journal",
    "rig-plan-journal 1\nstart 3,3,S 15,9,E\nrequest 8\nreport 1 ok 3 9 S 0\nreport 2 ok 3 9 E 0\n"
    "report 3 obstacle 3 9 E 1.42\nquestion 1 wide-estimate: 5,9,E 6,9,E 7,9,E give-up\noperator answer 1 5,9,E\n")
put("journal", "run.journal",
    "rig-plan-journal 1\nstart 3,3,S 15,9,E\n"
    "history blocked 7 9 from=3,9,E along=2..4 reason=obstacle distance_m=1.4 when=x source=exec\n"
    "request 8\nreport 3 obstacle 3 9 E 1.25\nreport 4 ok 9 9 E 0\ncancelled 4\nrequest 2\n")
# operator_command: [0|1: the §3.1 failure reported, a question open][command lines].
put("operator_command", "every_command", "\x00status\npause\nresume\nblock 9,9\nunblock 9,9\ngoal 3,15,N\n"
    "criterion euclidean\nrule remove turn-around\nrule restore turn-around\ncancel\nmode stream\nanswer 1 retry\n")
put("operator_command", "question_answers", "\x01answer 1 4,9,E\nanswer 2 5,9,E\ngoal 3,15,S\ncancel\n"
    "block 9,9\nanswer 1 5,9,E\nanswer 1 5,9,E\n")
put("operator_command", "give_up", "\x01pause\nanswer 1 give-up\nresume\nblock 9,9\ngoal 3,15,N\n")
put("operator_command", "bad_input", "\x00block 9\ngoal 1,2\nanswer 0 x\nrule drop a\n  pause  \nBLOCK 9,9\nblock 99999999999,1\n"
    "criterion nope\nmode fast\n\n\tstatus\n")
put("operator_command", "unreachable", "\x00block 14,9\nblock 15,8\nblock 15,10\nanswer 1 retry\nanswer 2 clear=14,9\n")
# truth_file: the robot's truth file (firmware_sim/truth_file.hpp): pose, then world edits.
put("truth_file", "pose_only", "12.345 1.5000 -4.5000 -1.5708 pose\n")
put("truth_file", "world", "12.345 1.5000 -4.5000 -1.5708 pose\nworld 4\nworld vanish 3 12\nworld route 4 15\n"
    "world obstacle 7 9 0.3\nworld obstacle 11.25 3.5 0.2\n")
put("truth_file", "malformed", "x y pose\nworld obstacle 1 1 0.3\nworld 2\nworld obstacle 1 1\nworld teleport 1 1\n"
    "world 3\nworld vanish 1e999 2\nworld route -0 -0\n")
put("journal", "torn.journal", "rig-plan-journal 1\nstart 3,3,S 15,9,E\nrequest 8\nrepo")

# core_memory: byte 0 odd = stamp a valid header and checksum over the rest (224 bytes).
image = struct.pack("<IHHI", 0x43474952, 1, 224, 5) + struct.pack("<ii", 3, 9) + bytes([1, 1, 1, 0]) \
    + struct.pack("<HH", 17, 0) + struct.pack("<ii", 3, 3)
image = image.ljust(224, b"\0")
put("core_memory", "running_stamped", b"\x01" + image)
put("core_memory", "raw_unstamped", b"\x00" + image)

for o in sorted((top / "firmware_sim" / "examples").glob("*.overlay")):
    put("world_overlay", o.name, o.read_bytes())
put("world_overlay", "commands.overlay",
    "block 1 1\nunblock 1 1\nvanish 2 0\nrestore 2 0\nroute 1 3\nobstacle 2.5 3.5 0.2\nstatus\n# c\nclear\n")

for w in sorted((top / "planning_host" / "learn" / "worlds").glob("*.world")):
    put("learn_world", w.name, w.read_bytes())

# PDDL: each domain of planning_host/learn/domains alone, and with its example problem.
ddir = top / "planning_host" / "learn" / "domains"
for dom in sorted(ddir.glob("*.pddl")):
    text = dom.read_text()
    if "(domain " not in text:
        continue
    put("pddl", dom.name, text)
    stem = "fig4" if dom.stem == "paper-blocks" else dom.stem + "-p1"
    prob = ddir / (stem + ".pddl")
    if prob.exists():
        put("pddl", dom.stem + "+" + prob.name, text + "\n;;problem\n" + prob.read_text())

# mcap: chunk size byte, schemas, channels, then messages (fuzz_mcap.cpp's layout): two
# schemas, three channels (one with metadata), messages forwards and back in time.
def text(t):
    return bytes([len(t)]) + t.encode()
mcap_head = text("") + bytes([2]) + bytes([1]) + text("s1") + text("{}") + text("s2") + text('{"type":"object"}')
mcap_head += bytes([2]) + bytes([1]) + text("/a") + bytes([1]) + text("k") + text("v")
mcap_head += bytes([2]) + text("/b") + bytes([0]) + bytes([0]) + text("/none") + bytes([0])
mcap_msgs = b"".join(bytes([c, d & 0xFF, d >> 8, 3]) + b"xyz" for c, d in [(0, 10), (1, 0x8005), (2, 300), (0, 0)])
put("mcap", "three_channels", mcap_head + mcap_msgs)
put("mcap", "one_empty_message", bytes([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]))
