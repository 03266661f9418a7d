"""Every function against the ``cdpr`` command line on the same inputs, to the last digit:
the CLI's JSON (shortest round-trip floats) parsed by Python is compared with ``==``."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import cdpr
from conftest import csv_list

SPATIAL_POSES = [
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    [-1.5, 0.0, 1.5, 0.0, 0.0, 0.0],
    [0.3, -0.2, 1.1, 0.05, -0.04, 0.1],
    [1.2, 0.4, 0.7, -0.1, 0.08, -0.3],
]
PLANAR_POSES = [[0.0, 0.0, 0.0], [0.1, -0.05, 0.2]]


def robots_and_poses():
    for name, poses in [
        ("hrpcable", SPATIAL_POSES),
        ("ipanema1", SPATIAL_POSES[:1] + [[0.2, 0.1, 0.3, 0.02, 0.0, -0.05]]),
        ("planar4", PLANAR_POSES),
    ]:
        for pose in poses:
            yield name, pose


@pytest.mark.parametrize("name", ["hrpcable", "ipanema1", "planar4"])
def test_model_matches_convert_and_show(cli, tmp_path, name):
    robot = cdpr.Robot.load(name)
    out = tmp_path / "model.json"
    cli.run("model", "convert", name, str(out)).check_returncode()
    assert robot.to_dict() == json.loads(out.read_text())
    show = cli.json("model", "show", "--robot", name)
    assert robot.name == show["name"]
    assert robot.dof == show["dof"]
    assert robot.cables == len(show["cables"])
    assert robot.motion_pattern == show["motion_pattern"]
    assert robot.mass == show["platform"]["mass"]
    assert robot.com.tolist() == show["platform"]["com"]
    assert robot.inertia.tolist() == show["platform"]["inertia"]
    assert robot.gravity.tolist() == show["gravity"]
    assert robot.tension_min.tolist() == [c["tension_min"] for c in show["cables"]]
    assert robot.tension_max.tolist() == [c["tension_max"] for c in show["cables"]]
    width = 2 if robot.motion_pattern == "2T1R" else 3
    assert robot.anchors[:, :width].tolist() == [c["anchor"] for c in show["cables"]]
    assert robot.attachments[:, :width].tolist() == [c["attachment"] for c in show["cables"]]
    # The dict round trip is lossless.
    again = cdpr.Robot.from_dict(robot.to_dict())
    assert again.to_dict() == robot.to_dict()


@pytest.mark.parametrize("name,pose", list(robots_and_poses()))
def test_ik_and_wrench_matrix(cli, name, pose):
    robot = cdpr.Robot.load(name)
    models = ["point", "pulley"] if name == "ipanema1" else ["point"]
    for model in models:
        args = ["--robot", name, "--pose", csv_list(pose), "--model", model]
        assert robot.ik(pose, model=model).tolist() == cli.json("ik", *args)["lengths"]
        w = cli.json("wrench-matrix", *args)["W"]
        assert robot.wrench_matrix(pose, model=model).tolist() == w


@pytest.mark.parametrize("name,pose", list(robots_and_poses()))
def test_fk(cli, name, pose):
    robot = cdpr.Robot.load(name)
    lengths = robot.ik(pose)
    guesses = [None, [v + 0.05 for v in pose]]
    for guess in guesses:
        args = ["--robot", name, "--lengths", csv_list(lengths)]
        if guess is not None:
            args += ["--guess", csv_list(guess)]
        expected = cli.json("fk", *args)
        got = robot.fk(lengths, guess=guess)
        assert got.pose.tolist() == expected["pose"]
        assert got.iterations == expected["iterations"]
        assert got.residual == expected["residual"]
        assert got.converged == expected["converged"]


TD_CASES = [
    ("hrpcable", [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], 100.0, 400.0, None),
    ("hrpcable", [-1.5, 0.0, 1.5, 0.0, 0.0, 0.0], 100.0, 260.0, None),
    ("hrpcable", [0.3, -0.2, 1.1, 0.05, -0.04, 0.1], 50.0, 500.0, [10.0, -5.0, -250.0, 1.0, 2.0, -3.0]),
    ("ipanema1", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 10.0, 720.0, None),
    ("planar4", [0.05, 0.02, 0.1], 0.001, 60.0, [1.0, -2.0, 0.1]),
]


@pytest.mark.parametrize("case", TD_CASES)
@pytest.mark.parametrize("method", ["qp", "closed-form", "improved-closed-form", "puncture", "barycentric"])
def test_tension_distribution(cli, case, method):
    name, pose, lo, hi, wrench = case
    robot = cdpr.Robot.load(name)
    args = ["--robot", name, "--pose", csv_list(pose), "--method", method,
            "--tension-min", repr(lo), "--tension-max", repr(hi)]
    if wrench is not None:
        args += ["--wrench", csv_list(wrench)]
    done = cli.run("td", *args)
    if method == "barycentric" and robot.cables != robot.dof + 2:
        assert done.returncode == 2
        with pytest.raises(ValueError, match="barycentric"):
            robot.tension_distribution(pose, wrench, method, lo, hi)
        return
    assert done.returncode == 0, done.stderr
    expected = json.loads(done.stdout)
    got = robot.tension_distribution(pose, wrench=wrench, method=method, tension_min=lo, tension_max=hi)
    assert got.tensions.tolist() == expected["tensions"]
    assert got.feasible == expected["feasible"]
    assert got.residual == expected["residual"]


def test_tension_distribution_defaults_are_the_models_and_gravity(cli):
    robot = cdpr.Robot.load("hrpcable")
    pose = [0.3, -0.2, 1.1, 0.05, -0.04, 0.1]
    expected = cli.json("td", "--robot", "hrpcable", "--pose", csv_list(pose), "--method", "qp",
                        "--tension-min", "100", "--tension-max", "400")
    got = robot.tension_distribution(pose)
    assert got.tensions.tolist() == expected["tensions"]
    assert got.residual == expected["residual"]


WORKSPACE_CASES = [
    ("hrpcable", "wrench-feasible", "12,1,10", [-3, 3, 0, 0, 0.3, 2.5], None, (100, 260)),
    ("hrpcable", "wrench-feasible", "5,4,3", [-2, 2, -1, 1, 0.5, 2.0], [0.05, -0.05, 0.1], (None, None)),
    ("hrpcable", "wrench-closure", "6,3,4", [-2, 2, -1, 1, 0.5, 2.0], None, (None, None)),
    ("hrpcable", "interference", "5,3,4", [-2, 2, -1, 1, 0.5, 2.0], [0.3, 0.2, 0.5], (None, None)),
    ("planar4", "wrench-feasible", "9,7,1", [-0.4, 0.4, -0.3, 0.3, 0, 0], [0.1], (None, None)),
]


@pytest.mark.parametrize("case", WORKSPACE_CASES)
def test_workspace(cli, tmp_path, case):
    name, criterion, grid, bounds, orientation, (lo, hi) = case
    robot = cdpr.Robot.load(name)
    out = tmp_path / "ws.csv"
    args = ["--robot", name, "--grid", grid, "--bounds", csv_list(bounds),
            "--criterion", criterion, "--csv", str(out)]
    if orientation is not None:
        args += ["--orientation", csv_list(orientation)]
    if lo is not None:
        args += ["--tension-min", repr(float(lo)), "--tension-max", repr(float(hi))]
    expected = cli.json("workspace", *args)
    metrics = {"wrench-feasible": ["capacity_margin", "condition_number"],
               "wrench-closure": ["condition_number"],
               "interference": ["min_cable_distance"]}[criterion]
    got = robot.workspace(grid=[int(v) for v in grid.split(",")], bounds=bounds,
                          orientation=orientation, criterion=criterion,
                          tension_min=lo, tension_max=hi, metrics=metrics)
    assert got.points == expected["points"]
    assert got.inside_count == expected["inside"]
    assert got.volume == expected["volume"]
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == got.points
    assert got.inside.tolist() == [r["inside"] == "1" for r in rows]
    assert got.positions[:, 0].tolist() == [float(r["x"]) for r in rows]
    assert got.positions[:, 1].tolist() == [float(r["y"]) for r in rows]
    if robot.motion_pattern != "2T1R":
        assert got.positions[:, 2].tolist() == [float(r["z"]) for r in rows]
    for metric in metrics:
        want = [float(r[metric]) if r[metric] != "" else None for r in rows]
        have = [None if np.isnan(v) else v for v in got.metrics[metric].tolist()]
        assert have == want, metric


def _spd(n, seed):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    return a @ a.T + n * np.eye(n)


@pytest.mark.parametrize("n,p", [(2, 0), (6, 0), (24, 0), (8, 2), (5, 1)])
def test_qp_solve(cli, tmp_path, n, p):
    rng = np.random.default_rng(100 + n)
    h = _spd(n, n)
    d = rng.standard_normal(n) * 4
    lo = -0.5 * np.ones(n)
    hi = 0.5 * np.ones(n)
    lo[0] = -np.inf
    problem = {"H": h.tolist(), "d": d.tolist(),
               "lo": [None if np.isinf(v) else v for v in lo], "hi": hi.tolist()}
    a = b = None
    if p:
        a = rng.standard_normal((p, n))
        b = a @ (0.1 * rng.standard_normal(n))
        problem["A"], problem["b"] = a.tolist(), b.tolist()
    path = tmp_path / "qp.json"
    path.write_text(json.dumps(problem))
    expected = cli.json("qp", "--input", str(path))
    got = cdpr.qp.solve(h, d, lo, hi, A=a, b=b)
    assert got.x.tolist() == expected["x"]
    assert got.status == expected["status"]
    assert got.iterations == expected["iterations"]
    assert got.active.tolist() == expected["active"]
    assert got.multipliers.tolist() == expected["multipliers"]
    assert got.kkt == expected["kkt"]
    # The reusable solver, cold, gives the same answer.
    if p == 0:
        again = cdpr.qp.BoxQp(n).solve(h, d, lo, hi)
        assert again.x.tolist() == expected["x"]


# Measured times vary from run to run; everything else is deterministic.
TIMING_FIELDS = {"wall_s", "controller_time_median_us", "controller_time_p99_us"}


@pytest.mark.parametrize("scenario,controller", [("reduced", "mpc"), ("payload", "baseline"),
                                                 ("payload", "mpc-offset-free"),
                                                 ("demo", "baseline")])
def test_simulate(cli, tmp_path, scenario, controller):
    expected = cli.json("simulate", "--robot", "hrpcable", "--scenario", scenario,
                        "--controller", controller, "--quick", "--json",
                        "--out", str(tmp_path / "cli"))["runs"][0]
    got = cdpr.simulate(cdpr.Robot.load("hrpcable"), scenario, controller, quick=True)
    assert set(got.summary) == set(expected)
    for key, value in expected.items():
        if key not in TIMING_FIELDS:
            assert got.summary[key] == value, key
            assert getattr(got, key) == value, key
    k = got.time.shape[0]
    assert got.simulated_s == pytest.approx(got.time[-1], abs=2e-3)
    # The CSV log of the CLI holds the same series.
    log = tmp_path / "cli" / f"{scenario}_{controller}.csv"
    rows = list(csv.DictReader(log.open()))
    assert len(rows) == k
    assert [float(r["time"]) for r in rows] == got.time.tolist()
    header = list(rows[0].keys())
    for prefix, series in [("xd_", got.desired_pose), ("xe_", got.estimated_pose),
                           ("xt_", got.true_pose), ("tau_cmd_", got.commanded_tensions),
                           ("tau_meas_", got.measured_tensions)]:
        columns = [c for c in header if c.startswith(prefix)]
        assert len(columns) == series.shape[1], prefix
        table = [[float(r[c]) for c in columns] for r in rows]
        assert series.tolist() == table, prefix


HOVER_TOML = """\
format = 1
name = "hover"
tension_min = 100.0
tension_max = 300.0
start = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
initial_dwell = 0.2

[[segments]]
to = [0.2, 0.0, 1.1, 0.0, 0.0, 0.05]
duration = 0.5
dwell = 0.2

[[payloads]]
time = 0.5
mass = 2.0
"""

HOVER_DICT = {
    "format": 1, "name": "hover", "tension_min": 100.0, "tension_max": 300.0,
    "start": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], "initial_dwell": 0.2,
    "segments": [{"to": [0.2, 0.0, 1.1, 0.0, 0.0, 0.05], "duration": 0.5, "dwell": 0.2}],
    "payloads": [{"time": 0.5, "mass": 2.0}],
}


@pytest.mark.parametrize("controller", ["mpc", "baseline"])
def test_simulate_a_scenario_file_and_its_dict(cli, tmp_path, controller):
    path = tmp_path / "hover.toml"
    path.write_text(HOVER_TOML)
    expected = cli.json("simulate", "--robot", "hrpcable", "--scenario", str(path),
                        "--controller", controller, "--seed", "7", "--json",
                        "--out", str(tmp_path / "cli"))["runs"][0]
    robot = cdpr.Robot.load("hrpcable")
    from_file = cdpr.simulate(robot, path, controller, seed=7)
    from_dict = cdpr.simulate(robot, HOVER_DICT, controller, seed=7)
    assert expected["max_translation_error_after_payload_mm"] is not None
    for key, value in expected.items():
        if key not in TIMING_FIELDS:
            assert from_file.summary[key] == value, key
            assert from_dict.summary[key] == value, key
    assert np.array_equal(from_file.true_pose, from_dict.true_pose)
