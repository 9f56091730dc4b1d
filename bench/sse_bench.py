#!/usr/bin/env python3
"""Holds N Server-Sent Events streams on one vantaged for S seconds and
reports the daemon's memory (VmRSS, VmHWM) and thread count before, during
and after (issue 11's load figure; docs/rest.md).

    bench/sse_bench.py build/server/vantaged [--streams 1000] [--seconds 60]

Starts vantaged with --workers 0 (the job stays queued, so every stream
stays open on keep-alives), uploads the demo waypoints, submits one route
job, opens the streams from one process with non-blocking sockets and reads
them all for the duration. Standard library only.
"""
import argparse
import json
import os
import resource
import selectors
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def proc_status(pid):
    out = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            k, _, v = line.partition(":")
            if k in ("VmRSS", "VmHWM", "Threads"):
                out[k] = v.strip()
    return out


def request(port, method, path, body=None, headers=None):
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", data=body,
                                 method=method, headers=headers or {})
    with urllib.request.urlopen(req, timeout=30) as r:
        return r.status, r.read()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("vantaged")
    ap.add_argument("--streams", type=int, default=1000)
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--keepalive-check", action="store_true")
    args = ap.parse_args()

    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    want = min(hard, max(soft, 2 * args.streams + 256))
    resource.setrlimit(resource.RLIMIT_NOFILE, (want, hard))

    tmp = tempfile.mkdtemp(prefix="sse-bench-")
    port_file = os.path.join(tmp, "http.port")
    log = open(os.path.join(tmp, "vantaged.log"), "w")
    daemon = subprocess.Popen(
        [args.vantaged, "--listen", "127.0.0.1:0", "--data-dir",
         os.path.join(tmp, "data"), "--workers", "0", "--http-listen",
         "127.0.0.1:0", "--http-port-file", port_file,
         "--max-watch-streams", str(args.streams + 100),
         "--max-watch-streams-per-client", str(args.streams + 100),
         "--quota-watch-streams", "0"],
        stdout=log, stderr=log)
    try:
        for _ in range(400):
            if os.path.exists(port_file) and open(port_file).read().strip():
                break
            time.sleep(0.05)
        port = int(open(port_file).read())
        with open(os.path.join(ROOT, "data/demo/delft_roof_waypoints.csv"),
                  "rb") as f:
            _, body = request(port, "POST",
                              "/scenes?kind=waypoints&crs=EPSG:7415", f.read(),
                              {"Content-Type": "text/csv"})
        scene = json.loads(body)["id"]
        _, body = request(
            port, "POST", "/processes/route/execution",
            json.dumps({"inputs": {"scenes": [scene]}}).encode(),
            {"Content-Type": "application/json"})
        job = json.loads(body)["jobID"]
        idle = proc_status(daemon.pid)

        sel = selectors.DefaultSelector()
        socks = []
        t0 = time.time()
        for i in range(args.streams):
            s = socket.create_connection(("127.0.0.1", port))
            s.sendall(f"GET /jobs/{job}/events HTTP/1.1\r\nHost: x\r\n"
                      f"Accept: text/event-stream\r\n\r\n".encode())
            s.setblocking(False)
            sel.register(s, selectors.EVENT_READ, i)
            socks.append(s)
        opened = time.time() - t0
        got = [b""] * args.streams
        closed = 0
        peak = idle
        deadline = time.time() + args.seconds
        next_sample = time.time()
        while time.time() < deadline:
            for key, _ in sel.select(timeout=1.0):
                s = key.fileobj
                try:
                    data = s.recv(65536)
                except BlockingIOError:
                    continue
                if not data:
                    sel.unregister(s)
                    closed += 1
                    continue
                # Keep only the tail: what matters is that bytes keep coming.
                got[key.data] = (got[key.data] + data)[-4096:]
            if time.time() >= next_sample:
                st = proc_status(daemon.pid)
                if int(st["VmRSS"].split()[0]) > int(peak["VmRSS"].split()[0]):
                    peak = st
                next_sample = time.time() + 5
        during = proc_status(daemon.pid)
        ok = sum(1 for g in got if b"200 OK" in g or b"event:" in g or
                 b"keep-alive" in g)
        keepalive = sum(1 for g in got if b": keep-alive" in g)
        for s in socks:
            s.close()
        time.sleep(2)
        after = proc_status(daemon.pid)
        print(json.dumps({
            "streams": args.streams,
            "held_s": args.seconds,
            "open_all_s": round(opened, 2),
            "streams_with_data": ok,
            "streams_with_keepalive": keepalive,
            "closed_by_server": closed,
            "idle": idle,
            "during": during,
            "peak_sampled": peak,
            "after_close": after,
        }, indent=2))
        return 0 if closed == 0 and ok == args.streams else 1
    finally:
        daemon.terminate()
        try:
            daemon.wait(timeout=20)
        except subprocess.TimeoutExpired:
            daemon.kill()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
