"""lfsim from Python: scenes, the vision library on numpy images, closed-loop runs.

A thin layer over the C++ libraries (docs/python.md); nothing here is a second
implementation. Bad input raises ValueError with the same one-line message the CLI prints.
"""

from ._lfsim import Scene, detect, read_image, run, __version__

__all__ = ["Scene", "detect", "read_image", "run", "__version__"]
