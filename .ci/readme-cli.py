#!/usr/bin/env python3
"""Runs the README's command-line examples and compares each output with the
block the README shows under it.

Usage: .ci/readme-cli.py BINARY   (run from the repository root)
The ```sh blocks of the "## Command line" section run in order in one
temporary folder (later blocks use files earlier ones wrote), with BINARY's
folder first on PATH, `tests/` linked from the repository and
MOTIONSMITH_DATA made absolute; the ```json or ```text block after a sh
block must equal its stdout. Every offline subcommand must have an example.
"""
import os
import re
import subprocess
import sys
import tempfile

SUBCOMMANDS = ["inspect", "extract-cycle", "loop", "connect", "blend",
               "evaluate", "analyze", "emphasize", "score", "mirror"]


def main():
    binary = os.path.abspath(sys.argv[1])
    readme = open("README.md", encoding="utf-8").read()
    start = readme.index("## Command line")
    section = readme[start:readme.index("\n## ", start + 1)]
    blocks = re.findall(r"```(\w+)\n(.*?)```", section, re.S)
    scripts = "\n".join(body for lang, body in blocks if lang == "sh")
    missing = [c for c in SUBCOMMANDS if not re.search(rf"motionsmith {c}\b", scripts)]
    for command in missing:
        print(f"readme-cli: no example for `motionsmith {command}`")
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(binary) + os.pathsep + env.get("PATH", "")
    env["MOTIONSMITH_DATA"] = os.path.abspath(env.get("MOTIONSMITH_DATA", "../shared/data"))
    for key in list(env):
        if key.startswith("MOTIONSMITH_") and key != "MOTIONSMITH_DATA":
            del env[key]
    failures = 0
    checked = 0
    with tempfile.TemporaryDirectory() as work:
        os.symlink(os.path.abspath("tests"), os.path.join(work, "tests"))
        output = None
        for lang, body in blocks:
            if lang == "sh":
                run = subprocess.run(["bash", "-c", "set -euo pipefail\n" + body], cwd=work,
                                     env=env, capture_output=True, text=True, timeout=300)
                if run.returncode != 0:
                    print(f"readme-cli: command failed ({run.returncode}):\n{body}\n{run.stderr}")
                    failures += 1
                output = run.stdout
            elif output is not None:
                checked += 1
                if output.strip() != body.strip():
                    print(f"readme-cli: output differs from the README\n--- README\n{body}--- got\n{output}")
                    failures += 1
                output = None
    if checked == 0:
        print("readme-cli: no example with an output block found")
        return 1
    print(f"readme-cli: {checked} outputs checked, {failures} failures")
    return 1 if failures or missing else 0


if __name__ == "__main__":
    sys.exit(main())
