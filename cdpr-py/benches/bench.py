"""Benchmark of the Python package against the Rust code it calls (not a test: it prints).

    python cdpr-py/benches/bench.py [--repeat 5] [--no-build]

Run from the repository with the package installed (``pip install ./cdpr-py``). It builds
and runs the release CLI (``target/release/cdpr``) and the Rust timing example
(``cargo run --release -p cdpr-py --example rust_timing``) on the same inputs, so that the
Rust figures come from the same machine and the same moment. Prints a Markdown table:

* one ``Robot.ik`` call from Python, against ``cable_geometry`` in Rust (the overhead is
  the difference);
* a vectorised ``Robot.ik`` on 10^5 poses, per pose, against the same loop in Rust;
* a workspace map of 10^5 poses from Python, from the CLI (wall time of the process: start,
  model, map, output) and in Rust in one process (the map alone);
* ``BoxQp.resolve`` at n = 24 from Python, against ``BoxQp::resolve`` in Rust.

Each figure is the best of ``--repeat`` rounds, and each round runs the Python calls, the
Rust example and the CLI one after the other (the machine is shared: the minimum is the
least disturbed figure, and alternating spreads a burst of load over both sides).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import cdpr

REPO = Path(__file__).resolve().parents[2]
HOME = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
WORKSPACE = dict(grid=(50, 40, 50), bounds=(-3.0, 3.0, -2.0, 2.0, 0.2, 2.6), tension_max=260.0)


def best(repeat, f):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def cargo_build():
    subprocess.run(["cargo", "build", "--release", "--bin", "cdpr"], cwd=REPO, check=True)
    subprocess.run(["cargo", "build", "--release", "-p", "cdpr-py", "--example", "rust_timing"],
                   cwd=REPO, check=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="rounds (default 5)")
    parser.add_argument("--no-build", action="store_true",
                        help="use the CLI and the Rust example already in target/release")
    args = parser.parse_args()
    repeat = max(1, args.repeat)
    if not args.no_build:
        cargo_build()
    cli = REPO / "target" / "release" / "cdpr"
    rust_timing = REPO / "target" / "release" / "examples" / "rust_timing"

    robot = cdpr.Robot.load("hrpcable")
    rng = np.random.default_rng(1)
    k = 100_000
    poses = HOME + rng.uniform(-1, 1, size=(k, 6)) * [2.0, 1.5, 0.5, 0.2, 0.2, 0.2]
    n = 24
    a = rng.standard_normal((n, n))
    h = a @ a.T + n * np.eye(n)
    lo, hi = -np.ones(n), np.ones(n)
    ds = [rng.standard_normal(n) * 10 for _ in range(2000)]

    pose = poses[0].copy()
    calls = 20_000
    grid = ",".join(str(v) for v in WORKSPACE["grid"])
    bounds = ",".join(repr(v) for v in WORKSPACE["bounds"])
    cmd = [str(cli), "workspace", "--robot", "hrpcable", "--tension-max", "260",
           "--grid", grid, "--bounds", bounds]
    ws = robot.workspace(**WORKSPACE)
    assert np.array_equal(robot.ik(poses[:100]), np.array([robot.ik(p) for p in poses[:100]]))
    qp = cdpr.qp.BoxQp(n)
    qp.solve(h, ds[0], lo, hi)

    def run_cli():
        done = subprocess.run(cmd, check=True, capture_output=True, text=True)
        assert json.loads(done.stdout)["inside"] == ws.inside_count

    def resolves():
        for d in ds:
            qp.resolve(d=d)

    # The rounds alternate the Python calls, the Rust example and the CLI, so that a burst
    # of load from the other users of the machine hits both sides of each comparison.
    figures = {}

    def keep(name, value):
        figures[name] = min(figures.get(name, float("inf")), value)

    with tempfile.TemporaryDirectory() as tmp:
        poses_file = Path(tmp) / "poses.f64"
        poses.astype("<f8").tofile(poses_file)
        qp_file = Path(tmp) / "qp.json"
        qp_file.write_text(json.dumps({"H": h.tolist(), "lo": lo.tolist(), "hi": hi.tolist(),
                                       "d": [d.tolist() for d in ds]}))
        for _ in range(repeat):
            keep("scalar", best(1, lambda: [robot.ik(pose) for _ in range(calls)]) / calls)
            keep("vector", best(1, lambda: robot.ik(poses)) / k)
            keep("ws_py", best(1, lambda: robot.workspace(**WORKSPACE)))
            keep("ws_cli", best(1, run_cli))
            keep("resolve", best(1, resolves) / len(ds))
            out = subprocess.run([str(rust_timing), str(poses_file), str(qp_file), "3", grid,
                                  bounds, repr(WORKSPACE["tension_max"])],
                                 check=True, capture_output=True, text=True)
            for key, value in json.loads(out.stdout).items():
                keep(key, value)
    rust = figures
    assert rust["workspace_inside"] == ws.inside_count
    scalar, vector, ws_py, ws_cli, resolve = (
        figures[key] for key in ("scalar", "vector", "ws_py", "ws_cli", "resolve"))

    us = 1e6
    rows = [
        ("`Robot.ik`, one pose", f"{scalar * us:.2f} us / call",
         f"{rust['ik_cable_geometry_ns'] / 1e3:.2f} us", f"overhead {scalar * us - rust['ik_cable_geometry_ns'] / 1e3:.2f} us (target <= 2 us)"),
        (f"`Robot.ik`, ({k}, 6) array", f"{vector * 1e9:.0f} ns / pose",
         f"{rust['ik_rows_ns']:.0f} ns / pose", f"ratio {vector * 1e9 / rust['ik_rows_ns']:.2f} (target <= 1.5)"),
        (f"`Robot.workspace`, {ws.points} poses", f"{ws_py * 1e3:.0f} ms",
         f"{ws_cli * 1e3:.0f} ms (`cdpr workspace`, the process)", f"ratio {ws_py / ws_cli:.2f} (target <= 1.10)"),
        (f"`Robot.workspace`, {ws.points} poses", f"{ws_py * 1e3:.0f} ms",
         f"{rust['workspace_ns'] / 1e6:.0f} ms (`evaluate_grid` in process)", f"ratio {ws_py * 1e9 / rust['workspace_ns']:.2f}"),
        (f"`BoxQp.resolve`, n = {n}", f"{resolve * us:.2f} us / call",
         f"{rust['resolve_ns'] / 1e3:.2f} us", f"overhead {resolve * us - rust['resolve_ns'] / 1e3:.2f} us"),
    ]
    print(f"cdpr {cdpr.__version__}, Python {platform.python_version()}, numpy {np.__version__}, "
          f"{os.cpu_count()} CPUs, best of {repeat}")
    print(f"Rust, fixed-size Robot<6, 8> IK for reference: {rust['ik_fixed_ns']:.0f} ns / pose; "
          f"plain cable_geometry loop on DynRobot: {rust['ik_cable_geometry_ns']:.0f} ns / pose")
    print()
    print("| call | Python | Rust | |")
    print("|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
