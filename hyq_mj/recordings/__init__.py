"""Recordings of the leg: reading (CSV, NPZ, ROS 1 and ROS 2 bags), validating, resampling to 1 kHz, and the noise
floor estimated from the data.

``load(path)`` returns a ``Recording`` in SI units and the model's convention, or raises a ``RecordingError`` whose
one-line message names the file, the column, the row and the problem. ``noise_floor(recording)`` returns the
``NoiseFloor`` that later judgements of a model are relative to.
"""

from hyq_mj.recordings.base import Metadata, Recording
from hyq_mj.recordings.columns import DEFAULT_TOPICS, ColumnMap, sidecar_path
from hyq_mj.recordings.errors import RecordingError
from hyq_mj.recordings.loader import load
from hyq_mj.recordings.noise import ChannelNoise, EncoderGrid, NoiseFloor, noise_floor
from hyq_mj.recordings.validate import Limits

__all__ = [
    "ChannelNoise", "ColumnMap", "DEFAULT_TOPICS", "EncoderGrid", "Limits", "Metadata", "NoiseFloor", "Recording",
    "RecordingError", "load", "noise_floor", "sidecar_path",
]
