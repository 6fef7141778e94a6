#!/usr/bin/env python3
"""Send rhythm InputSample datagrams: a point moving on a circle, like a mouse demonstration.

Standard library only (socket, struct), so it doubles as a reference feeder for
docs/PROTOCOL.md. Examples:

    python3 docs/examples/send_input.py 127.0.0.1:7300                # 100 Hz until Ctrl-C
    python3 docs/examples/send_input.py 127.0.0.1:7300 --count 500 --freq 1.5
    python3 docs/examples/send_input.py --stdout 5 > five.bin          # 5 datagrams, 96 bytes each
"""

import argparse
import math
import socket
import struct
import sys
import time

MAGIC = b"RHYM"
VERSION = 1
KIND_INPUT_SAMPLE = 1
MAX_CHANNELS = 8

# Header: magic, version, kind, flags, payload length (docs/PROTOCOL.md, "Header").
HEADER = struct.Struct("<4sHHHH")
# InputSample payload: device, channel_count, valid_mask, sequence, time_ns, 8 channels.
PAYLOAD = struct.Struct("<HBBQQ8d")
assert HEADER.size == 12 and PAYLOAD.size == 84


def input_sample(device, sequence, time_ns, values):
    """Encode one InputSample datagram (96 bytes) whose channels are all valid."""
    count = len(values)
    if count > MAX_CHANNELS:
        raise ValueError(f"at most {MAX_CHANNELS} channels, got {count}")
    if not all(math.isfinite(v) for v in values):
        raise ValueError("channel values must be finite")
    channels = list(values) + [0.0] * (MAX_CHANNELS - count)  # unused slots must be zero
    valid_mask = (1 << count) - 1
    header = HEADER.pack(MAGIC, VERSION, KIND_INPUT_SAMPLE, 0, PAYLOAD.size)
    return header + PAYLOAD.pack(device, count, valid_mask, sequence, time_ns, *channels)


def circle(sequence, rate, freq, radius):
    """The point on the circle for sample number `sequence` (starting at 1)."""
    t = (sequence - 1) / rate
    phase = 2.0 * math.pi * freq * t
    return [radius * math.cos(phase), radius * math.sin(phase)]


def parse_address(text):
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit():
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}")
    return host.strip("[]"), int(port)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("address", nargs="?", type=parse_address, help="daemon input HOST:PORT")
    parser.add_argument("--stdout", type=int, metavar="N",
                        help="write N datagrams to standard output instead of sending them")
    parser.add_argument("--count", type=int, help="stop after this many samples (default: never)")
    parser.add_argument("--rate", type=float, default=100.0, help="samples per second (100)")
    parser.add_argument("--freq", type=float, default=1.0, help="circle frequency in Hz (1)")
    parser.add_argument("--radius", type=float, default=0.5, help="circle radius (0.5)")
    parser.add_argument("--device", type=int, default=1, help="device id (1)")
    args = parser.parse_args()

    if args.stdout is not None:
        # Device time is the nominal sample time, so the output is reproducible.
        for seq in range(1, args.stdout + 1):
            time_ns = round((seq - 1) * 1e9 / args.rate)
            values = circle(seq, args.rate, args.freq, args.radius)
            sys.stdout.buffer.write(input_sample(args.device, seq, time_ns, values))
        sys.stdout.buffer.flush()
        return
    if args.address is None:
        parser.error("give HOST:PORT to send to, or --stdout N")

    family = socket.AF_INET6 if ":" in args.address[0] else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_DGRAM)
    period = 1.0 / args.rate
    start = time.monotonic()
    seq = 1
    try:
        while args.count is None or seq <= args.count:
            deadline = start + (seq - 1) * period  # absolute deadlines: no drift
            delay = deadline - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            values = circle(seq, args.rate, args.freq, args.radius)
            sock.sendto(input_sample(args.device, seq, time.monotonic_ns(), values), args.address)
            seq += 1
    except KeyboardInterrupt:
        pass
    print(f"sent {seq - 1} samples to {args.address[0]}:{args.address[1]}", file=sys.stderr)


if __name__ == "__main__":
    main()
