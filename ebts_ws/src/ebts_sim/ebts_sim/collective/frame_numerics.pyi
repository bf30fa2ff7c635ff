# The compiled module setup.py builds from kernels/frame_numerics.py (ebts_ga.kernel_build): its docstrings there.
import numpy as np

def ir_rays(
    heading: np.ndarray,
    bodies: np.ndarray,
    ir_rotations: np.ndarray,
    ray_start: float,
    ray_end: float,
    metres_per_px: float,
    wall_near: float,
    body_reach: np.ndarray,
    behind_start: np.ndarray,
    beyond_tip: np.ndarray,
    cast_every_ray: bool,
    rays: np.ndarray,
    facing: np.ndarray,
    cast: np.ndarray,
    /,
) -> int: ...
def sensor_bits(
    fraction: np.ndarray,
    facing: np.ndarray,
    bodies: np.ndarray,
    photo_rotations: np.ndarray,
    photo_range: float,
    photo_cos: float,
    occluder_radius: float,
    bits: np.ndarray,
    photo_distance: np.ndarray,
    /,
) -> None: ...
def block_robots(
    bodies: np.ndarray,
    vx: np.ndarray,
    vy: np.ndarray,
    px_per_velocity: float,
    contact: float,
    apply: bool,
    blocked: np.ndarray,
    /,
) -> None: ...
def robots_touch(bodies: np.ndarray, k: int, reach: float, touch: np.ndarray, /) -> None: ...
def drive(actions: np.ndarray, heading: np.ndarray, vx: np.ndarray, vy: np.ndarray, /) -> None: ...
def store_positions(xyz: np.ndarray, px_per_m: float, bodies: np.ndarray, /) -> None: ...
