"""SLAM baselines (thesis chapter 8): KF/EKF/UKF SLAM, JCBB data association and FastSLAM.

Pure algorithms over numpy arrays; see ``docs/slam.md``.
"""

from baselines.slam.association import Hypothesis, jcbb, jcbb_independent, nearest_neighbour
from baselines.slam.ekf import EkfSlam, KfSlam, SlamNoise, UkfSlam

__all__ = [
    "EkfSlam",
    "Hypothesis",
    "KfSlam",
    "SlamNoise",
    "UkfSlam",
    "jcbb",
    "jcbb_independent",
    "nearest_neighbour",
]
