"""A client of the Foxglove WebSocket protocol (the ws-protocol specification, v1), written from
the specification with the `websockets` package, independently of rhythm and of Foxglove's code.

Connects to URL with the v1 subprotocol under its current name, `foxglove.sdk.v1` (the SDK's
server speaks the specification's `foxglove.websocket.v1` messages under that name), reads
`serverInfo` and `advertise`, subscribes to every channel and receives binary Message Data
frames (opcode 0x01: subscription id u32 LE, log time u64 LE, payload) until it has a valid
message on each of the required topics. Exit status 0: all arrived within the timeout.
With HOLD_S, it goes on reading (and validating) for that long afterwards, as a viewer would.
Usage: python live_client.py URL [TIMEOUT_S [HOLD_S]]
"""

import asyncio
import json
import struct
import sys

import jsonschema
import websockets

REQUIRED = {"/rhythm/learner", "/rhythm/joint_states", "/rhythm/joint_commands", "/tf",
            "/rhythm/target_hands", "/robot_description"}


async def run(url, hold):
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1", ws.subprotocol
        channels = {}
        info = None
        while not REQUIRED <= {c["topic"] for c in channels.values()}:
            frame = json.loads(await ws.recv())
            if frame["op"] == "serverInfo":
                info = frame
            elif frame["op"] == "advertise":
                for c in frame["channels"]:
                    channels[c["id"]] = c
        assert info is not None, "no serverInfo before the advertisements"
        subscriptions = {}
        for sub_id, (channel_id, c) in enumerate(sorted(channels.items()), start=1):
            subscriptions[sub_id] = c
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": s, "channelId": c["id"]} for s, c in subscriptions.items()]}))
        validators = {c["topic"]: jsonschema.Draft202012Validator(json.loads(c["schema"]))
                      for c in channels.values() if c["encoding"] == "json"}
        seen = {}
        last_time = {}
        loop = asyncio.get_running_loop()
        until = None
        while until is None or loop.time() < until:
            if until is None and REQUIRED <= set(seen):
                until = loop.time() + hold
            try:
                frame = await ws.recv()
            except websockets.ConnectionClosed:
                if until is not None:
                    break
                raise
            if isinstance(frame, str):
                continue
            assert frame[0] == 0x01, f"opcode {frame[0]}"
            sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
            c = subscriptions[sub_id]
            value = json.loads(frame[13:])
            validators[c["topic"]].validate(value)
            assert log_time >= last_time.get(c["topic"], 0), "time went backwards"
            last_time[c["topic"]] = log_time
            seen[c["topic"]] = seen.get(c["topic"], 0) + 1
        print(f"{url}: {info['name']}: {sum(seen.values())} messages on {len(seen)} channels")


def main():
    url = sys.argv[1]
    timeout = float(sys.argv[2]) if len(sys.argv) > 2 else 60.0
    hold = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
    asyncio.run(asyncio.wait_for(run(url, hold), timeout + hold))


if __name__ == "__main__":
    main()
