"""Rendering a camera image in the world: the camera's pose in PyBullet's z-up, OpenGL terms.

:class:`uav_envs.sensors.camera.Camera` works in NED and its optical frame; this module turns
its pose and light into what ``getCameraImage`` takes (a column-major OpenGL view matrix, a
light direction in the z-up world) and renders through a ``BulletClient``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_envs.bullet import pybullet
from uav_envs.frames import C_FLIP, FloatArray

#: OpenCV optical frame to OpenGL camera frame (y up, looking along -z).
CV_TO_GL: FloatArray = np.diag([1.0, -1.0, -1.0])


def view_matrix(position_ned: FloatArray, r_ned_optical: FloatArray) -> list[float]:
    """PyBullet (OpenGL) view matrix of a camera pose, column-major, 16 floats.

    World-to-camera: the optical frame's NED pose is mapped to PyBullet's z-up world by
    ``C = diag(1, -1, -1)`` and to OpenGL's camera axes by ``diag(1, -1, -1)``.

    Args:
        position_ned: Camera centre, NED [m], shape ``(3,)``.
        r_ned_optical: Optical-to-NED rotation, shape ``(3, 3)``.
    """
    r_wg = C_FLIP @ r_ned_optical @ CV_TO_GL  # OpenGL camera axes in PyBullet's world
    eye = C_FLIP @ position_ned
    v = np.eye(4)
    v[:3, :3] = r_wg.T
    v[:3, 3] = -r_wg.T @ eye
    return [float(x) for x in v.T.ravel()]


def light_direction(direction_ned: ArrayLike) -> list[float]:
    """A direction towards the light, NED, as ``getCameraImage``'s ``lightDirection``."""
    return [float(x) for x in C_FLIP @ np.asarray(direction_ned, dtype=np.float64)]


def image_request(
    width: int,
    height: int,
    view: list[float],
    projection: list[float],
    light: list[float],
    ambient: float,
    diffuse: float,
) -> dict[str, Any]:
    """The keywords of ``getCameraImage``: TinyRenderer, no shadows, no segmentation mask.

    Args:
        width: Image width [px].
        height: Image height [px].
        view: :func:`view_matrix`.
        projection: OpenGL projection matrix, column-major, 16 floats.
        light: :func:`light_direction`.
        ambient: Ambient weight of the shading.
        diffuse: Diffuse weight (the specular weight is 0).
    """
    return {
        "width": width,
        "height": height,
        "viewMatrix": view,
        "projectionMatrix": projection,
        "lightDirection": light,
        "lightAmbientCoeff": ambient,
        "lightDiffuseCoeff": diffuse,
        "lightSpecularCoeff": 0.0,
        "shadow": 0,
        "renderer": pybullet.ER_TINY_RENDERER,
        "flags": pybullet.ER_NO_SEGMENTATION_MASK,
    }


def render_rgba(client: Any, request: dict[str, Any]) -> NDArray[np.uint8]:
    """Render with ``client.getCameraImage(**request)``; the colour buffer, ``(H, W, 4)`` ``uint8``.

    Args:
        client: A ``BulletClient`` (or anything with ``getCameraImage``).
        request: :func:`image_request`.
    """
    out = client.getCameraImage(**request)
    # An array view when PyBullet has NumPy; a (slow) conversion of a tuple otherwise.
    return np.asarray(out[2], dtype=np.uint8).reshape(request["height"], request["width"], 4)


__all__ = ["CV_TO_GL", "image_request", "light_direction", "render_rgba", "view_matrix"]
