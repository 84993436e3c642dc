#!/usr/bin/python3
"""Soak: a real muons-server on loopback under a mixed load for a bounded time.

    /usr/bin/python3 bench/soak.py build [--seconds 600] [--clients 6] [--out soak.md]

Starts build/server/muons-server on a free 127.0.0.1 port with a fresh data directory and
runs `clients` threads that mix uploads (past 8 maps the oldest goes, so the population is
steady), plans, streamed plans with a time budget, assessments, map lists, deletes,
cancellations, deadlines and bad requests, and restarts the server (SIGTERM, then the same
data directory) halfway. Calls wait for the channel (wait_for_ready), as a fleet client
would across a restart. Reports requests and status codes per
operation and the server's RSS over time; exits 1 on a status code no operation should give,
on a lost map, or (runs of 5 minutes or more) when the median RSS of the minute after warm-up
and that of the last minute of a server run differ by more than 10 %.
"""
import argparse
import os
import random
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter, defaultdict

import grpc

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "client", "python"))
from muons_example import load_stubs  # noqa: E402  (stubs from planning.proto, as the example client)

pb, pb_grpc = load_stubs()
C = grpc.StatusCode
# What each operation may answer besides OK; anything else is a failure of the server.
ALLOWED = {
    "upload": {C.RESOURCE_EXHAUSTED},
    "plan": {C.NOT_FOUND, C.RESOURCE_EXHAUSTED, C.DEADLINE_EXCEEDED},
    "stream": {C.NOT_FOUND, C.RESOURCE_EXHAUSTED, C.DEADLINE_EXCEEDED},
    "assess": {C.NOT_FOUND},
    "list": set(),
    "delete": {C.NOT_FOUND},
    "cancel": {C.CANCELLED, C.NOT_FOUND, C.RESOURCE_EXHAUSTED},
    "deadline": {C.DEADLINE_EXCEEDED, C.NOT_FOUND, C.RESOURCE_EXHAUSTED},
    "bad": {C.INVALID_ARGUMENT},
}


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def rss_kb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


class Server:
    def __init__(self, binary, data, port):
        self.binary, self.data, self.port, self.proc = binary, data, port, None

    def start(self):
        self.proc = subprocess.Popen([self.binary, "--listen", f"127.0.0.1:{self.port}", "--data-dir", self.data,
                                      "--metrics-listen", "off", "--workers", "2"],
                                     stdout=subprocess.DEVNULL, stderr=open(os.path.join(self.data, "..", "server.log"), "a"))
        channel = grpc.insecure_channel(f"127.0.0.1:{self.port}")
        grpc.channel_ready_future(channel).result(timeout=30)
        channel.close()

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(timeout=60)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("build", help="the build directory (holds server/muons-server and planner/muons-terrain)")
    ap.add_argument("--seconds", type=float, default=600)
    ap.add_argument("--clients", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", help="also write the report (Markdown) here")
    ap.add_argument("--rss-csv", help="write the RSS samples (every 2 s) here")
    args = ap.parse_args()
    if args.seconds < 10:
        sys.exit("soak: --seconds must be at least 10")
    work = tempfile.mkdtemp(prefix="muons-soak-")
    data = os.path.join(work, "data")
    os.makedirs(data)
    maps = []
    for k in range(3):  # three terrains of different sizes
        path = os.path.join(work, f"t{k}.pcd")
        subprocess.run([os.path.join(args.build, "planner", "muons-terrain"), "--out", path, "--size", str(30 + 10 * k),
                        "--seed", str(k + 1), "--keep-clear", "-10,0", "--keep-clear", "10,0"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(path, "rb") as f:
            maps.append(f.read())
    server = Server(os.path.join(args.build, "server", "muons-server"), data, free_port())
    server.start()
    target = f"127.0.0.1:{server.port}"
    counts = defaultdict(Counter)
    unexpected = []
    lock = threading.Lock()
    stored = set()   # names acknowledged and not deleted
    restarting = threading.Event()
    t0 = time.monotonic()
    end = t0 + args.seconds

    def record(op, code, detail=""):
        with lock:
            counts[op][code.name] += 1
            # A restart may refuse calls and cancel those in flight past the shutdown grace.
            during_restart = restarting.is_set() and code in (C.UNAVAILABLE, C.CANCELLED)
            if code != C.OK and code not in ALLOWED[op] and not during_restart:
                unexpected.append(f"{op}: {code.name} {detail}"[:300])

    def upload_chunks(name, blob):
        yield pb.UploadMapRequest(header=pb.MapHeader(name=name, format=pb.MAP_FORMAT_PCD))
        for i in range(0, len(blob), 1 << 20):
            yield pb.UploadMapRequest(chunk=blob[i:i + (1 << 20)])

    def plan_request(name, rng, budget=0.0):
        return pb.PlanRequest(map=name, start=pb.Endpoint(x=-10, y=0), goal=pb.Endpoint(x=10, y=0),
                              preset=rng.choice(["PS3", "PS13", "DoPC"]), seed=rng.randrange(1 << 30), time_budget_s=budget)

    def client(idx):
        rng = random.Random(args.seed * 1000 + idx)
        channel = grpc.insecure_channel(target)
        stub = pb_grpc.PlanningServiceStub(channel)
        serial = 0
        while time.monotonic() < end:
            with lock:
                names = sorted(stored)
            name = rng.choice(names) if names else "none"
            op = rng.choices(["upload", "plan", "stream", "assess", "list", "delete", "cancel", "deadline", "bad"],
                             [2, 8, 3, 4, 2, 1, 1, 1, 1])[0]
            try:
                if op == "upload":  # a steady population: past 8 maps, the oldest of this client's goes
                    serial += 1
                    new = f"c{idx}-{serial}"
                    stub.UploadMap(upload_chunks(new, rng.choice(maps)), timeout=60, wait_for_ready=True)
                    with lock:
                        stored.add(new)
                        mine = sorted((n for n in stored if n.startswith(f"c{idx}-")), key=lambda n: int(n.split("-")[1]))
                        old = mine[0] if len(stored) > 8 and len(mine) > 1 else None
                        if old:
                            stored.discard(old)
                    if old:
                        stub.DeleteMap(pb.DeleteMapRequest(map=old), timeout=30, wait_for_ready=True)
                elif op == "plan":
                    stub.Plan(plan_request(name, rng), timeout=30, wait_for_ready=True)
                elif op == "stream":
                    for _ in stub.PlanStream(plan_request(name, rng, 0.2), timeout=30, wait_for_ready=True):
                        pass
                elif op == "assess":
                    poses = [pb.AssessPose(x=rng.uniform(-12, 12), y=rng.uniform(-12, 12), yaw=rng.uniform(-3, 3))
                             for _ in range(20)]
                    stub.AssessTerrain(pb.AssessTerrainRequest(map=name, poses=poses), timeout=30, wait_for_ready=True)
                elif op == "list":
                    stub.ListMaps(pb.ListMapsRequest(), timeout=30, wait_for_ready=True)
                elif op == "delete":
                    with lock:  # keep a few maps to plan on
                        if len(stored) <= 3:
                            continue
                        stored.discard(name)
                    stub.DeleteMap(pb.DeleteMapRequest(map=name), timeout=30, wait_for_ready=True)
                elif op == "cancel":
                    call = stub.PlanStream(plan_request(name, rng, 3.0), timeout=30, wait_for_ready=True)
                    threading.Timer(0.05, call.cancel).start()
                    for _ in call:
                        pass
                elif op == "deadline":
                    stub.Plan(plan_request(name, rng, 3.0), timeout=0.1, wait_for_ready=True)
                elif op == "bad":
                    req = plan_request(name, rng)
                    req.goal_tolerance_m = -1
                    stub.Plan(req, timeout=30, wait_for_ready=True)
                record(op, C.OK)
            except grpc.RpcError as e:
                record(op, e.code(), e.details() or "")
        channel.close()

    rss = []  # (seconds, kB, run)

    def sampler():
        run = 1
        while time.monotonic() < end:
            if restarting.is_set():
                run = 2
            else:
                kb = rss_kb(server.proc.pid)
                if kb:
                    rss.append((time.monotonic() - t0, kb, run))
            time.sleep(2)

    threads = [threading.Thread(target=client, args=(i,)) for i in range(args.clients)]
    threads.append(threading.Thread(target=sampler))
    for t in threads:
        t.start()
    # Halfway: a graceful restart on the same data directory; clients keep calling through it.
    time.sleep(args.seconds / 2)
    restarting.set()
    code = server.stop()
    server.start()
    restart_at = time.monotonic() - t0
    time.sleep(1)
    restarting.clear()
    for t in threads:
        t.join()
    # Every acknowledged map is still there, intact (listed with its points) after the restart.
    stub = pb_grpc.PlanningServiceStub(grpc.insecure_channel(target))
    listed = {m.name: m.point_count for m in stub.ListMaps(pb.ListMapsRequest(), timeout=30).maps}
    lost = sorted(stored - set(listed))
    final_kb = rss_kb(server.proc.pid)
    server.stop()

    # RSS after warm-up against RSS at the end of each server run, each the median of a window
    # (a minute on a real soak), so that a leak's trend shows and the load's swing does not.
    warm = 60 if args.seconds >= 300 else args.seconds / 6  # caches and pools filled by then
    window = 60 if args.seconds >= 300 else args.seconds / 6
    growth = []
    for run, begin, stop in ((1, warm, restart_at), (2, restart_at + warm, args.seconds)):
        first = sorted(kb for t, kb, r in rss if r == run and begin <= t < begin + window)
        last = sorted(kb for t, kb, r in rss if r == run and stop - window <= t < stop)
        if first and last:
            a, b = first[len(first) // 2], last[len(last) // 2]
            growth.append((run, a, b, b / a - 1))
    if args.rss_csv:
        with open(args.rss_csv, "w") as f:
            f.write("seconds,rss_kb,server_run\n" + "".join(f"{t:.1f},{kb},{r}\n" for t, kb, r in rss))
    lines = [f"Soak: {args.seconds:.0f} s, {args.clients} clients on 127.0.0.1, a graceful restart at "
             f"{restart_at:.0f} s (exit {code}); {sum(sum(c.values()) for c in counts.values())} requests.", "",
             "| operation | requests | status codes |", "|---|---:|---|"]
    for op in ALLOWED:
        c = counts.get(op, Counter())
        lines.append(f"| {op} | {sum(c.values())} | " + ", ".join(f"{k} {v}" for k, v in c.most_common()) + " |")
    lines += ["", f"| server run | RSS after warm-up (median of {window:.0f} s) | RSS at its end (median of the last "
              f"{window:.0f} s) | growth |", "|---|---:|---:|---:|"]
    for run, a, b, g in growth:
        lines.append(f"| {run} | {a / 1024:.1f} MB | {b / 1024:.1f} MB | {100 * g:+.1f} % |")
    lines += ["", f"Maps acknowledged and not deleted: {len(stored)}; after the restart all listed: "
              f"{'yes' if not lost else 'NO, lost ' + ', '.join(lost)}. Final RSS {(final_kb or 0) / 1024:.1f} MB.",
              f"Unexpected status codes: {len(unexpected)}."]
    lines += [f"- {u}" for u in unexpected[:20]]
    report = "\n".join(lines) + "\n"
    print(report)
    if args.out:
        with open(args.out, "w") as f:
            f.write(report)
    shutil.rmtree(work, ignore_errors=True)
    # Growth is judged on real soaks only: a short smoke run is still loading maps at its end.
    bad_growth = [g for g in growth if g[3] > 0.10] if args.seconds >= 300 else []
    return 1 if unexpected or lost or bad_growth or code != 0 else 0


if __name__ == "__main__":
    sys.exit(main())
