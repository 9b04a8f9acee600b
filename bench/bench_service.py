#!/usr/bin/python3
"""Load benchmark of the rendering service (loopback, wrk), against nginx serving the same tiles.

    ./scripts/install-deps.sh --bench          # wrk, nginx-light
    /usr/bin/python3 bench/bench_service.py [--seconds 10] [--size small|clinical]

Generates the phantom, starts `build/colonflat serve` on a free port, creates a study through
the API and waits until it is ready. Then, with wrk:
  cached   — 200 full-resolution 256² IIIF tiles, each fetched once first, at 64 connections;
  uncached — 3000 distinct tiles at several zooms on a freshly started server, at 16 and 64
             connections (a 10 s run asks for fewer than exist, so every request renders), with
             the default renderer policy and with the policy before the surface image (the peer:
             every tile rasterises the flat mesh, coarse tiles on the CPU ray caster);
  nginx    — the same 200 cached tiles saved as files and served by nginx, 64 connections.
Prints req/s and latency percentiles for each, and our/nginx throughput for cached tiles.
"""
import argparse
import json
import os
import pathlib
import random
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

ROOT = pathlib.Path(__file__).resolve().parent.parent
CLI = ROOT / "build" / "colonflat"

LUA = """
local paths = {}
for line in io.lines("%s") do paths[#paths + 1] = line end
local i = 0
request = function()
  i = i %% #paths + 1
  return wrk.format("GET", paths[i])
end
done = function(summary, latency, requests)
  io.write(string.format("RESULT %%d %%d %%.1f %%.1f %%.1f %%.1f\\n", summary.requests,
    summary.errors.status + summary.errors.connect + summary.errors.read + summary.errors.write
    + summary.errors.timeout, latency:percentile(50) / 1000, latency:percentile(95) / 1000,
    latency:percentile(99) / 1000, summary.duration / 1e6))
end
"""


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get(url, data=None, headers=None):
    req = urllib.request.Request(url, data=data, headers=headers or {})
    with urllib.request.urlopen(req, timeout=300) as r:
        return r.read()


SERVE_ARGS = []
# The peer in the same run: the renderer policy before the surface image (issue 13) — every tile
# rasterises the flat mesh, and llvmpipe hands tiles of 0.2 mm a pixel or coarser to the CPU ray
# caster.
PEER = ("--flat-surface-image", "false", "--software-cpu-tiles-from", "0.2")


def start_server(data, import_root, port, extra=()):
    proc = subprocess.Popen([str(CLI), "serve", "--data", str(data), "--port", str(port),
                             "--import-root", str(import_root), "--no-access-log", *SERVE_ARGS,
                             *extra],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(300):
        try:
            get(f"http://127.0.0.1:{port}/healthz")
            return proc
        except OSError:
            time.sleep(0.05)
    proc.kill()
    raise SystemExit("colonflat serve did not start")


def stop(proc):
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(20)
    except subprocess.TimeoutExpired:
        proc.kill()


def wrk(port, paths_file, connections, seconds, workdir):
    script = workdir / f"paths-{connections}.lua"
    script.write_text(LUA % paths_file)
    out = subprocess.run(["wrk", "-t2", f"-c{connections}", f"-d{seconds}s", "-s", str(script),
                          f"http://127.0.0.1:{port}"], capture_output=True, text=True).stdout
    m = re.search(r"RESULT (\d+) (\d+) ([\d.]+) ([\d.]+) ([\d.]+) ([\d.]+)", out)
    if not m:
        raise SystemExit("wrk failed:\n" + out)
    n, errors, p50, p95, p99, duration = m.groups()
    return {"requests": int(n), "errors": int(errors), "rps": int(n) / float(duration),
            "p50": float(p50), "p95": float(p95), "p99": float(p99)}


def tile_paths(study, width, height, count, zooms, seed):
    rng = random.Random(seed)
    out = []
    for k in range(count):
        side = 256 * zooms[k % len(zooms)]
        x = rng.randrange(0, max(1, width - side + 1))
        y = rng.randrange(0, max(1, height - side + 1))
        w, h = min(side, width - x), min(side, height - y)
        out.append(f"/iiif/3/{study}/{x},{y},{w},{h}/256,/0/default.jpg")
    return out


def start_nginx(root, port, workdir):
    conf = workdir / "nginx.conf"
    conf.write_text(f"""daemon off; worker_processes 2; pid {workdir}/nginx.pid;
error_log {workdir}/nginx-error.log;
events {{ worker_connections 1024; }}
http {{ access_log off; sendfile on; keepalive_requests 100000;
  client_body_temp_path {workdir}/t1; proxy_temp_path {workdir}/t2; fastcgi_temp_path {workdir}/t3;
  uwsgi_temp_path {workdir}/t4; scgi_temp_path {workdir}/t5;
  types {{ image/jpeg jpg; }}
  server {{ listen 127.0.0.1:{port}; root {root}; location / {{ try_files $uri =404; }} }} }}
""")
    proc = subprocess.Popen(["nginx", "-c", str(conf), "-p", str(workdir)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(0.5)
    return proc


def row(name, r, goal):
    print(f"| {name} | {r['rps']:.0f} | {r['p50']:.1f} | {r['p95']:.1f} | {r['p99']:.1f} | "
          f"{r['errors']} | {goal} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=int, default=10)
    ap.add_argument("--size", default="small")
    ap.add_argument("--uncached-only", action="store_true",
                    help="only the uncached runs with the default policy (for trying options)")
    ap.add_argument("--serve-arg", action="append", default=[],
                    help="an extra `colonflat serve` argument for every server (repeatable)")
    a = ap.parse_args()
    SERVE_ARGS.extend(a.serve_arg)
    for tool in ("wrk", "nginx"):
        if not shutil.which(tool):
            print(f"{tool} is missing: run ./scripts/install-deps.sh --bench", file=sys.stderr)
            return 2
    if not CLI.exists():
        print("build/colonflat is missing: run ./scripts/build.sh release", file=sys.stderr)
        return 2
    work = pathlib.Path(tempfile.mkdtemp(prefix="colonflat-bench-service-"))
    work.chmod(0o755)  # nginx's workers run as another user
    try:
        subprocess.run([str(CLI), "phantom", "--out", str(work / "phantom"), "--size", a.size],
                       check=True, stdout=subprocess.DEVNULL)
        port = free_port()
        server = start_server(work / "data", work, port)
        base = f"http://127.0.0.1:{port}"
        study = json.loads(get(base + "/api/v1/studies", json.dumps(
            {"path": "phantom/ct.nii.gz"}).encode(), {"Content-Type": "application/json"}))["id"]
        while json.loads(get(f"{base}/api/v1/studies/{study}"))["status"] not in ("ready", "failed"):
            time.sleep(0.5)
        info = json.loads(get(f"{base}/iiif/3/{study}/info.json"))
        width, height = info["width"], info["height"]
        cached = tile_paths(study, width, height, 200, [1], 1)
        files = work / "nginx-root"
        for p in cached:  # warm our cache, and save the same bytes for nginx
            body = get(base + p)
            target = files / p.lstrip("/")
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(body)
        (work / "cached.txt").write_text("\n".join(cached) + "\n")
        ours = wrk(port, work / "cached.txt", 64, a.seconds, work)
        stop(server)
        # Uncached: each run on a freshly started server (a cold cache) with its own tiles, at 16
        # and 64 connections; the coarse tiles on the CPU ray caster (the default) and, as the
        # peer in the same run (PEER).
        cold = {}
        runs = [(16, "default"), (16, "peer"), (64, "default"), (64, "peer")]
        for seed, (connections, policy) in enumerate(runs):
            if a.uncached_only and policy != "default":
                continue
            server = start_server(work / "data", work, port, () if policy == "default" else PEER)
            paths = work / f"uncached-{seed}.txt"
            paths.write_text(
                "\n".join(tile_paths(study, width, height, 3000, [1, 2, 4, 8], 2 + seed)) + "\n")
            get(f"{base}/iiif/3/{study}/0,0,256,256/64,/0/default.jpg")  # open the study first
            cold[(connections, policy)] = wrk(port, paths, connections, a.seconds, work)
            stop(server)
        if a.uncached_only:
            print("| run | req/s | p50 ms | p95 ms | p99 ms | errors | goal |\n|---|---|---|---|---|---|---|")
            for (connections, policy), result in cold.items():
                row(f"uncached tiles, {connections} connections, {policy}", result,
                    {16: "p95 ≤ 150 ms", 64: "p95 ≤ 400 ms"}[connections])
            return 0
        nginx_port = free_port()
        nginx = start_nginx(files, nginx_port, work)
        nginx_result = wrk(nginx_port, work / "cached.txt", 64, a.seconds, work)
        nginx.send_signal(signal.SIGQUIT)
        nginx.wait(10)
        print(f"service benchmark: {a.size} phantom, IIIF full size {width}×{height}, "
              f"{os.cpu_count()} cores, wrk {a.seconds} s per run, load {os.getloadavg()[0]:.1f}\n")
        print("| run | req/s | p50 ms | p95 ms | p99 ms | errors | goal |\n|---|---|---|---|---|---|---|")
        row("cached tiles, 64 connections", ours, "≥ 2000 req/s, p99 ≤ 50 ms")
        for (connections, policy), result in cold.items():
            goal = {16: "p95 ≤ 150 ms", 64: "p95 ≤ 400 ms"}[connections] if policy == "default" else ""
            row(f"uncached tiles, {connections} connections, {policy}", result, goal)
        row("nginx, same files, 64 connections", nginx_result, "")
        print(f"\nours / nginx (cached): {ours['rps'] / nginx_result['rps']:.2f} (goal ≥ 0.5)")
        for connections in (16, 64):
            ratio = cold[(connections, "default")]["p95"] / cold[(connections, "peer")]["p95"]
            print(f"uncached p95 at {connections} connections, default / peer: {ratio:.2f}")
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
