"""A digest of every array each shipped arm scenario's run writes (each cut to 3 s; the press,
the flagship and Fig. 6.2 whole): a refactoring must leave them bit-identical. Not a benchmark
of speed: run it at two commits and compare the two files.

    python benchmarks/array_digest.py > before.json          # at the earlier commit
    python benchmarks/array_digest.py --compare before.json  # later: exit 1 if any differs
"""

from __future__ import annotations

import hashlib
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from ddarm.run import loop
from ddarm.scenario import available_scenarios, load_scenario, scenario_kind

WHOLE = {"press_soft", "full_task", "ch6_fig6_2_integral"}


def digests() -> dict[str, dict[str, str]]:
    out: dict[str, dict[str, str]] = {}
    for name in sorted(available_scenarios()):
        if scenario_kind(name) != "arm":
            continue
        sets = [] if name in WHOLE else ["duration_s=3.0"]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            log = loop.run(loop.build(load_scenario(name, sets)))
        out[name] = {}
        for key in sorted(log.arrays):
            a = np.ascontiguousarray(log.arrays[key])
            h = hashlib.sha256(a.tobytes() + str(a.dtype).encode() + str(a.shape).encode())
            out[name][key] = h.hexdigest()[:16]
    return out


def main() -> int:
    now = digests()
    if len(sys.argv) == 3 and sys.argv[1] == "--compare":
        before = json.loads(Path(sys.argv[2]).read_text())
        differ = [
            (s, k) for s in before for k in before[s] if now.get(s, {}).get(k) != before[s][k]
        ]
        arrays = sum(len(v) for v in before.values())
        print(f"{len(before)} scenarios, {arrays} arrays: {len(differ)} differ {differ[:10]}")
        return 1 if differ or set(before) != set(now) else 0
    json.dump(now, sys.stdout, indent=1, sort_keys=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
