#!/usr/bin/env python3
"""Writes the four roster families of docs/benchmarks.md, "Rosters not in the project", as
`vigil optimize` requests (one worker each, the request's defaults for the worker's life), 5-84 days:

    python3 scripts/validation/long_roster_families.py OUT_DIR
    build/vigil optimize OUT_DIR/fourfour-84.json

Families: three nights 21:00-07:00 on, three off (threenights); forward rotation, three 06-14,
three 14-22, two 22-06, one off (forward); 12-hour, two days 07-19, two nights 19-07, four off
(fourfour); irregular, per day at random none, 07-15, 14-22, 22-06, 07-19 or 19-07 (irregular).
"""
import datetime as dt
import json
import os
import random
import sys


def roster(out_dir, name, days, pattern):
    start = dt.datetime(2026, 5, 4, 7, 0)
    shifts = []
    for d in range(days):
        for hour, length in pattern(d):
            a = start.replace(hour=0) + dt.timedelta(days=d, hours=hour)
            b = a + dt.timedelta(hours=length)
            if a >= start and b <= start + dt.timedelta(days=days):
                shifts.append({"start": a.isoformat(), "end": b.isoformat()})
    request = {
        "objective": "shift_alertness",
        "timezone": "Europe/Berlin",
        "horizon": {"start": start.isoformat(), "end": (start + dt.timedelta(days=days)).isoformat()},
        "naps": True,
        "workers": [{"id": name, "shifts": shifts}],
    }
    with open(os.path.join(out_dir, f"{name}-{days}.json"), "w") as f:
        json.dump(request, f)


def main():
    out_dir = sys.argv[1] if len(sys.argv) > 1 else "."
    os.makedirs(out_dir, exist_ok=True)
    r = random.Random(7)
    irregular = {d: r.choice([[], [(7, 8)], [(14, 8)], [(22, 8)], [(7, 12)], [(19, 12)]]) for d in range(120)}
    patterns = {
        "fourfour": lambda d: [(7, 12)] if d % 8 < 2 else ([(19, 12)] if d % 8 < 4 else []),
        "threenights": lambda d: [(21, 10)] if d % 6 < 3 else [],
        "irregular": lambda d: irregular[d],
        "forward": lambda d: [(6, 8)] if d % 9 < 3 else ([(14, 8)] if d % 9 < 6 else ([(22, 8)] if d % 9 < 8 else [])),
    }
    for name, pattern in patterns.items():
        for days in (5, 12, 21, 45, 84):
            roster(out_dir, name, days, pattern)


if __name__ == "__main__":
    main()
