#!/usr/bin/python3
"""The host side of an slcan line, played by python-can's slcan interface (Debian
python3-can): opens the adapter at 500 kbit/s, asks its version and serial number, sends 40
frames (standard, extended and remote, 0..8 bytes, seeded) and checks each answer: the
adapter under test (link/tests/slcan_test.cpp) answers a frame with id + 1 and its data
reversed. Prints what it found; exits 1 on the first wrong answer, 2 on a missing one."""
import random
import sys

import can

port = sys.argv[1]
bus = can.interface.Bus(interface="slcan", channel=port, bitrate=500000, sleep_after_open=0)
try:
    hw, sw = bus.get_version(timeout=10)
    serial = bus.get_serial_number(timeout=10)
    print(f"version {hw} {sw} serial {serial}", flush=True)
    rng = random.Random(27)
    ok = 0
    for i in range(40):
        extended = rng.random() < 0.4
        remote = rng.random() < 0.15
        ident = rng.randrange(1 << 29 if extended else 1 << 11)
        dlc = rng.randrange(9)
        data = [] if remote else [rng.randrange(256) for _ in range(dlc)]
        bus.send(can.Message(arbitration_id=ident, is_extended_id=extended,
                             is_remote_frame=remote, dlc=dlc, data=data))
        # Answers to version/serial and the adapter's z/Z acknowledgements are not frames.
        answer = None
        while answer is None:
            answer = bus.recv(timeout=10)
            if answer is None:
                print(f"frame {i}: no answer", flush=True)
                sys.exit(2)
        want_id = (ident + 1) & ((1 << 29) - 1 if extended else (1 << 11) - 1)
        good = (answer.arbitration_id == want_id and answer.is_extended_id == extended
                and answer.is_remote_frame == remote and answer.dlc == dlc
                and list(answer.data) == list(reversed(data)))
        if not good:
            print(f"frame {i}: sent {ident:x} {data} remote={remote}, got {answer}", flush=True)
            sys.exit(1)
        ok += 1
    print(f"ALL ANSWERS OK {ok}", flush=True)
finally:
    bus.shutdown()
