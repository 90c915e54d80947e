#!/usr/bin/env python3
"""Runs the README's curl examples against a live server and compares each
answer with the output block the README shows under it.

Usage: .ci/readme-examples.py BINARY   (run from the repository root)
Each ```sh block of the "## Examples" section runs in one temporary folder
(later blocks use files earlier ones wrote); the ```json or ```text block
that follows it must equal its output. localhost:8080 becomes the port the
server was started on. Every operation of openapi/openapi.json must have a
curl example there (method and path; `{id}` matches anything).
"""
import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_healthy(base, deadline):
    while time.time() < deadline:
        try:
            with urllib.request.urlopen(base + "/healthz", timeout=1) as r:
                if r.status == 200:
                    return True
        except OSError:
            time.sleep(0.1)
    return False


def curl_commands(blocks):
    """Each curl command of the sh blocks, continuation lines joined."""
    commands = []
    for lang, body in blocks:
        if lang != "sh":
            continue
        for line in body.replace("\\\n", " ").splitlines():
            for part in re.split(r"\||\$\(|;", line):
                part = part.strip()
                if part.startswith("curl "):
                    commands.append(part)
    return commands


def missing_examples(blocks):
    """Operations of the OpenAPI document without a curl example."""
    spec = json.load(open("openapi/openapi.json", encoding="utf-8"))
    commands = curl_commands(blocks)
    missing = []
    for path, operations in spec["paths"].items():
        pattern = re.escape("http://localhost:8080" + path)
        pattern = re.sub(r"\\\{[^}]*\\\}", r"[^/?'\"\\s]+", pattern) + r"(?=[?'\"\s]|$)"
        for method in operations:
            if method not in ("get", "post", "put", "patch", "delete"):
                continue
            def fits(c):
                if not re.search(pattern, c):
                    return False
                if method == "get":
                    return not re.search(r"-X\s*(POST|DELETE|PUT)|--data|-d ", c)
                if method == "post":
                    return bool(re.search(r"-X\s*POST|--data|-d ", c))
                return bool(re.search(r"-X\s*" + method.upper(), c))
            if not any(fits(c) for c in commands):
                missing.append(f"{method.upper()} {path}")
    return missing


def main():
    binary = sys.argv[1]
    readme = open("README.md", encoding="utf-8").read()
    section = readme[readme.index("## Examples"):readme.index("\n## ", readme.index("## Examples") + 1)]
    blocks = re.findall(r"```(\w+)\n(.*?)```", section, re.S)
    missing = missing_examples(blocks)
    for operation in missing:
        print(f"readme-examples: no curl example for {operation}")
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    env = dict(os.environ, MOTIONSMITH_ADDR=f"127.0.0.1:{port}")
    env.pop("MOTIONSMITH_API_TOKEN", None)
    server = subprocess.Popen([binary, "serve"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    failures = 0
    checked = 0
    try:
        if not wait_healthy(base, time.time() + 30):
            print("readme-examples: the server did not start", file=sys.stderr)
            return 1
        with tempfile.TemporaryDirectory() as work:
            output = None
            for lang, body in blocks:
                if lang == "sh":
                    script = body.replace("http://localhost:8080", base)
                    run = subprocess.run(["bash", "-c", "set -euo pipefail\n" + script],
                                         cwd=work, capture_output=True, text=True, timeout=120)
                    if run.returncode != 0:
                        print(f"readme-examples: command failed ({run.returncode}):\n{body}\n{run.stderr}")
                        failures += 1
                    output = run.stdout
                elif output is not None:
                    checked += 1
                    if output.strip() != body.strip():
                        print(f"readme-examples: answer differs from the README\n--- README\n{body}--- got\n{output}")
                        failures += 1
                    output = None
    finally:
        server.terminate()
        server.wait(timeout=30)
    if checked == 0:
        print("readme-examples: no example with an output block found")
        return 1
    print(f"readme-examples: {checked} answers checked, {failures} failures")
    return 1 if failures or missing else 0


if __name__ == "__main__":
    sys.exit(main())
