"""Shapes and dtypes, exceptions for bad input, vectorised calls against loops, the GIL."""

from __future__ import annotations

import sys
import threading

import numpy as np
import pytest

import cdpr

HOME = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def robot():
    return cdpr.Robot.load("hrpcable")


@pytest.fixture(scope="module")
def planar():
    return cdpr.Robot.load("planar4")


def test_properties(robot, planar):
    assert (robot.dof, robot.cables, robot.motion_pattern) == (6, 8, "3T3R")
    assert (planar.dof, planar.cables, planar.motion_pattern) == (3, 4, "2T1R")
    for value, shape in [(robot.anchors, (8, 3)), (robot.attachments, (8, 3)),
                         (robot.tension_min, (8,)), (robot.tension_max, (8,)),
                         (robot.com, (3,)), (robot.inertia, (3, 3)), (robot.gravity, (3,))]:
        assert value.shape == shape and value.dtype == np.float64
    assert robot.tension_min.tolist() == [100.0] * 8
    assert robot.tension_max.tolist() == [400.0] * 8
    assert robot.mass == pytest.approx(23.0305)
    assert "hrpcable" in repr(robot).lower()


def test_shapes_and_dtypes(robot, planar):
    assert robot.ik(HOME).shape == (8,) and robot.ik(HOME).dtype == np.float64
    assert robot.ik(np.tile(HOME, (5, 1))).shape == (5, 8)
    assert robot.ik(np.zeros((0, 6))).shape == (0, 8)
    assert robot.wrench_matrix(HOME).shape == (6, 8)
    assert planar.wrench_matrix([0.0, 0.0, 0.0]).shape == (3, 4)
    fk = robot.fk(robot.ik(HOME))
    assert fk.pose.shape == (6,) and fk.pose.dtype == np.float64
    assert isinstance(fk.converged, bool) and isinstance(fk.iterations, int)
    dyn = robot.dynamics(HOME, np.zeros(6))
    assert dyn.mass.shape == (6, 6) and dyn.coriolis.shape == (6,) and dyn.gravity.shape == (6,)
    td = robot.tension_distribution(HOME)
    assert td.tensions.shape == (8,) and td.tensions.dtype == np.float64
    assert td.status == "feasible" and td.feasible
    ws = robot.workspace(grid=(3, 2, 4), bounds=(-1, 1, -1, 1, 0.5, 1.5),
                         metrics=["capacity_margin", "tension_margin", "condition_number"])
    assert ws.positions.shape == (24, 3) and ws.inside.shape == (24,)
    assert ws.inside.dtype == np.bool_ and ws.shape == (3, 2, 4)
    assert set(ws.metrics) == {"capacity_margin", "tension_margin", "condition_number"}
    assert all(v.shape == (24,) for v in ws.metrics.values())
    sol = cdpr.qp.solve(np.eye(3), [1.0, -2.0, 0.5], [-1] * 3, [1] * 3)
    assert sol.x.shape == (3,) and sol.multipliers.shape == (3,)
    assert sol.active.dtype.kind == "u"


def test_lists_and_int_arrays_are_accepted(robot):
    assert robot.ik([0, 0, 1, 0, 0, 0]).tolist() == robot.ik(HOME).tolist()
    assert robot.ik(np.array([0, 0, 1, 0, 0, 0])).tolist() == robot.ik(HOME).tolist()
    strided = np.zeros((6, 2))
    strided[:, 0] = HOME
    assert robot.ik(strided[:, 0]).tolist() == robot.ik(HOME).tolist()


def test_dynamics_against_the_rigid_body(robot):
    # At rest and R = I the translational block of M is m I, and the gravity term is the
    # weight m g0 (M tdot + C t = g + W tau + w).
    dyn = robot.dynamics(HOME)
    assert np.allclose(dyn.mass[:3, :3], robot.mass * np.eye(3), rtol=0, atol=1e-12)
    assert np.allclose(dyn.mass, dyn.mass.T, rtol=0, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(dyn.mass) > 0)
    assert dyn.coriolis.tolist() == [0.0] * 6
    assert dyn.gravity.tolist() == robot.gravity_wrench(HOME).tolist()
    assert dyn.gravity[:3].tolist() == (robot.mass * robot.gravity).tolist()
    # A spinning body with its centre of mass at the origin: C t = [0; w x (I w)] at R = I.
    model = robot.to_dict()
    model["platform"]["com"] = [0.0, 0.0, 0.0]
    model["platform"]["inertia"] = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]
    body = cdpr.Robot.from_dict(model)
    w = np.array([0.5, -0.2, 0.1])
    spin = body.dynamics(HOME, np.concatenate([np.zeros(3), w]))
    assert spin.coriolis[:3].tolist() == [0.0] * 3
    assert np.allclose(spin.coriolis[3:], np.cross(w, np.diag([1.0, 2.0, 3.0]) @ w),
                       rtol=0, atol=1e-14)
    assert np.any(spin.coriolis != 0)


def test_tension_distribution_balances_the_wrench(robot):
    pose = np.array([0.3, -0.2, 1.1, 0.05, -0.04, 0.1])
    td = robot.tension_distribution(pose, method="qp")
    w = robot.wrench_matrix(pose)
    assert np.linalg.norm(w @ td.tensions + robot.gravity_wrench(pose)) < 1e-9
    assert td.residual < 1e-9
    # Limits that cannot hold the weight: an answer, not an error.
    tight = robot.tension_distribution(pose, tension_min=0, tension_max=5)
    assert not tight.feasible and tight.status in ("infeasible", "limits_violated")
    assert np.all(tight.tensions <= 5)


def test_fk_recovers_the_pose(robot):
    truth = np.array([0.3, -0.2, 1.1, 0.05, -0.04, 0.1])
    fk = robot.fk(robot.ik(truth))
    assert fk.converged and fk.status == "converged"
    assert np.max(np.abs(fk.pose - truth)) < 1e-7


def test_vectorised_ik_equals_the_loop(robot, planar):
    rng = np.random.default_rng(7)
    poses = HOME + rng.uniform(-0.3, 0.3, size=(500, 6)) * [3, 3, 1, 0.3, 0.3, 0.3]
    many = robot.ik(poses)
    assert np.array_equal(many, np.array([robot.ik(p) for p in poses]))
    ipanema = cdpr.Robot.load("ipanema1")
    small = rng.uniform(-0.2, 0.2, size=(50, 6)) * [1, 1, 1, 0.2, 0.2, 0.2]
    assert np.array_equal(ipanema.ik(small, model="pulley"),
                          np.array([ipanema.ik(p, model="pulley") for p in small]))
    flat = rng.uniform(-0.1, 0.1, size=(40, 3))
    assert np.array_equal(planar.ik(flat), np.array([planar.ik(p) for p in flat]))


def test_workspace_metrics_against_single_poses(robot):
    ws = robot.workspace(grid=(4, 1, 3), bounds=(-2, 2, 0, 0, 0.5, 2.0), tension_max=260,
                         metrics=["capacity_margin"])
    for k, (inside, position) in enumerate(zip(ws.inside, ws.positions)):
        pose = np.concatenate([position, np.zeros(3)])
        td = robot.tension_distribution(pose, tension_max=260)
        # Wrench-feasible means the QP finds balancing tensions within the limits.
        assert bool(inside) == td.feasible, k
        assert (ws.metrics["capacity_margin"][k] >= 0) == bool(inside), k
    assert ws.inside.reshape(ws.shape, order="F")[:, 0, :].shape == (4, 3)


BAD_POSES = [
    ([0.0, 0.0, np.nan, 0.0, 0.0, 0.0], r"pose\[2\]"),
    ([0.0, 0.0, np.inf, 0.0, 0.0, 0.0], r"pose\[2\]"),
    ([0.0, 0.0, 1.0], r"pose"),
    ([[0.0] * 5], r"pose"),
    ("abc", r"pose"),
]


@pytest.mark.parametrize("pose,match", BAD_POSES)
def test_bad_poses_raise_value_error(robot, pose, match):
    for call in (robot.ik, robot.wrench_matrix, robot.dynamics, robot.tension_distribution,
                 robot.gravity_wrench):
        with pytest.raises(ValueError, match=match):
            call(pose)


def test_bad_arguments_name_the_field(robot):
    cases = [
        (lambda: robot.ik(HOME, model="rope"), "model"),
        (lambda: robot.ik(np.tile(HOME, (3, 1)) * [1, 1, 1, 1, 1, np.nan]), r"pose\[0\]"),
        (lambda: robot.fk([1.0] * 7), "lengths"),
        (lambda: robot.fk([1.0] * 7 + [np.nan]), r"lengths\[7\]"),
        (lambda: robot.fk(robot.ik(HOME), guess=[0, 0, 1]), "guess"),
        (lambda: robot.dynamics(HOME, [0.0] * 5), "twist"),
        (lambda: robot.tension_distribution(HOME, method="magic"), "method"),
        (lambda: robot.tension_distribution(HOME, tension_min=-1), "tension_min"),
        (lambda: robot.tension_distribution(HOME, tension_min=[100] * 7), "tension_min"),
        (lambda: robot.tension_distribution(HOME, tension_min=300, tension_max=200), "tension_max"),
        (lambda: robot.tension_distribution(HOME, wrench=[1.0] * 4), "wrench"),
        (lambda: robot.tension_distribution(HOME, wrench=[np.nan] * 6), r"wrench\[0\]"),
        (lambda: robot.workspace(grid=(0, 1, 1), bounds=(0, 1, 0, 1, 0, 1)), r"grid\[0\]"),
        (lambda: robot.workspace(grid=(2, 2), bounds=(0, 1, 0, 1, 0, 1)), "grid"),
        (lambda: robot.workspace(grid=(2, 2, 2), bounds=(0, 1, 0, 1, 0)), "bounds"),
        (lambda: robot.workspace(grid=(2, 2, 2), bounds=(1, 0, 0, 1, 0, 1)), "bounds"),
        (lambda: robot.workspace(grid=(2, 2, 2), bounds=(0, 1, 0, 1, 0, 1), criterion="x"), "criterion"),
        (lambda: robot.workspace(grid=(2, 2, 2), bounds=(0, 1, 0, 1, 0, 1), metrics=["x"]), "metrics"),
        (lambda: robot.workspace(grid=(2, 2, 2), bounds=(0, 1, 0, 1, 0, 1), orientation=[0, 0]), "orientation"),
        (lambda: robot.workspace(grid=(2, 2, 2), bounds=(0, 1, 0, 1, 0, 1), tension_min=500), "tension"),
    ]
    for k, (call, match) in enumerate(cases):
        with pytest.raises(ValueError, match=match):
            call()
            pytest.fail(f"case {k} did not raise")


def test_qp_bad_input():
    good = dict(H=np.eye(2), d=[1.0, 1.0], lo=[0, 0], hi=[1, 1])
    cases = [
        (dict(good, H=[[1.0, 0.5], [0.0, 1.0]]), "symmetric"),
        (dict(good, H=[[1.0, 2.0], [2.0, 1.0]]), "positive definite"),
        (dict(good, H=np.ones((2, 3))), "H"),
        (dict(good, H=[[1.0, np.nan], [np.nan, 1.0]]), r"H\[0\]\[1\]"),
        (dict(good, d=[1.0]), "`d`"),
        (dict(good, d=[1.0, np.inf]), r"d\[1\]"),
        (dict(good, lo=[2, 0]), r"lo\[0\]"),
        (dict(good, lo=[np.nan, 0]), r"lo\[0\]"),
        (dict(good, A=[[1.0, 1.0]]), "`b`"),
        (dict(good, A=[[1.0, 1.0, 1.0]], b=[1.0]), "`A`"),
    ]
    for kwargs, match in cases:
        with pytest.raises(ValueError, match=match):
            cdpr.qp.solve(**kwargs)
    qp = cdpr.qp.BoxQp(2)
    with pytest.raises(ValueError, match="before any"):
        qp.resolve(d=[1.0, 1.0])
    with pytest.raises(ValueError, match="capacity"):
        qp.solve(np.eye(3), [0.0] * 3)
    qp.solve(**good)
    with pytest.raises(ValueError, match=r"d"):
        qp.resolve(d=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="warm"):
        qp.resolve(warm="hot")


def test_box_qp_resolve_equals_cold_solves():
    rng = np.random.default_rng(3)
    n = 24
    a = rng.standard_normal((n, n))
    h = a @ a.T + n * np.eye(n)
    lo, hi = -np.ones(n), np.ones(n)
    qp = cdpr.qp.BoxQp(n)
    qp.solve(h, rng.standard_normal(n) * 10, lo, hi)
    for _ in range(20):
        d = rng.standard_normal(n) * 10
        warm = qp.resolve(d=d)
        cold = cdpr.qp.solve(h, d, lo, hi)
        assert warm.status == cold.status == "optimal"
        assert np.allclose(warm.x, cold.x, rtol=0, atol=1e-12)
        assert warm.active.tolist() == cold.active.tolist()
    tighter = qp.resolve(hi=0.5 * np.ones(n))
    assert np.all(tighter.x <= 0.5) and np.all(tighter.x >= -1)


def test_model_errors(tmp_path):
    with pytest.raises(cdpr.ModelError, match="no such file") as e:
        cdpr.Robot.load(tmp_path / "missing.toml")
    assert isinstance(e.value, ValueError)
    bad = tmp_path / "bad.toml"
    bad.write_text("format = 1\nname = \"x\"\nmotion_pattern = \"3T3R\"\ncables = [\n")
    with pytest.raises(cdpr.ModelError) as e:
        cdpr.Robot.load(bad)
    assert e.value.file == str(bad) and e.value.line is not None and e.value.kind == "Parse"
    with pytest.raises(cdpr.ModelError, match="unknown model file type"):
        cdpr.Robot.load(__file__)
    model = cdpr.Robot.load("hrpcable").to_dict()
    model["platform"]["mass"] = -1.0
    with pytest.raises(cdpr.ModelError, match="platform.mass") as e:
        cdpr.Robot.from_dict(model)
    assert e.value.field == "platform.mass"
    model = cdpr.Robot.load("hrpcable").to_dict()
    model["cables"][2]["tension_max"] = 10.0
    with pytest.raises(cdpr.ModelError, match="cable 3") as e:
        cdpr.Robot.from_dict(model)
    assert e.value.cable == 3
    model = cdpr.Robot.load("hrpcable").to_dict()
    model["cables"][0]["anchor"] = [0.0, float("nan"), 1.0]
    with pytest.raises(cdpr.ModelError):
        cdpr.Robot.from_dict(model)
    model = cdpr.Robot.load("hrpcable").to_dict()
    model["colour"] = "blue"
    with pytest.raises(cdpr.ModelError, match="colour"):
        cdpr.Robot.from_dict(model)
    with pytest.raises(ValueError, match="dict"):
        cdpr.Robot.from_dict([1, 2])


def test_from_dict_takes_numpy_arrays_and_save_round_trips(tmp_path):
    robot = cdpr.Robot.load("hrpcable")
    model = robot.to_dict()
    model["cables"][0]["anchor"] = np.array(model["cables"][0]["anchor"])
    assert cdpr.Robot.from_dict(model).to_dict() == robot.to_dict()
    for ext in ("toml", "json"):
        path = tmp_path / f"robot.{ext}"
        robot.save(path)
        assert cdpr.Robot.load(path).to_dict() == robot.to_dict()


def test_simulate_bad_input(robot):
    cases = [
        (dict(scenario="nowhere"), "nowhere"),
        (dict(scenario=42), "scenario"),
        (dict(scenario="reduced", controller="pid"), "controller"),
        (dict(scenario="reduced", dt=-0.01), "dt"),
        (dict(scenario="reduced", dt=float("nan")), "dt"),
        (dict(scenario="reduced", hp=0), "hp"),
        (dict(scenario="reduced", seed=-1), "seed"),
        (dict(scenario={"format": 1, "name": "x"}), "scenario"),
        (dict(scenario={"format": 1, "name": "x", "tension_min": 100, "tension_max": 50,
                        "start": [0, 0, 1, 0, 0, 0]}), "tension"),
        (dict(scenario={"format": 1, "name": "x", "tension_min": 100, "tension_max": 400,
                        "start": [0, 0, 1, 0, 0, 0], "colour": 1}), "colour"),
        (dict(scenario={"format": 1, "name": "x", "tension_min": 100, "tension_max": 400,
                        "start": [0, 0, 1]}), "start"),
    ]
    for kwargs, match in cases:
        with pytest.raises(ValueError, match=match):
            cdpr.simulate(robot, **kwargs)
    with pytest.raises(ValueError, match="robot"):
        cdpr.simulate(3.5, "reduced")


def test_simulate_a_dict_scenario(robot):
    scenario = {
        "format": 1, "name": "hover", "tension_min": 100.0, "tension_max": 400.0,
        "start": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], "initial_dwell": 0.3,
        "segments": [{"to": [0.1, 0.0, 1.0, 0.0, 0.0, 0.0], "duration": 0.4, "dwell": 0.1}],
    }
    run = cdpr.simulate(robot, scenario, "mpc")
    assert run.scenario == "hover" and run.controller == "mpc"
    k = run.time.shape[0]
    assert run.desired_pose.shape == run.true_pose.shape == run.estimated_pose.shape == (k, 6)
    assert run.commanded_tensions.shape == run.measured_tensions.shape == (k, 8)
    assert run.max_translation_error_mm < 5
    assert run.desired_pose[-1, 0] == pytest.approx(0.1)
    assert run.supervisor_trip is None and run.max_translation_error_after_payload_mm is None
    # The seed drives the sensor noise only; the same seed gives the same run.
    again = cdpr.simulate(robot, scenario, "mpc")
    assert np.array_equal(again.true_pose, run.true_pose)


def _progress_during(call):
    """Whether another Python thread runs while ``call()`` does.

    The switch interval is made so long that the interpreter never takes the GIL from the
    main thread by itself: the worker, woken just before the call, then runs only if the
    main thread gives the GIL up. A call that releases it lets the worker finish its piece
    of Python work before the call returns (the call waits for the GIL to come back); a
    call that keeps it leaves the work undone until the main thread blocks, after the
    flag has been read.
    """
    start, done = threading.Event(), threading.Event()

    def worker():
        start.wait()
        total = 0
        for i in range(2000):
            total += i
        done.set()

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        t = threading.Thread(target=worker)
        t.start()
        start.set()
        call()
        finished = done.is_set()
        t.join()
    finally:
        sys.setswitchinterval(interval)
    return finished


def test_the_gil_probe_sees_a_call_that_holds_the_gil():
    # A C call that keeps the GIL (sorting ints calls no Python code): the probe says no.
    numbers = list(range(3_000_000, 0, -1))
    assert not _progress_during(lambda: sorted(numbers))


def test_long_calls_release_the_gil(robot):
    big = dict(grid=(60, 1, 60), bounds=(-3, 3, 0, 0, 0.3, 2.5), tension_max=260)
    assert _progress_during(lambda: robot.workspace(**big))
    poses = np.tile(HOME, (200_000, 1))
    assert _progress_during(lambda: robot.ik(poses))
    assert _progress_during(lambda: cdpr.simulate(robot, "reduced", quick=True))


def _public(obj):
    return [name for name in dir(obj) if not name.startswith("_")]


def test_every_public_function_has_a_docstring():
    import inspect

    missing = []
    for module in (cdpr, cdpr.qp):
        for name in _public(module):
            value = getattr(module, name)
            if inspect.ismodule(value) or name == "annotations":
                continue
            if not (value.__doc__ or "").strip():
                missing.append(f"{module.__name__}.{name}")
            if inspect.isclass(value) and not issubclass(value, BaseException):
                for attr in _public(value):
                    if not (getattr(value, attr).__doc__ or "").strip():
                        missing.append(f"{module.__name__}.{name}.{attr}")
    assert missing == []


def test_the_stubs_name_every_item_of_the_extension():
    import ast
    from pathlib import Path

    stub = ast.parse((Path(cdpr.__file__).parent / "_cdpr.pyi").read_text())
    classes = {n.name: n for n in stub.body if isinstance(n, ast.ClassDef)}
    functions = {n.name for n in stub.body if isinstance(n, ast.FunctionDef)}
    for name in dir(cdpr._cdpr):
        value = getattr(cdpr._cdpr, name)
        if name.startswith("__"):
            continue
        if isinstance(value, type):
            assert name in classes, name
            members = {n.name for n in classes[name].body if isinstance(n, ast.FunctionDef)}
            members |= {n.target.id for n in classes[name].body if isinstance(n, ast.AnnAssign)}
            if not issubclass(value, BaseException):
                for attr in _public(value):
                    assert attr in members, f"{name}.{attr}"
        elif callable(value):
            assert name in functions, name


def test_simulate_takes_the_models_limits_without_the_scenarios(robot):
    scenario = {
        "format": 1, "name": "hold", "start": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        "initial_dwell": 0.2,
    }
    run = cdpr.simulate(robot, scenario, "baseline")
    assert run.tension_limits_source == "model"
    assert run.tension_min_limit == min(robot.tension_min)
    assert run.tension_max_limit == max(robot.tension_max)
    capped = cdpr.simulate(robot, dict(scenario, tension_max=300.0), "baseline")
    assert capped.tension_limits_source == "scenario"
    assert capped.tension_max_limit == 300.0
