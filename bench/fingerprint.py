"""Trajectory fingerprints of every registered environment, to show that a change kept behaviour.

For each registered id and a few keyword variants (camera, height laser, wind, domain
randomisation, noise off), the environment is reset with a fixed seed and flown for a fixed
number of steps with seeded random sticks around the airframe's trim; every observation entry,
``info["state"]``, ``info["t"]``, the sample times and the reward terms of every step are hashed
(SHA-256 over the raw bytes of float64 / the observation dtypes). Two runs of the same code give
the same digests; a refactoring that keeps behaviour to the bit keeps them too::

    python -m bench.fingerprint --json before.json
    # ... change the code ...
    python -m bench.fingerprint --json after.json --compare before.json

``--env-kwargs`` adds keywords to every run, for example ``'{"params": "thesis_equations"}'`` to
check that a named option reproduces the trajectories of a tree from before a change of default.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

import uav_envs

#: Keyword variants flown for every id, by label.
VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "wind": {"wind": 0.3},
    "camera_down": {"camera": "down"},
    "height_laser_dr": {"height_laser": True, "domain_randomization": True},
    "noise_off_forward": {"noise": False, "camera": "forward"},
}
#: Control steps per run (ids with a camera fly fewer).
STEPS = 150
CAMERA_STEPS = 30


def _update(h: Any, value: Any) -> None:
    if isinstance(value, dict):
        for k in sorted(value):
            h.update(str(k).encode())
            _update(h, value[k])
    elif isinstance(value, np.ndarray):
        h.update(str(value.dtype).encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, bool | str):
        h.update(repr(value).encode())
    elif isinstance(value, int | float | np.floating | np.integer):
        h.update(np.float64(value).tobytes())
    else:
        h.update(repr(value).encode())


def fingerprint(env_id: str, kwargs: dict[str, Any], steps: int, seed: int = 7) -> str:
    """SHA-256 hex digest of one seeded, randomly flown episode (see the module docstring)."""
    env = gymnasium.make(env_id, **kwargs)
    h = hashlib.sha256()
    try:
        obs, info = env.reset(seed=seed)
        unwrapped: Any = env.unwrapped
        trim = np.asarray(unwrapped.airframe.trim()[0], dtype=np.float64)
        rng = np.random.default_rng(seed)
        keys = ("t", "state", "sample_time", "collision", "crash_reason", "out_of_bounds", "wind")
        _update(h, obs)
        _update(h, {k: info[k] for k in keys})
        for _ in range(steps):
            action = np.clip(trim + rng.normal(0.0, 0.05, size=4), -1, 1).astype(np.float32)
            obs, reward, terminated, truncated, info = env.step(action)
            _update(h, obs)
            _update(h, {k: v for k, v in info.items() if k in keys or k.startswith("reward_")})
            _update(h, float(reward))
            _update(h, {"terminated": bool(terminated), "truncated": bool(truncated)})
            if terminated or truncated:
                obs, info = env.reset()
                _update(h, obs)
    finally:
        env.close()
    return h.hexdigest()


def fingerprints(extra: dict[str, Any] | None = None) -> dict[str, str]:
    """``{"<id> <variant>": digest}`` for every registered id and variant.

    Args:
        extra: Keywords added to every variant's (``None`` for none).
    """
    out: dict[str, str] = {}
    for env_id in uav_envs.ENVIRONMENTS:
        for label, kwargs in VARIANTS.items():
            steps = CAMERA_STEPS if "camera" in kwargs else STEPS
            out[f"{env_id} {label}"] = fingerprint(env_id, {**kwargs, **(extra or {})}, steps)
    return out


def main(argv: list[str] | None = None) -> int:
    """Print (and optionally save or compare) the fingerprints; exit 1 when a comparison differs."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="write the digests to this file")
    parser.add_argument("--compare", type=Path, help="compare with digests saved earlier")
    parser.add_argument(
        "--env-kwargs", type=json.loads, default={}, help="JSON object of keywords added to every run"
    )
    args = parser.parse_args(argv)
    if not isinstance(args.env_kwargs, dict):
        parser.error(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
    digests = fingerprints(args.env_kwargs)
    if args.json is not None:
        args.json.write_text(json.dumps(digests, indent=1) + "\n")
    reference = json.loads(args.compare.read_text()) if args.compare is not None else {}
    differ = new = 0
    for key, digest in digests.items():
        mark = "  new" if args.compare is not None else ""
        if key in reference:
            same = reference[key] == digest
            differ += not same
            mark = "  same" if same else "  DIFFERENT"
        else:
            new += args.compare is not None
        print(f"{key:50s} {digest[:16]}{mark}")
    if args.compare is not None:
        compared = len(digests) - new
        extra = f" ({new} new, not in the reference)" if new else ""
        print(f"{compared - differ} of {compared} identical{extra}")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
