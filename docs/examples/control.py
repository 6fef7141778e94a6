#!/usr/bin/env python3
"""Send one rhythm Control datagram, signed with HMAC-SHA256 if a key is given, and print the Reply.

Standard library only (socket, struct, hmac) and the header of send_input.py beside it, so it
doubles as a reference control client for docs/PROTOCOL.md. The daemon's control port is
127.0.0.1:7301, the simulator's 127.0.0.1:7400.
Examples:

    python3 docs/examples/control.py 127.0.0.1:7400 status
    python3 docs/examples/control.py 127.0.0.1:7400 reset-fault --key-file sim.key
    python3 docs/examples/control.py 127.0.0.1:7400 push 3 0.5 200
    python3 docs/examples/control.py 127.0.0.1:7301 mode replay --key 0001...1f
    python3 docs/examples/control.py 127.0.0.1:7301 modulate --omega 6.283185307179586 --g 0.25
    python3 docs/examples/control.py --stdout modulate --omega 1 > control.bin  # no sending
    python3 docs/examples/control.py --read-reply < reply.bin                    # decode one

It exits 0 on a reply `Ok`, 1 on any other reply code, 2 when no reply came (a receiver answers
nothing it refuses: a source not allowed, a bad or missing signature, a replayed counter).
"""

import argparse
import hashlib
import hmac
import math
import socket
import struct
import sys
import time

# The header and the address syntax are the feeder example's (same directory).
from send_input import HEADER, MAGIC, VERSION, parse_address

KIND_CONTROL = 4
KIND_REPLY = 5
FLAG_SIGNED = 1

# Control payload: command, mode, modulate_mask, counter, omega, r, g, push_torque,
# push_duration_ms, push_joint, name_len, name.
CONTROL = struct.Struct("<HBBQddddIBB64s")
# Reply payload: code, text_len, counter, text.
REPLY = struct.Struct("<HHQ1400s")
assert HEADER.size == 12 and CONTROL.size == 114 and REPLY.size == 1412

COMMANDS = {"mode": 1, "modulate": 2, "save": 3, "load": 4, "recognize": 5, "status": 6,
            "reset-fault": 7, "shutdown": 8, "push": 9}
MODES = {"learn": 1, "replay": 2, "hold": 3}
REPLY_CODES = ["Ok", "Rejected", "NotFound", "Unsupported", "Failed"]


def control(command, counter, key=None, mode=0, mask=0, omega=0.0, r=0.0, g=0.0,
            torque=0.0, duration_ms=0, joint=0, name=b""):
    """Encode one Control datagram: 126 bytes, or 158 with the HMAC-SHA256 tag of `key`."""
    floats = (omega, r, g, torque)
    if not all(math.isfinite(v) for v in floats):
        raise ValueError("every float must be finite")
    if len(name) > 64:
        raise ValueError("a name has at most 64 bytes")
    # Unused fields stay zero: the receiver refuses anything else.
    payload = CONTROL.pack(COMMANDS[command], mode, mask, counter, *floats, duration_ms, joint,
                           len(name), name)
    flags = FLAG_SIGNED if key is not None else 0
    datagram = HEADER.pack(MAGIC, VERSION, KIND_CONTROL, flags, CONTROL.size) + payload
    if key is not None:
        # The tag covers the header (SIGNED flag set) and the payload.
        datagram += hmac.new(key, datagram, hashlib.sha256).digest()
    return datagram


def reply(datagram):
    """Decode a Reply datagram: (code name, counter, text); raises ValueError if it is not one."""
    if len(datagram) != HEADER.size + REPLY.size:
        raise ValueError(f"a Reply has {HEADER.size + REPLY.size} bytes, got {len(datagram)}")
    magic, version, kind, flags, payload_len = HEADER.unpack_from(datagram)
    if (magic, version, kind, flags, payload_len) != (MAGIC, VERSION, KIND_REPLY, 0, REPLY.size):
        raise ValueError("not a version-1 Reply")
    code, text_len, counter, text = REPLY.unpack_from(datagram, HEADER.size)
    if code >= len(REPLY_CODES) or text_len > len(text):
        raise ValueError("invalid Reply")
    return REPLY_CODES[code], counter, text[:text_len].decode("utf-8")


def read_key(args):
    """The key: hex inline or in a file, surrounding whitespace ignored; None without."""
    text = args.key
    if args.key_file is not None:
        with open(args.key_file, encoding="ascii") as f:
            text = f.read()
    if text is None:
        return None
    key = bytes.fromhex(text.strip())
    if not 16 <= len(key) <= 256:
        raise SystemExit(f"a control key has 16 to 256 bytes, got {len(key)}")
    return key


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("words", nargs="+", metavar="HOST:PORT COMMAND ARG",
                        help="the receiver (daemon 7301, simulator 7400; not with --stdout), "
                             f"the command ({', '.join(sorted(COMMANDS))}) and its arguments "
                             "(mode: learn|replay|hold; save, load: NAME; push: JOINT TORQUE MS)")
    parser.add_argument("--omega", type=float, help="modulate: frequency (rad/s)")
    parser.add_argument("--r", type=float, help="modulate: amplitude factor")
    parser.add_argument("--g", type=float, help="modulate: anchor")
    parser.add_argument("--key", help="hex key to sign with")
    parser.add_argument("--key-file", help="file holding the hex key")
    parser.add_argument("--counter", type=int,
                        help="the counter (default: the time in µs since the UNIX epoch)")
    parser.add_argument("--timeout", type=float, default=2.0, help="seconds to wait (2)")
    parser.add_argument("--stdout", action="store_true",
                        help="write the datagram to standard output instead of sending it")
    parser.add_argument("--read-reply", action="store_true",
                        help="decode a Reply datagram from standard input and print it")
    if "--read-reply" in sys.argv[1:]:
        code, counter, text = reply(sys.stdin.buffer.read())
        print(f"{code} {counter} {text}")
        return
    args = parser.parse_args()
    words = list(args.words)
    try:
        address = None if args.stdout else parse_address(words.pop(0))
    except argparse.ArgumentTypeError as e:
        parser.error(str(e))
    if not words or words[0] not in COMMANDS:
        parser.error(f"expected a command, one of {', '.join(sorted(COMMANDS))}")
    command, a = words[0], words[1:]

    fields = {}
    if command == "mode":
        fields["mode"] = MODES[a[0]]
    elif command in ("save", "load"):
        fields["name"] = a[0].encode("utf-8")
    elif command == "push":
        fields.update(joint=int(a[0]), torque=float(a[1]), duration_ms=int(a[2]))
    elif command == "modulate":
        for bit, name in enumerate(("omega", "r", "g")):
            value = getattr(args, name)
            if value is not None:
                fields["mask"] = fields.get("mask", 0) | 1 << bit
                fields[name] = value
    counter = args.counter if args.counter is not None else time.time_ns() // 1000
    datagram = control(command, counter, read_key(args), **fields)

    if args.stdout:
        sys.stdout.buffer.write(datagram)
        return
    family = socket.AF_INET6 if ":" in address[0] else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_DGRAM)
    sock.settimeout(args.timeout)
    sock.sendto(datagram, address)
    deadline = time.monotonic() + args.timeout
    while time.monotonic() < deadline:
        try:
            data, _ = sock.recvfrom(1472)
        except (socket.timeout, ConnectionRefusedError):
            break
        try:
            code, answered, text = reply(data)
        except ValueError:
            continue
        if answered == counter:
            print(f"{code} {text}" if text else code)
            sys.exit(0 if code == "Ok" else 1)
    print("no reply (refused, or nothing listening)", file=sys.stderr)
    sys.exit(2)


if __name__ == "__main__":
    main()
