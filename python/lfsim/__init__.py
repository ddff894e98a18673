"""lfsim from Python: scenes, the vision library on numpy arrays, closed-loop runs.

A thin layer over the C++ libraries (docs/python.md); nothing here is a second
implementation. Bad input raises ValueError with the same one-line message the CLI prints.
"""

from ._lfsim import (Homography, Scene, Simulation, __version__, calibrate, dataset, detect, measure,
                     read_image, run, stress)
from .env import Box, FollowEnv

__all__ = ["Box", "FollowEnv", "Homography", "Scene", "Simulation", "__version__", "calibrate", "dataset", "detect",
           "measure", "read_image", "run", "stress"]
