"""Draw the packaged floor plans and two generated ones into ``docs/figures/`` for ``docs/floor_plans.md``.

Run from the repository root: ``python docs/make_plan_figures.py``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from uav_envs.maps import FloorPlan, generate_floor_plan, load_floor_plan, packaged_floor_plans
from uav_envs.maps.plot import plot_floor_plan

OUT = Path(__file__).resolve().parent / "figures"

#: The height each plan is drawn at [m]; the SAFMC arena at its mission height (window open).
HEIGHTS = {"safmc2013": 1.5}


def save(plan: FloorPlan, name: str, height: float) -> Path:
    """Plot one plan and write ``docs/figures/plan_<name>.png``."""
    ax = plot_floor_plan(plan, height=height)
    path = OUT / f"plan_{name}.png"
    ax.figure.savefig(path, dpi=110)
    plt.close(ax.figure)
    return path


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for name in packaged_floor_plans():
        print(save(load_floor_plan(name), name, HEIGHTS.get(name, 1.0)))
    print(save(generate_floor_plan(0), "generated_seed0", 1.0))
    print(save(generate_floor_plan(1, corridor=False, n_rooms=5), "generated_seed1_no_corridor", 1.0))


if __name__ == "__main__":
    main()
