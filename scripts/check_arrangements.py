"""The exact overlay of ``solve``'s game, compared bit for bit with another version's.

    python scripts/check_arrangements.py [-T 10] [--seed 0] [--only SUBSTRING ...]
                                         [--against CHECKOUT]

For each real sample (the plans and seeded start points of ``scripts/bench_real_maps.py``)
``roadmap-stealth solve PLAN --agent A --guard G -T T -P 5`` runs in a fresh process up to the
arrangement of its visibility polygons (:func:`~roadmap_stealth.game.regions.build_arrangement`)
and stops there, before the search. Prints per plan the overlay's CPU time (process time), its
regions and a digest of its region areas (their float64 bytes) and node bit sets; with
``--against CHECKOUT`` the same for that source tree, and whether the two are the same.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from bench_real_maps import REAL, solve_args, start_points

from roadmap_stealth.loaders import load_plan
from roadmap_stealth.testing import plan_files

ROOT = Path(__file__).resolve().parent.parent

#: Run in the child: solve up to the arrangement, print its digest as JSON, stop.
CHILD = """
import hashlib, json, sys, time
import numpy as np
from roadmap_stealth import cli
from roadmap_stealth.game import regions

build = regions.build_arrangement


def digest(*args, **kwargs):
    started = time.process_time()
    arrangement = build(*args, **kwargs)
    cpu = time.process_time() - started
    bits = hashlib.sha256()
    for b in arrangement.node_bits:
        bits.update(b.to_bytes((b.bit_length() + 8) // 8, "little", signed=True) + b"|")
    areas = np.asarray(arrangement.region_areas, dtype=np.float64).tobytes()
    print(json.dumps({"cpu": cpu, "regions": arrangement.n_regions,
                      "method": arrangement.method,
                      "areas": hashlib.sha256(areas).hexdigest()[:16],
                      "bits": bits.hexdigest()[:16]}))
    sys.stdout.flush()
    raise SystemExit(0)


regions.build_arrangement = digest
cli.main(sys.argv[1:])
"""


def overlay_digest(path: Path, points, horizon: int, source: Path | None) -> dict:
    """The digest of ``solve``'s arrangement for these start points (``source``: that source
    tree's package)."""
    argv = [sys.executable, "-c", CHILD, *solve_args(path, points, horizon, 5)]
    env = {**os.environ, "PYTHONHASHSEED": "0", "PYTHONPATH": str(source or ROOT)}
    proc = subprocess.run(argv, capture_output=True, text=True, env=env, cwd=source or ROOT)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        err = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        return {"error": err[-1] if err else f"exit {proc.returncode} before an overlay"}
    return json.loads(lines[-1])


def _text(row: dict) -> str:
    if "error" in row:
        return row["error"]
    return (f"cpu {row['cpu']:6.2f} s  {row['regions']:7d} regions ({row['method']})  "
            f"areas {row['areas']}  bits {row['bits']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-T", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", nargs="*", default=None, help="plans whose path contains any")
    parser.add_argument("--against", type=Path, default=None,
                        help="another version's source tree")
    args = parser.parse_args()
    plans = plan_files(REAL)
    if args.only:
        plans = [p for p in plans if any(s in str(p) for s in args.only)]
    for path in plans:
        name = str(path.relative_to(REAL))
        points = start_points(load_plan(path), args.seed)
        row = overlay_digest(path, points, args.T, None)
        if args.against is None:
            print(f"{name:45s} {_text(row)}", flush=True)
            continue
        other = overlay_digest(path, points, args.T, args.against)
        same = all(row.get(k) == other.get(k) for k in ("regions", "areas", "bits", "error"))
        print(f"{name:45s} other {_text(other)}\n{'':45s} this  {_text(row)}  same: {same}",
              flush=True)


if __name__ == "__main__":
    main()
