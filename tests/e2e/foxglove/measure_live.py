"""Measures what the recorder and the live Foxglove server cost in a run of `rhythm demo`: the
CPU time of the threads `rhythm-record` and `rhythm-foxglove` (from /proc, the largest of the
samples every 0.2 s while the demo runs) per tick, with CLIENTS live clients (live_client.py) reading everything.
Usage: python measure_live.py RHYTHM_BIN OUT_DIR CLIENTS [DEMO_ARGS...]
"""

import os
import re
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def thread_cpu(pid):
    """CPU seconds (user + system) per thread name of process `pid`."""
    hz = os.sysconf("SC_CLK_TCK")
    out = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        name = stat[stat.index("(") + 1:stat.rindex(")")]
        fields = stat[stat.rindex(")") + 2:].split()
        out[name] = out.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / hz
    return out


def main():
    rhythm, out_dir, clients = sys.argv[1], sys.argv[2], int(sys.argv[3])
    args = [rhythm, "demo", "--out", out_dir, "--foxglove", "127.0.0.1:0", *sys.argv[4:]]
    demo = subprocess.Popen(args, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    url = None
    for line in demo.stderr:
        if "ws://" in line:
            url = line[line.index("ws://"):].strip()
            break
    readers = [subprocess.Popen([sys.executable, os.path.join(HERE, "live_client.py"), url, "60", "600"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
               for _ in range(clients)]
    last = {}
    rest = []
    t = threading.Thread(target=lambda: rest.extend(demo.stderr), daemon=True)
    t.start()
    printed = []
    t2 = threading.Thread(target=lambda: printed.extend(demo.stdout), daemon=True)
    t2.start()
    while demo.poll() is None:
        try:
            for name, cpu in thread_cpu(demo.pid).items():
                last[name] = max(cpu, last.get(name, 0.0))
        except OSError:
            pass
        time.sleep(0.2)
    t.join()
    t2.join()
    for r in readers:
        r.kill()
    ticks = None
    for line in printed + rest:
        m = re.search(r"\((\d+) ticks", line)
        if m:
            ticks = int(m.group(1))
    record = last.get("rhythm-record", 0.0)
    live = last.get("rhythm-foxglove", 0.0)
    print(f"clients={clients} ticks={ticks} rhythm-record={record:.2f} s ({record / ticks * 1e6:.1f} µs/tick) "
          f"rhythm-foxglove={live:.2f} s ({live / ticks * 1e6:.1f} µs/tick)")


if __name__ == "__main__":
    main()
