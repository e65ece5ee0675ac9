"""ENDO toolkit in Python: robot files, the paper's and the constant-curvature mappings down to
servo ticks, CC/PCC forward kinematics, the Cosserat rod, the paper's workspace exploration,
inverse kinematics, calibration, and the serial client with a digital twin for tests.

Everything is computed by the toolkit's C++ library (the extension ``endo._endo``), the same
functions the ``endo`` command-line tool calls; nothing is re-implemented in Python.

    >>> import endo
    >>> robot = endo.Robot.load()                 # robots/endo.toml, the default ENDO
    >>> frames = robot.fk([0, 90, 180], [30, 30, 30])
    >>> frames.tip[:3, 3]                         # tip position, mm

Units are in the names (``_mm``, ``_deg``, ``_rad``, ``_N``); indices count from 0 (segments,
tendons, discs, channels) as in the serial protocol. See docs/python.md.
"""

from . import _endo
from ._endo import *  # noqa: F401,F403  (the bound classes and functions)
from ._endo import __version__  # noqa: F401
from .twin import Twin, find_twin  # noqa: F401

__all__ = [name for name in dir(_endo) if not name.startswith("_")] + ["Twin", "find_twin"]
