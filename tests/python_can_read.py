"""Reads a candump -L log with python-can's CanutilsLogReader (the system python-can) and
prints one line per message, for tests/python_can_interop_test.cpp to compare:
  <timestamp_us> <id hex> <ext 0|1> <remote 0|1> <error 0|1> <dlc> <data hex or -> <rx 0|1>
Exit 2 with a one-line reason when python-can is missing."""
import sys

try:
    import can
except ImportError as e:
    print(f"python_can_read: python-can not importable: {e}", file=sys.stderr)
    sys.exit(2)

if len(sys.argv) != 2:
    print("usage: python_can_read.py LOG", file=sys.stderr)
    sys.exit(2)

for msg in can.CanutilsLogReader(sys.argv[1]):
    data = bytes(msg.data).hex().upper() if msg.data else "-"
    print(round(msg.timestamp * 1e6), format(msg.arbitration_id, "X"), int(msg.is_extended_id),
          int(msg.is_remote_frame), int(msg.is_error_frame), msg.dlc, data, int(msg.is_rx))
