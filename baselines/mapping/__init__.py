"""3-D mapping with the servo-rotated laser (thesis section 9.3): transforms, voxel grid, PLY export."""

from baselines.mapping.export import height_colors, read_ply, write_ply
from baselines.mapping.transforms import (
    axis_rotation,
    body_to_world,
    euler_matrix,
    polar_to_scanner,
    scan_to_world,
    scanner_rotation,
    scanner_to_body,
)
from baselines.mapping.voxels import (
    OrientedBox,
    VoxelGrid,
    VoxelGridConfig,
    boxes_to_voxels,
    iou,
    surface_voxels,
)

__all__ = [
    "OrientedBox",
    "VoxelGrid",
    "VoxelGridConfig",
    "axis_rotation",
    "body_to_world",
    "boxes_to_voxels",
    "euler_matrix",
    "height_colors",
    "iou",
    "polar_to_scanner",
    "read_ply",
    "scan_to_world",
    "scanner_rotation",
    "scanner_to_body",
    "surface_voxels",
    "write_ply",
]
