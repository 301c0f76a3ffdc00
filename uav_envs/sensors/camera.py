"""Pinhole camera rendered by PyBullet's TinyRenderer, thesis sections 3.3, 3.6, 3.7 and 6.1.

The thesis's vision runs "upon a 320 x 240 single channel grey image at about 10 Hz"
(section 3.6) from a camera "installed at the frontal part" of the vehicle (section 3.7),
looking forward (visual odometry method 1, section 6.1.2) or vertically down at the floor
(method 2, section 6.1.3).

Camera frame and intrinsics
    The sensor frame of a camera is the optical frame: ``x`` to the image right, ``y`` to the
    image bottom, ``z`` along the optical axis. A point ``(X, Y, Z)`` in it appears at pixel

    .. math::  u = f_x X / Z + c_x, \\qquad v = f_y Y / Z + c_y          (6.6), (6.7)

    with ``u`` the column and ``v`` the row, both counted from the centre of the top-left pixel
    (the OpenCV convention: pixel ``(row i, column j)`` covers ``[j - 0.5, j + 0.5] x
    [i - 0.5, i + 0.5]``). Pixels are square (``f_x = f_y``, from the horizontal field of view)
    and the principal point is the image centre ``((W - 1) / 2, (H - 1) / 2)``.
    :class:`CameraIntrinsics` holds them; :meth:`Camera.project` maps NED points to pixels with
    them and is what the rendered image agrees with.

Mounts (:data:`MOUNT_ROTATIONS`, camera-to-body rotations)
    ``"down"``: optical axis along body ``+z`` (down), image top towards body forward, image
    right towards body right. ``"forward"``: optical axis along body ``+x``, image right towards
    body right, image bottom towards body down. Both default to :data:`DEFAULT_OFFSET`, at the
    front of the vehicle (section 3.7); the offset is configurable, and any :class:`Mount` whose
    rotation maps the optical frame to the body frame can be given instead.

Reading
    ``uint8`` array of shape ``(height, width)``: the grey image (ITU-R 601 luma of the
    rendered RGB), plus Gaussian pixel noise of :attr:`CameraSpec.pixel_noise` grey levels
    times ``noise_scale``, rounded and clipped to ``[0, 255]``.

Lighting
    One fixed directional light (:data:`DEFAULT_LIGHT_DIRECTION`, from above and a little to
    the north-west) with ambient and diffuse terms only (:data:`LIGHT_AMBIENT`,
    :data:`LIGHT_DIFFUSE`) and no specular term: a surface's shade depends on its orientation,
    not on where the camera is, so the flat floor keeps its brightness as the vehicle moves
    (the brightness constancy (6.2) that optical flow rests on, section 6.1.1), while walls facing
    different ways get different shades (their corner shows as an edge).

Cost
    The image comes from ``getCameraImage`` with ``ER_TINY_RENDERER``, no shadows and no
    segmentation mask; only the colour buffer is used. With PyBullet built with NumPy
    (``pybullet.isNumpyEnabled()``) the buffer arrives as an array and the grey conversion
    costs about 0.02 ms at 320 x 240; the rest is TinyRenderer itself, a software rasteriser
    whose cost grows with the image area times the number of triangles whose screen bounding
    boxes cover it, and which shades every visible pixel. Clipping planes and light settings
    change it by a few per cent at most (TinyRenderer tests the far plane after shading);
    shadows would add a second pass. ``bench/camera_bench.py`` measures a frame: about 5 ms
    at 160 x 120 and 20 ms at 320 x 240 on one core of the development machine, of which
    the pixel noise (drawing 76800 normal deviates) is about 0.8 ms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import gymnasium
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_envs.frames import FloatArray
from uav_envs.sensors.base import Mount, Sensor, SensorContext, SensorError
from uav_envs.sensors.presets import lookup_preset
from uav_envs.state import VehicleState
from uav_envs.world import camera as world_camera

#: Camera-to-body (optical frame to FRD) rotations of the named mounts; columns are the
#: optical ``x`` (image right), ``y`` (image down) and ``z`` (optical axis) in FRD.
MOUNT_ROTATIONS: dict[str, FloatArray] = {
    "down": np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    "forward": np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
}

#: Default camera position on the body, FRD [m]: at the front, a little below the CG
#: (section 3.7 places the cameras "at the frontal part"; the figures are an assumption).
DEFAULT_OFFSET: tuple[float, float, float] = (0.10, 0.0, 0.05)

#: Direction towards the light, NED (unit vector): from above, a little north and west.
DEFAULT_LIGHT_DIRECTION: tuple[float, float, float] = (0.3622, -0.2213, -0.9054)

#: Ambient and diffuse weights of TinyRenderer's shading; the specular weight is 0.
LIGHT_AMBIENT = 0.6
LIGHT_DIFFUSE = 0.4

#: Largest accepted image side [px].
MAX_SIDE = 4096


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of an image of ``width x height`` pixels.

    Attributes:
        width: Image width ``W`` [px].
        height: Image height ``H`` [px].
        fx: Focal length along the columns [px].
        fy: Focal length along the rows [px].
        cx: Principal point column, from the centre of pixel 0 [px].
        cy: Principal point row [px].
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @staticmethod
    def from_fov(width: int, height: int, hfov: float) -> CameraIntrinsics:
        """Square pixels and a centred principal point from the horizontal field of view.

        Args:
            width: [px].
            height: [px].
            hfov: Horizontal field of view [rad], in ``(0, pi)``.
        """
        f = 0.5 * width / math.tan(0.5 * hfov)
        return CameraIntrinsics(width, height, f, f, 0.5 * (width - 1), 0.5 * (height - 1))

    @property
    def matrix(self) -> FloatArray:
        """The camera matrix ``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``, shape ``(3, 3)``."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def hfov(self) -> float:
        """Horizontal field of view [rad]."""
        return 2.0 * math.atan(0.5 * self.width / self.fx)

    @property
    def vfov(self) -> float:
        """Vertical field of view [rad]."""
        return 2.0 * math.atan(0.5 * self.height / self.fy)

    def project(self, points_camera: ArrayLike) -> FloatArray:
        """Pixel coordinates of points in the optical frame, eqs. (6.6)-(6.7).

        Args:
            points_camera: ``(X, Y, Z)`` [m], shape ``(n, 3)``; ``Z > 0`` in front.

        Returns:
            ``(u, v)`` [px], shape ``(n, 2)``; NaN for points with ``Z <= 0``.
        """
        p = np.atleast_2d(np.asarray(points_camera, dtype=np.float64))
        z = p[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([self.fx * p[:, 0] / z + self.cx, self.fy * p[:, 1] / z + self.cy], axis=1)
        uv[z <= 0.0] = np.nan
        return uv

    def gl_projection(self, near: float, far: float) -> list[float]:
        """The OpenGL projection matrix for PyBullet's TinyRenderer, column-major, 16 floats.

        TinyRenderer maps normalised device coordinates ``x_n, y_n`` in ``[-1, 1]`` to the
        viewport ``x = W (x_n + 1) / 2``, ``y = H (y_n + 1) / 2``, samples pixel column ``j``
        at ``x = j`` (its corner, not its centre) and stores viewport row ``y`` as image row
        ``H - 1 - y``. The principal-point terms below absorb those conventions, so that the
        rendered image follows :meth:`project`: a point at ``(u, v)`` lands on the pixel whose
        centre is nearest.

        Args:
            near: Near clipping distance [m].
            far: Far clipping distance [m].
        """
        w, h = self.width, self.height
        m = np.zeros((4, 4))
        m[0, 0] = 2.0 * self.fx / w
        m[1, 1] = 2.0 * self.fy / h
        # x_n = 2 u / W - 1 and y_n = 1 - 2 (v + 1) / H with u = fx X/Z + cx, v = fy Y/Z + cy
        # (OpenGL's camera looks along -z, so Z = -z_gl and Y = -y_gl).
        m[0, 2] = 1.0 - 2.0 * self.cx / w
        m[1, 2] = 2.0 * (self.cy + 1.0) / h - 1.0
        m[2, 2] = -(far + near) / (far - near)
        m[2, 3] = -2.0 * far * near / (far - near)
        m[3, 2] = -1.0
        return [float(x) for x in m.T.ravel()]


@dataclass(frozen=True)
class CameraSpec:
    """One camera model.

    Attributes:
        name: Preset name.
        width: Image width [px].
        height: Image height [px].
        rate_hz: Frame rate [Hz].
        hfov: Horizontal field of view [rad].
        pixel_noise: Standard deviation of the per-pixel noise [grey levels].
        source: Where the figures come from.
    """

    name: str
    width: int
    height: int
    rate_hz: float
    hfov: float
    pixel_noise: float
    source: str = ""


#: The thesis's cameras (Table 3.2). Resolution and rate are what the thesis processes
#: (320 x 240 grey at 10 Hz, section 3.6); the fields of view and pixel noise are assumptions
#: (the lenses are not given).
CAMERA_PRESETS: dict[str, CameraSpec] = {
    "FireFly": CameraSpec(
        name="FireFly",
        width=320,
        height=240,
        rate_hz=10.0,
        hfov=math.radians(60.0),
        pixel_noise=2.0,
        source=(
            "PointGrey FireFly MV FMVU-03MTM (quadrotor, Table 3.2, section 6.1.4); lens and noise assumed"
        ),
    ),
    "CaspaVL": CameraSpec(
        name="CaspaVL",
        width=320,
        height=240,
        rate_hz=10.0,
        hfov=math.radians(70.0),
        pixel_noise=3.0,
        source="Gumstix Caspa VL (coaxial, Table 3.2); lens and noise assumed",
    ),
}


def camera_spec(name: str) -> CameraSpec:
    """The camera preset of that name.

    Raises:
        UnknownPresetError: For an unknown name; the message lists the known ones.
    """
    return lookup_preset("camera", CAMERA_PRESETS, name)


def _check_side(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise SensorError(f"Camera: {what} must be an integer number of pixels, got {value!r}")
    v = int(value)
    if not 1 <= v <= MAX_SIDE:
        raise SensorError(f"Camera: {what} must be between 1 and {MAX_SIDE} pixels, got {v}")
    return v


def camera_mount(kind: str = "down", offset: ArrayLike = DEFAULT_OFFSET) -> Mount:
    """A :class:`Mount` for a named camera orientation.

    Args:
        kind: ``"down"`` or ``"forward"`` (:data:`MOUNT_ROTATIONS`).
        offset: Camera centre on the body, FRD [m], shape ``(3,)``.

    Raises:
        SensorError: For an unknown kind.
    """
    if kind not in MOUNT_ROTATIONS:
        raise SensorError(f"Camera: unknown mount {kind!r}; known mounts: {sorted(MOUNT_ROTATIONS)}")
    return Mount(np.asarray(offset, dtype=np.float64), MOUNT_ROTATIONS[kind])


class Camera(Sensor):
    """A grey pinhole camera on the body, rendered with PyBullet's TinyRenderer.

    Example::

        >>> cam = Camera("FireFly", mount="down")
        >>> cam.observation_space.shape, cam.rate_hz, round(cam.intrinsics.fx, 1)
        ((240, 320), 10.0, 277.1)

    Args:
        preset: Preset name (:data:`CAMERA_PRESETS`: ``"FireFly"``, ``"CaspaVL"``) or a
            :class:`CameraSpec`.
        mount: ``"down"``, ``"forward"`` or a :class:`Mount` (optical frame to body).
        offset: Camera position on the body for a named mount, FRD [m]; default
            :data:`DEFAULT_OFFSET`.
        width: Image width [px]; default the preset's.
        height: Image height [px]; default the preset's.
        rate_hz: Frame rate [Hz]; default the preset's (10 Hz).
        hfov_deg: Horizontal field of view [deg]; default the preset's.
        near: Near clipping distance [m].
        far: Far clipping distance [m].
        noise_scale: Multiplier on the pixel noise; 0 turns it off.
        client: PyBullet client to render from; default ``ctx.world.client`` at each sample.
        light_direction: Direction towards the light, NED, shape ``(3,)`` (normalised here);
            default :data:`DEFAULT_LIGHT_DIRECTION`.

    Raises:
        UnknownPresetError: For an unknown preset name.
        SensorError: For an invalid resolution, rate, field of view, clipping range, mount or
            light direction.
    """

    def __init__(
        self,
        preset: str | CameraSpec = "FireFly",
        *,
        mount: str | Mount = "down",
        offset: ArrayLike | None = None,
        width: int | None = None,
        height: int | None = None,
        rate_hz: float | None = None,
        hfov_deg: float | None = None,
        near: float = 0.05,
        far: float = 30.0,
        noise_scale: float = 1.0,
        client: Any | None = None,
        light_direction: ArrayLike = DEFAULT_LIGHT_DIRECTION,
    ) -> None:
        spec = preset if isinstance(preset, CameraSpec) else camera_spec(preset)
        if isinstance(mount, Mount):
            if offset is not None:
                raise SensorError("Camera: give offset only with a named mount ('down' or 'forward')")
            the_mount = mount
            self.mount_name = "custom"
        elif isinstance(mount, str):
            the_mount = camera_mount(mount, DEFAULT_OFFSET if offset is None else offset)
            self.mount_name = mount
        else:
            raise SensorError(f"Camera: mount must be 'down', 'forward' or a Mount, got {mount!r}")
        super().__init__(spec.rate_hz if rate_hz is None else rate_hz, the_mount, noise_scale)
        self.spec = spec
        w = _check_side(spec.width if width is None else width, "width")
        h = _check_side(spec.height if height is None else height, "height")
        hfov = spec.hfov if hfov_deg is None else math.radians(float(hfov_deg))
        if not math.isfinite(hfov) or not 0.0 < hfov < math.pi:
            raise SensorError(f"Camera: hfov_deg must be in (0, 180), got {math.degrees(hfov)}")
        if not (math.isfinite(near) and math.isfinite(far) and 0.0 < near < far):
            raise SensorError(f"Camera: need 0 < near < far (finite), got near={near}, far={far}")
        self.intrinsics = CameraIntrinsics.from_fov(w, h, hfov)
        self.near = float(near)
        self.far = float(far)
        self.client = client
        light = np.asarray(light_direction, dtype=np.float64).reshape(-1)
        norm = float(np.linalg.norm(light)) if light.shape == (3,) else math.nan
        if not (math.isfinite(norm) and norm > 0.0):
            raise SensorError(
                f"Camera: light_direction must be a finite non-zero 3-vector, got {light_direction!r}"
            )
        #: Unit direction towards the light, NED.
        self.light_direction: FloatArray = light / norm
        self._projection = self.intrinsics.gl_projection(self.near, self.far)
        self._light_bullet = world_camera.light_direction(self.light_direction)
        self._space = gymnasium.spaces.Box(low=0, high=255, shape=(h, w), dtype=np.uint8)

    # ------------------------------------------------------------------------------ geometry
    @property
    def width(self) -> int:
        """Image width [px]."""
        return self.intrinsics.width

    @property
    def height(self) -> int:
        """Image height [px]."""
        return self.intrinsics.height

    @property
    def observation_space(self) -> gymnasium.spaces.Box:
        """``Box(0, 255, (height, width), uint8)``."""
        return self._space

    def pose(self, state: VehicleState) -> tuple[FloatArray, FloatArray]:
        """The camera's NED position [m] ``(3,)`` and optical-to-NED rotation ``(3, 3)``."""
        return self.mount.world_pose(state)

    def project(self, points_ned: ArrayLike, state: VehicleState) -> FloatArray:
        """Where NED points appear in the image for a vehicle state, eqs. (6.6)-(6.7).

        Args:
            points_ned: World points [m], shape ``(n, 3)``.
            state: Vehicle state.

        Returns:
            ``(u, v)`` (column, row) [px], shape ``(n, 2)``; NaN behind the camera. Points may
            fall outside ``[0, W - 1] x [0, H - 1]``.
        """
        pos, r_nc = self.pose(state)
        p = np.atleast_2d(np.asarray(points_ned, dtype=np.float64))
        return self.intrinsics.project((p - pos) @ r_nc)

    def view_matrix(self, state: VehicleState) -> list[float]:
        """PyBullet (OpenGL) view matrix of the camera for a state, column-major, 16 floats.

        World-to-camera: the optical frame's NED pose is mapped to PyBullet's z-up world by
        ``C = diag(1, -1, -1)`` and to OpenGL's camera axes by ``diag(1, -1, -1)``.
        """
        return world_camera.view_matrix(*self.pose(state))

    @property
    def projection_matrix(self) -> list[float]:
        """PyBullet (OpenGL) projection matrix, column-major, 16 floats."""
        return list(self._projection)

    # ----------------------------------------------------------------------------- rendering
    def _client_of(self, ctx: SensorContext) -> Any:
        if self.client is not None:
            return self.client
        client = getattr(ctx.world, "client", None)
        if client is None:
            raise SensorError("Camera: no PyBullet client (give client= or a world with a .client)")
        return client

    def image_request(self, state: VehicleState) -> dict[str, Any]:
        """The arguments of ``getCameraImage`` for a state (what :meth:`render` sends).

        TinyRenderer, no shadows, no segmentation mask, the fixed light of the module
        docstring.

        Args:
            state: Vehicle state.

        Returns:
            Keyword arguments: ``width``, ``height``, ``viewMatrix``, ``projectionMatrix``,
            the light and renderer settings.
        """
        return world_camera.image_request(
            self.width,
            self.height,
            self.view_matrix(state),
            self._projection,
            self._light_bullet,
            LIGHT_AMBIENT,
            LIGHT_DIFFUSE,
        )

    def render(self, client: Any, state: VehicleState) -> NDArray[np.uint8]:
        """Render the noise-free grey image.

        Args:
            client: A ``BulletClient`` (or anything with ``getCameraImage``).
            state: Vehicle state.

        Returns:
            Shape ``(height, width)``, ``uint8``.
        """
        rgba = world_camera.render_rgba(client, self.image_request(state))
        gray: NDArray[np.uint8] = np.asarray(cv2.cvtColor(rgba, cv2.COLOR_RGBA2GRAY), dtype=np.uint8)
        return gray

    def add_noise(self, grey: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """Add the pixel noise to a clean image (from :attr:`rng`), round and clip.

        Args:
            grey: Clean image, ``uint8``, any shape.

        Returns:
            ``grey`` plus Gaussian noise of ``noise_scale * pixel_noise`` grey levels, rounded
            and clipped to ``[0, 255]``, ``uint8``; ``grey`` itself when the noise is off.
        """
        sigma = self.noise_scale * self.spec.pixel_noise
        if sigma == 0.0:
            return grey
        # In place, in float32: the generator's draw is most of the cost.
        noisy = self.rng.standard_normal(size=grey.shape, dtype=np.float32)
        noisy *= np.float32(sigma)
        noisy += grey
        np.rint(noisy, out=noisy)
        np.clip(noisy, 0.0, 255.0, out=noisy)
        return noisy.astype(np.uint8)

    def sample(self, ctx: SensorContext) -> NDArray[np.uint8]:
        """Render one frame and add pixel noise.

        Args:
            ctx: Time, world (for its client) and vehicle state.

        Returns:
            Shape ``(height, width)``, ``uint8``.
        """
        return self.add_noise(self.render(self._client_of(ctx), ctx.state))
