"""Odometry: motion estimates from consecutive sensor frames (thesis chapter 6)."""

from baselines.odometry.scan_matching import ScanMatch, match_scans

__all__ = ["ScanMatch", "match_scans"]
