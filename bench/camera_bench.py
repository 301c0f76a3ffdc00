"""Cost of one camera frame (TinyRenderer, grey, with pixel noise) at 160 x 120 and 320 x 240.

The scene is the packaged ``corner`` floor plan (textured floor, two walls): a forward camera
at the hover start, 1 m up, looks into the corner, so floor and both walls fill the image. One
frame is :meth:`uav_envs.sensors.camera.Camera.sample`: the view matrix, ``getCameraImage``,
the grey conversion and the noise.

Run on its own with ``python -m bench.camera_bench`` or with the others through ``uav-bench``.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from uav_envs.sensors.base import SensorContext
from uav_envs.sensors.camera import Camera
from uav_envs.state import VehicleState
from uav_envs.world import World

#: Frames rendered in each timed repeat (their mean is one repeat's figure).
FRAMES_PER_REPEAT = 5

#: Resolutions benchmarked ``(width, height)`` [px].
RESOLUTIONS: tuple[tuple[int, int], ...] = ((160, 120), (320, 240))


def frame_ms(world: World, width: int, height: int, repeats: int = 7) -> float:
    """Median time of one camera frame [ms].

    Args:
        world: The world to render.
        width: Image width [px].
        height: Image height [px].
        repeats: Timed repeats the median is taken over.

    Returns:
        Median milliseconds per frame.
    """
    camera = Camera("FireFly", mount="forward", width=width, height=height)
    camera.reset(np.random.default_rng(0))
    start = world.plan.start()
    # Face the corner at the origin from the hover start, with a slight bank and pitch.
    yaw = math.atan2(-start.position[1], -start.position[0])
    state = VehicleState.from_euler(
        position=(start.position[0], start.position[1], -start.height), euler=(0.03, -0.05, yaw)
    )
    ctx = SensorContext(t=0.0, world=world, state=state)
    camera.sample(ctx)  # warm-up: first use of the texture
    times: list[float] = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(FRAMES_PER_REPEAT):
            camera.sample(ctx)
        times.append((time.perf_counter() - t0) / FRAMES_PER_REPEAT)
    return 1e3 * statistics.median(times)


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median milliseconds per camera frame.

    Args:
        repeats: Timed repeats each median is taken over.

    Returns:
        ``{"camera_160x120_ms": ..., "camera_320x240_ms": ...}``.
    """
    world = World("corner")
    try:
        return {f"camera_{w}x{h}_ms": frame_ms(world, w, h, repeats) for w, h in RESOLUTIONS}
    finally:
        world.close()


if __name__ == "__main__":
    for key, value in benchmarks().items():
        print(f"{key}  {value:8.3f} ms")
