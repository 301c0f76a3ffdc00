"""Cost of one camera frame (TinyRenderer, grey, with pixel noise) at 160 x 120 and 320 x 240.

The scene is the packaged ``corner`` floor plan (textured floor, two walls): a forward camera
at the hover start, 1 m up, looks into the corner, so floor and both walls fill the image. One
frame is :meth:`uav_envs.sensors.camera.Camera.sample`: the view matrix, ``getCameraImage``,
the grey conversion and the noise.

Besides ``camera_<W>x<H>_ms`` (the whole frame) the suite reports where the time goes:
``camera_<W>x<H>_render_ms`` is the ``getCameraImage`` call alone with the camera's request
(:meth:`~uav_envs.sensors.camera.Camera.image_request`), and ``camera_<W>x<H>_noise_ms`` the
pixel noise alone (:meth:`~uav_envs.sensors.camera.Camera.add_noise`); the rest of a frame
(view matrix, grey conversion) is the difference.

Run on its own with ``python -m bench.camera_bench`` or with the others through ``uav-bench``.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable

import numpy as np

from uav_envs.sensors.base import SensorContext
from uav_envs.sensors.camera import Camera
from uav_envs.state import VehicleState
from uav_envs.world import World

#: Frames rendered in each timed repeat (their mean is one repeat's figure).
FRAMES_PER_REPEAT = 5

#: Resolutions benchmarked ``(width, height)`` [px].
RESOLUTIONS: tuple[tuple[int, int], ...] = ((160, 120), (320, 240))


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    """Median over ``repeats`` of the mean time of :data:`FRAMES_PER_REPEAT` calls [ms]."""
    fn()  # warm-up (first use of the floor texture, buffer allocation)
    times: list[float] = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(FRAMES_PER_REPEAT):
            fn()
        times.append((time.perf_counter() - t0) / FRAMES_PER_REPEAT)
    return 1e3 * statistics.median(times)


def corner_view(world: World) -> VehicleState:
    """The hover start facing the corner at the origin, with a slight bank and pitch."""
    start = world.plan.start()
    yaw = math.atan2(-start.position[1], -start.position[0])
    return VehicleState.from_euler(
        position=(start.position[0], start.position[1], -start.height), euler=(0.03, -0.05, yaw)
    )


def frame_ms(world: World, width: int, height: int, repeats: int = 7) -> dict[str, float]:
    """Median time of one camera frame and of its parts [ms].

    Args:
        world: The world to render.
        width: Image width [px].
        height: Image height [px].
        repeats: Timed repeats the medians are taken over.

    Returns:
        ``{"camera_WxH_ms": frame, "camera_WxH_render_ms": getCameraImage,
        "camera_WxH_noise_ms": noise}``.
    """
    camera = Camera("FireFly", mount="forward", width=width, height=height)
    camera.reset(np.random.default_rng(0))
    state = corner_view(world)
    ctx = SensorContext(t=0.0, world=world, state=state)
    request = camera.image_request(state)
    clean = camera.render(world.client, state)
    key = f"camera_{width}x{height}"
    return {
        f"{key}_ms": median_ms(lambda: camera.sample(ctx), repeats),
        f"{key}_render_ms": median_ms(lambda: world.client.getCameraImage(**request), repeats),
        f"{key}_noise_ms": median_ms(lambda: camera.add_noise(clean), repeats),
    }


def benchmarks(repeats: int = 7) -> dict[str, float]:
    """Median milliseconds per camera frame, and of its parts.

    Args:
        repeats: Timed repeats each median is taken over.

    Returns:
        ``{"camera_160x120_ms": ..., "camera_320x240_ms": ...}`` and, for each resolution,
        ``..._render_ms`` and ``..._noise_ms``.
    """
    world = World("corner")
    try:
        results: dict[str, float] = {}
        for w, h in RESOLUTIONS:
            results.update(frame_ms(world, w, h, repeats))
        return results
    finally:
        world.close()


if __name__ == "__main__":
    for key, value in benchmarks().items():
        print(f"{key:<26}{value:8.3f} ms")
