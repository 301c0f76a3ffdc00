"""SLAM baselines (thesis chapter 8): KF/EKF/UKF SLAM, JCBB data association and FastSLAM.

Pure algorithms over numpy arrays; see ``docs/slam.md``.
"""

from baselines.slam.association import Hypothesis, jcbb, jcbb_independent, nearest_neighbour
from baselines.slam.ekf import EkfSlam, KfSlam, SlamNoise, UkfSlam
from baselines.slam.fastslam import FastSlam, FastSlamConfig, FeatureFrame, frame_from_features

__all__ = [
    "EkfSlam",
    "FastSlam",
    "FastSlamConfig",
    "FeatureFrame",
    "Hypothesis",
    "KfSlam",
    "SlamNoise",
    "UkfSlam",
    "frame_from_features",
    "jcbb",
    "jcbb_independent",
    "nearest_neighbour",
]
