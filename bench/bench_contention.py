#!/usr/bin/python3
"""Tile latency while other work runs: uncached tiles of one open study, quiet and then while a
DICOM export (to a real Orthanc) and cold loads of other studies run, in the same run.

    ./scripts/install-deps.sh --bench          # wrk, nginx-light (Orthanc comes with the tests)
    /usr/bin/python3 bench/bench_contention.py [--seconds 10] [--connections 8]

Generates the phantom, stores its DICOM series in Orthanc, starts `build/colonflat serve` with
--max-open-studies 2 and makes four studies: A from the PACS series (the export's), B, C and D
from the NIfTI. Then, with wrk on B's uncached 256² tiles (3000 distinct, several zooms):
  quiet  — nothing else runs;
  loaded — the same number of connections on other tiles of B while A is exported again and
           again (POST …/exports, waited for) and C and D are opened alternately (B stays open,
           the others share the second place: each opening is a cold load of CT, scene and
           renderer).
Prints both rows, the exports and cold loads done during the loaded run, and loaded/quiet p95
(goal ≤ 1.5). Orthanc runs at nice 19: it stands in for a PACS on another machine.
"""
import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import bench_service as svc  # noqa: E402  (the server, wrk and tile helpers)

ORTHANC = "/usr/sbin/Orthanc"
DICOMWEB_PLUGINS = ("/usr/share/orthanc/plugins/libOrthancDicomWeb.so",
                    "/usr/lib/orthanc/libOrthancDicomWeb.so.1.7")


def start_orthanc(work):
    port = svc.free_port()
    plugin = next((p for p in DICOMWEB_PLUGINS if os.path.exists(p)), "/usr/share/orthanc/plugins")
    config = {"Name": "colonflat-bench", "StorageDirectory": str(work / "orthanc" / "storage"),
              "IndexDirectory": str(work / "orthanc" / "index"), "HttpPort": port,
              "DicomServerEnabled": False, "RemoteAccessAllowed": False,
              "AuthenticationEnabled": False, "Plugins": [plugin],
              "DicomWeb": {"Enable": True, "Root": "/dicom-web/"}}
    (work / "orthanc").mkdir()
    (work / "orthanc.json").write_text(json.dumps(config))
    # Orthanc stands in for the hospital's PACS, which runs on its own machine: here it shares the
    # 2 cores, so it runs at the lowest priority, as if its CPU were elsewhere.
    proc = subprocess.Popen(["nice", "-n", "19", ORTHANC, str(work / "orthanc.json")], stdout=subprocess.DEVNULL,
                            stderr=open(work / "orthanc.log", "w"))
    for _ in range(200):
        try:
            svc.get(f"http://127.0.0.1:{port}/system")
            return proc, port
        except OSError:
            time.sleep(0.1)
    proc.kill()
    raise SystemExit("Orthanc did not start")


def post_json(url, body):
    return json.loads(svc.get(url, json.dumps(body).encode(), {"Content-Type": "application/json"}))


def wait_ready(base, ids):
    for study in ids:
        while (s := json.loads(svc.get(f"{base}/api/v1/studies/{study}")))["status"] != "ready":
            if s["status"] in ("failed", "cancelled"):
                raise SystemExit(f"study {study} {s['status']}: {s['error']}")
            time.sleep(0.5)


def export_loop(base, study, stop, done):
    while not stop.is_set():
        job = post_json(f"{base}/api/v1/studies/{study}/exports", {})
        while (e := json.loads(svc.get(base + job["url"])))["status"] not in ("done", "failed"):
            time.sleep(0.1)
        if e["status"] == "failed":
            raise SystemExit("the export failed: " + json.dumps(e["error"]))
        done.append(e)


def cold_load_loop(base, studies, stop, done):
    k = 0
    while not stop.is_set():
        start = time.monotonic()
        svc.get(f"{base}/iiif/3/{studies[k % len(studies)]}/info.json")
        done.append(time.monotonic() - start)
        k += 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=int, default=10)
    ap.add_argument("--connections", type=int, default=8)
    a = ap.parse_args()
    for tool, path in (("wrk", shutil.which("wrk")), ("Orthanc", ORTHANC)):
        if not path or not os.path.exists(path):
            print(f"{tool} is missing: run ./scripts/install-deps.sh --bench", file=sys.stderr)
            return 2
    work = pathlib.Path(tempfile.mkdtemp(prefix="colonflat-bench-contention-"))
    orthanc = server = None
    try:
        subprocess.run([str(svc.CLI), "phantom", "--out", str(work / "phantom")], check=True,
                       stdout=subprocess.DEVNULL)
        orthanc, orthanc_port = start_orthanc(work)
        for f in sorted((work / "phantom" / "dicom").iterdir()):
            svc.get(f"http://127.0.0.1:{orthanc_port}/instances", f.read_bytes(),
                    {"Content-Type": "application/dicom"})
        series = json.loads(svc.get(f"http://127.0.0.1:{orthanc_port}/series?expand"))[0]
        study_uid = json.loads(svc.get(
            f"http://127.0.0.1:{orthanc_port}/studies/{series['ParentStudy']}"))["MainDicomTags"][
                "StudyInstanceUID"]
        port = svc.free_port()
        server = svc.start_server(work / "data", work, port, (
            "--max-open-studies", "2",
            "--dicomweb", f"pacs=http://127.0.0.1:{orthanc_port}/dicom-web"))
        base = f"http://127.0.0.1:{port}"
        source = {"dicomweb": {"server": "pacs", "study": study_uid,
                               "series": series["MainDicomTags"]["SeriesInstanceUID"]}}
        a_id = post_json(base + "/api/v1/studies", {"source": source})["id"]
        b_id, c_id, d_id = (post_json(base + "/api/v1/studies", {"path": "phantom/ct.nii.gz"})["id"]
                            for _ in range(3))
        wait_ready(base, [a_id, b_id, c_id, d_id])
        info = json.loads(svc.get(f"{base}/iiif/3/{b_id}/info.json"))
        width, height = info["width"], info["height"]
        results = {}
        for seed, name in enumerate(("quiet", "loaded")):
            paths = work / f"tiles-{name}.txt"
            paths.write_text(
                "\n".join(svc.tile_paths(b_id, width, height, 3000, [1, 2, 4, 8], 10 + seed)) + "\n")
            stop, exports, loads, threads = threading.Event(), [], [], []
            if name == "loaded":
                threads = [threading.Thread(target=export_loop, args=(base, a_id, stop, exports)),
                           threading.Thread(target=cold_load_loop,
                                            args=(base, [c_id, d_id], stop, loads))]
                for t in threads:
                    t.start()
                time.sleep(1)  # the background work under way before the clock starts
            results[name] = svc.wrk(port, paths, a.connections, a.seconds, work)
            stop.set()
            for t in threads:
                t.join()
            results[name]["exports"], results[name]["loads"] = len(exports), loads
        print(f"contention benchmark: small phantom, IIIF {width}×{height}, {os.cpu_count()} cores, "
              f"{a.connections} connections, wrk {a.seconds} s per run\n")
        print("| run | req/s | p50 ms | p95 ms | p99 ms | errors | exports | cold loads |\n"
              "|---|---|---|---|---|---|---|---|")
        for name, r in results.items():
            loads = r["loads"]
            load_text = (f"{len(loads)} (median {sorted(loads)[len(loads) // 2]:.2f} s)"
                         if loads else "0")
            print(f"| {name} | {r['rps']:.0f} | {r['p50']:.1f} | {r['p95']:.1f} | {r['p99']:.1f} | "
                  f"{r['errors']} | {r['exports']} | {load_text} |")
        ratio = results["loaded"]["p95"] / results["quiet"]["p95"]
        print(f"\nuncached p95, loaded / quiet: {ratio:.2f} (goal ≤ 1.5)")
        return 0
    finally:
        for proc in (server, orthanc):
            if proc:
                svc.stop(proc)
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
