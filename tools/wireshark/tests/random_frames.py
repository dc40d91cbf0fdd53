#!/usr/bin/python3
"""random_frames.py --count N --seed S --out LOG: a candump -L log of N seeded random
frames in the rig's id range, for holding the decoders to candecode beyond the frames a
run sends: random ids (every code, direction and node, the free codes and node 0 too),
lengths 0..8 and bytes; for most of them the last byte is made the correct CRC-8, so that
the checks behind the CRC (field ranges, enumerations, segment rules) are reached.

--fd: a third of the frames are CAN FD frames (`id##1 data`, PROTOCOL.md §15): SegmentData
of every CAN FD length up to 64, the other types mostly at their classic length (which an FD
frame keeps) and sometimes longer than 8 bytes (wrong-length for all but SegmentData).
"""
import argparse
import random


def crc8(can_id, data):
    """CRC-8/AUTOSAR over the id's two bytes and data[0 .. len-2] (PROTOCOL.md §1)."""
    s = 0xFF
    for b in [(can_id >> 8) & 0x07, can_id & 0xFF] + list(data[:-1]):
        s ^= b
        for _ in range(8):
            s = ((s << 1) ^ 0x2F) & 0xFF if s & 0x80 else (s << 1) & 0xFF
    return s ^ 0xFF


# The data lengths of a CAN FD frame (ISO 11898-1:2015).
FD_LENGTHS = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    ap.add_argument("--fd", action="store_true", help="CAN FD frames among them (PROTOCOL.md §15)")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    # code -> (lengths, directions) of PROTOCOL.md §2.1 and §12; mostly kept, so that
    # most frames get past the id and length checks to the field checks.
    shape = {0x00: ([4], [0, 1]), 0x01: ([5], [0]), 0x02: ([6], [1]), 0x04: ([8], [0, 1]),
             0x08: ([8], [0]), 0x09: ([4], [1]), 0x0A: ([8], [1]), 0x0B: ([8], [1]),
             0x10: ([6], [0, 1]), 0x18: ([8, 8, 8, 4], [0, 1]), 0x03: ([8], [0, 1]),
             0x1F: ([2, 3, 5, 8, 8, 8], [0, 1])}
    with open(a.out, "w") as f:
        for i in range(a.count):
            code = rng.choice(sorted(shape)) if rng.random() < 0.9 else rng.randrange(32)
            lengths, dirs = shape.get(code, ([rng.randrange(9)], [0, 1]))
            direction = rng.choice(dirs) if rng.random() < 0.9 else rng.randrange(2)
            node = rng.randrange(1, 16) if rng.random() < 0.97 else 0
            can_id = code << 5 | direction << 4 | node
            length = rng.choice(lengths) if rng.random() < 0.9 else rng.randrange(9)
            fd = a.fd and rng.random() < 1 / 3
            if fd and (code == 0x1F or rng.random() < 0.15):
                length = rng.choice(FD_LENGTHS[2:] if code == 0x1F else FD_LENGTHS[9:])
            data = bytearray(rng.randrange(256) for _ in range(length))
            if length and rng.random() < 0.85:
                data[-1] = crc8(can_id, data)
            sep = "##" + rng.choice("1100230") if fd else "#"  # the flags digit: BRS 1, ESI 2
            f.write(f"(1700000000.{i:06d}) vcan0 {can_id:03X}{sep}{data.hex().upper()}\n")
    assert crc8(0x103, bytes.fromhex("A9D2D4FFFFFF0329")) == 0x29  # PROTOCOL.md §3.3's example


if __name__ == "__main__":
    main()
