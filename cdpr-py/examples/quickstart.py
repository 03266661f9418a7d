"""Quick start: HRPCable from IK to the reduced-limits experiment.

    pip install ./cdpr-py            # from a clone of the repository
    python cdpr-py/examples/quickstart.py

Loads the HRPCable preset, computes the cable lengths and a tension distribution at a pose,
maps the static workspace with the 260 N limit of the paper's second experiment, simulates
that experiment with the MPC (the short version; pass --full for the 38 s path), and plots
the tensions if matplotlib is installed.
"""

from __future__ import annotations

import sys

import numpy as np

import cdpr


def main() -> None:
    robot = cdpr.Robot.load("hrpcable")
    print(robot)

    pose = np.array([-1.5, 0.0, 1.5, 0.0, 0.0, 0.0])  # m, rad (Euler XYZ)
    print("cable lengths (m):", np.round(robot.ik(pose), 4))

    td = robot.tension_distribution(pose, method="qp", tension_max=260.0)
    print(f"tensions at {pose[:3]} with tau <= 260 N: feasible={td.feasible}, "
          f"status={td.status}, tau = {np.round(td.tensions, 1)} N")

    ws = robot.workspace(grid=(60, 1, 40), bounds=(-3, 3, 0, 0, 0.3, 2.5),
                         tension_max=260.0, metrics=["capacity_margin"])
    print(f"static workspace in the xz plane, tau <= 260 N: {ws.inside_count} of "
          f"{ws.points} positions, {ws.volume:.2f} m^2")

    run = cdpr.simulate(robot, "reduced", "mpc", quick="--full" not in sys.argv)
    print(f"reduced limits, MPC: max error {run.max_translation_error_mm:.1f} mm, "
          f"{run.max_orientation_error_deg:.2f} deg; commanded tensions "
          f"{run.commanded_tension_min:.1f}..{run.commanded_tension_max:.1f} N "
          f"(limit {run.tension_max_limit:.0f} N)")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return
    fig, ax = plt.subplots(figsize=(8, 4))
    for i in range(robot.cables):
        ax.plot(run.time, run.measured_tensions[:, i], label=f"cable {i + 1}")
    ax.axhline(run.tension_max_limit, color="k", linestyle="--", label="limit")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("measured tension (N)")
    ax.set_title("HRPCable, reduced limits, MPC")
    ax.legend(ncol=3, fontsize="small")
    fig.tight_layout()
    fig.savefig("quickstart_tensions.png", dpi=120)
    print("wrote quickstart_tensions.png")


if __name__ == "__main__":
    main()
