"""Logged 2-D pedestrian tracks replayed as full-body pedestrians (``pacer-plus replay``).

``readers`` parses track logs (CSV, ETH/BIWI ``obsmat.txt``, TrajNet++ ``.ndjson``), ``convert``
turns tracks into walkable timed trajectories, ``replay`` builds the scenario and runs it.
"""

from pacer_plus_core.tracks.convert import ReplayPath, TrackConfig, to_trajectories, transform_xy
from pacer_plus_core.tracks.readers import Track, TrackError, TrackFormat, read_tracks

__all__ = ["ReplayPath", "Track", "TrackConfig", "TrackError", "TrackFormat", "read_tracks", "to_trajectories",
           "transform_xy"]  # fmt: skip
