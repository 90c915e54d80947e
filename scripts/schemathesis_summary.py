"""Summarise a schemathesis NDJSON report: requests sent per operation and
their statuses, and fail unless at least MIN_REQUESTS requests were sent and
none failed a check (scripts/schemathesis.sh runs it)."""

import collections
import json
import sys


def main(path, min_requests):
    statuses = collections.defaultdict(collections.Counter)
    failed_checks = collections.Counter()
    for line in open(path, encoding="utf-8"):
        event = json.loads(line)
        finished = event.get("ScenarioFinished")
        if not finished:
            continue
        recorder = finished["recorder"]
        label = recorder["label"]
        for interaction in recorder.get("interactions", {}).values():
            response = interaction.get("response")
            statuses[label][response["status_code"] if response else "no answer"] += 1
        for checks in recorder.get("checks", {}).values():
            for check in checks:
                if check["status"] != "success":
                    failed_checks[check["name"]] += 1

    total = 0
    print(f"{'operation':<48} {'requests':>8}  statuses")
    for label in sorted(statuses):
        count = sum(statuses[label].values())
        total += count
        spread = ", ".join(f"{s}: {n}" for s, n in sorted(statuses[label].items(), key=str))
        print(f"{label:<48} {count:>8}  {spread}")
    failures = sum(failed_checks.values())
    print(f"schemathesis: {total} requests over {len(statuses)} operations, {failures} failed checks")
    for name, n in failed_checks.most_common():
        print(f"  {name}: {n}")
    if total < min_requests:
        print(f"error: fewer than {min_requests} requests", file=sys.stderr)
        return 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], int(sys.argv[2])))
