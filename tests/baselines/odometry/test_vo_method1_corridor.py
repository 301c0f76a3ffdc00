"""Visual odometry method 1 in the loop: a short corridor flight scored against ``info["state"]``.

The flight and the scoring are those of ``docs/vo_method1_corridor.py`` (forward camera, the
UTM-30LX and the vertical height scanner, noise on, 0.5 m/s down the ``corridor`` plan); the error
is the method-1 body velocity less the true mean body velocity over each frame pair, from the
simulator's state. The bounds are about twice what was measured: 40 s flights of seeds 0-2
(``python docs/vo_method1_corridor.py --height-laser``) gave a median ``|e|`` of 0.19 m/s along the
optical axis and 0.07 m/s across it and a direction error of the unscaled pairs of 10 deg median;
this 3 s flight (seed 0, the first seconds of the run, when the pitch of the acceleration also
puts the horizontal laser's forward beams on the floor in view) gave 60 % of the pairs scaled, a
median ``|e|`` of (0.26, 0.07, 0.09) m/s and 6 deg. A broken derotation, depth association or
scale fails them.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[3] / "docs" / "vo_method1_corridor.py"


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("vo_method1_corridor", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_method1_body_velocity_on_a_corridor_flight_against_the_true_state() -> None:
    run = _script().fly_corridor(seed=0, seconds=3.0, speed=0.5, height_laser=True, settle=2.0)
    assert not run.crash
    assert run.n_pairs >= 20
    # The vehicle really flew forward down the corridor (the truth; the speed is still ramping up).
    assert 0.15 <= float(np.median(run.true_mean[:, 0])) <= 0.8
    assert run.scaled.mean() >= 0.3
    med = np.median(np.abs(run.err), axis=0)
    assert med[0] <= 0.5  # along the optical axis (body x), the weak direction
    assert med[1] <= 0.15
    assert med[2] <= 0.18
    # Pairs without enough laser depth give a direction only; it points along the motion.
    if run.dir_err.size:
        assert math.degrees(float(np.median(run.dir_err))) <= 25.0
