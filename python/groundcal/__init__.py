"""groundcal: calibrate a camera against parallel ground lines.

The camera's yaw, pitch, roll, height and lateral position from images of parallel ground lines
with known spacing: the closed form per frame (solve), then Ceres over all frames (refine), on
datasets read from files (read_dataset), simulated (simulate) or detected in NumPy images
(detect, calibrate). Every name is documented in _groundcal.pyi; the file formats in the
project's dataset-format.md.
"""

from ._groundcal import *  # noqa: F401,F403  (the extension's names are the package's)
from ._groundcal import __version__  # noqa: F401
