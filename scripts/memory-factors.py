#!/usr/bin/env python3
"""Peak memory per body byte of each operation (a benchmark, not part of CI).

For every (operation, input) case a fresh release server is started, one
small request of the same operation warms it up (thread pools, lazy
statics), its VmHWM is read, the measured request is sent, and VmHWM is read
again: the growth over the body length is the operation's factor. A fresh
process per case, because VmHWM only ever rises.

    MOTIONSMITH_DATA=../shared/data scripts/memory-factors.py target/release/motionsmith

Prints one Markdown table row per case; BENCHMARKS.md ("Memory budget")
holds a run and src/api/budget.rs the factors taken from it.
"""
import http.client
import json
import os
import socket
import subprocess
import sys
import time

BIN = sys.argv[1] if len(sys.argv) > 1 else "target/release/motionsmith"
DATA = os.path.join(os.environ.get("MOTIONSMITH_DATA", "../shared/data"), "bandai-namco-2")
ONLY = set(sys.argv[2:])
LIMIT = str(1 << 30)


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def hwm_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    raise RuntimeError("no VmHWM")


def request(port, method, path, body=b"", content_type="text/plain"):
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=600)
    conn.request(method, path, body=body, headers={"Content-Type": content_type})
    reply = conn.getresponse()
    data = reply.read()
    conn.close()
    return reply.status, data


class Server:
    def __init__(self):
        self.port = free_port()
        args = [BIN, "--addr", f"127.0.0.1:{self.port}", "--body-limit", LIMIT,
                "--clip-body-limit", LIMIT, "--max-model-bytes", LIMIT,
                "--request-timeout-secs", "600", "--cpu-budget-secs", "0"]
        if "--memory-budget" in subprocess.run([BIN, "--help"], capture_output=True, text=True).stdout:
            args += ["--memory-budget", str(1 << 40)]
        env = dict(os.environ, RUST_LOG="warn")
        self.proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.time() + 300
        while time.time() < deadline:
            try:
                status, _ = request(self.port, "GET", "/healthz")
                if status == 200:
                    return
            except OSError:
                pass
            time.sleep(0.2)
        raise RuntimeError("the server did not start")

    def stop(self):
        self.proc.kill()
        self.proc.wait()


def walks():
    folder = os.path.join(DATA, "walk")
    files = sorted(f for f in os.listdir(folder) if f.endswith(".bvh"))
    return [(f, open(os.path.join(folder, f), encoding="utf-8").read()) for f in files]


def labelled_walks():
    labels = {}
    with open(os.path.join(DATA, "labels.csv"), encoding="utf-8") as f:
        header = f.readline().strip().split(",")
        for line in f:
            row = dict(zip(header, line.strip().split(",")))
            if row["content"] == "walk":
                labels[os.path.basename(row["file"])] = {
                    k: v for k, v in row.items() if k not in ("file", "content") and v
                }
    return [{"name": n, "bvh": t, "labels": labels.get(n, {})} for n, t in walks()]


def clip_bodies(op, clip):
    """The request of `op` on one clip: (method, path, body, content type)."""
    raw = lambda path: ("POST", path, clip.encode(), "text/plain")
    two = lambda path, doc: ("POST", path, json.dumps(doc).encode(), "application/json")
    return {
        "inspect": lambda: raw("/v1/inspect"),
        "extract-cycle": lambda: raw("/v1/extract-cycle"),
        "loop": lambda: raw("/v1/loop?cycles=2"),
        "loop-extract": lambda: raw("/v1/loop?cycles=2&extract_cycle=true"),
        "evaluate": lambda: raw("/v1/evaluate"),
        "connect": lambda: two("/v1/connect", {"first": clip, "second": clip}),
        "blend": lambda: two("/v1/blend", {"motions": [{"bvh": clip, "weight": 1}, {"bvh": clip, "weight": 1}]}),
    }[op]()


def model_bodies(op, clip, model_id, attribute, toward, export):
    doc = {
        "emphasize": {"model_id": model_id, "bvh": clip,
                      "features": [{"attribute": attribute, "toward": toward, "amount": 1}]},
        "score": {"model_id": model_id, "bvh": clip},
        "import": export,
    }[op]
    path = {"emphasize": "/v1/emphasize", "score": "/v1/score", "import": "/v1/models/import"}[op]
    return ("POST", path, json.dumps(doc).encode() if not isinstance(doc, bytes) else doc, "application/json")


def measure(server, warm, case):
    status, _ = request(server.port, *warm)
    if status != 200:
        raise RuntimeError(f"warm-up of {warm[1]} answered {status}")
    before = hwm_kib(server.proc.pid)
    started = time.time()
    status, data = request(server.port, *case)
    seconds = time.time() - started
    after = hwm_kib(server.proc.pid)
    return status, before, after, seconds, len(data)


def row(op, name, body_len, status, before, after, seconds, answer_len):
    growth = (after - before) * 1024
    print(f"| {op} | {name} | {body_len / 1e6:.2f} | {status} | {before / 1024:.0f} | {after / 1024:.0f} "
          f"| {growth / 1e6:.1f} | {growth / body_len:.2f} | {answer_len / 1e6:.1f} | {seconds:.2f} |", flush=True)


def main():
    real = walks()
    biggest = max(real, key=lambda w: len(w[1]))
    small = min(real, key=lambda w: len(w[1]))[1]
    server = Server()
    _, synth = request(server.port, "GET", "/v1/synth?frames=20000")
    server.stop()
    synth = synth.decode()
    print("| operation | input | body MB | status | VmHWM before MiB | after MiB | growth MB | factor (growth / body byte) | answer MB | seconds |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for op in ["inspect", "extract-cycle", "loop", "loop-extract", "evaluate", "connect", "blend"]:
        if ONLY and op not in ONLY:
            continue
        for name, clip in [(biggest[0], biggest[1]), ("synthetic 20,000 frames", synth)]:
            server = Server()
            try:
                case = clip_bodies(op, clip)
                row(op, name, len(case[2]), *measure(server, clip_bodies(op, small), case))
            finally:
                server.stop()
    if not ONLY or "analyze" in ONLY:
        everything = labelled_walks()
        for name, motions in [("8 real walks", everything[::21][:8]), ("175 real walks", everything)]:
            server = Server()
            try:
                warm = ("POST", "/v1/analyze", json.dumps({"motions": everything[:4]}).encode(), "application/json")
                case = ("POST", "/v1/analyze", json.dumps({"motions": motions}).encode(), "application/json")
                row("analyze", name, len(case[2]), *measure(server, warm, case))
            finally:
                server.stop()
    # A model trained here on 8 real walks (a small peak of its own, unlike
    # the preload's training, whose freed memory would hide the growth).
    training = json.dumps({"motions": labelled_walks()[::21][:8]}).encode()
    for op in ["emphasize", "score", "import"]:
        if ONLY and op not in ONLY:
            continue
        inputs = [(biggest[0], biggest[1])] + ([] if op == "import" else [("synthetic 20,000 frames", synth)])
        for name, clip in inputs:
            server = Server()
            try:
                status, trained = request(server.port, "POST", "/v1/analyze", training, "application/json")
                if status != 200:
                    raise RuntimeError(f"analyze answered {status}")
                model_id = json.loads(trained)["model_id"]
                features = json.loads(trained)["features"]
                attribute = sorted(features)[0]
                toward = features[attribute]["toward"]
                _, export = request(server.port, "GET", f"/v1/models/{model_id}/export")
                warm = model_bodies(op, small, model_id, attribute, toward, export)
                case = model_bodies(op, clip, model_id, attribute, toward, export)
                row(op, "exported model" if op == "import" else name, len(case[2]),
                    *measure(server, warm, case))
            finally:
                server.stop()

if __name__ == "__main__":
    main()
