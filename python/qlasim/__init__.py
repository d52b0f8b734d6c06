"""qlasim: a gate-level quantum circuit simulator with a QLA compiler backend.

    >>> import qlasim
    >>> bell = qlasim.Circuit(2).h(0).cx(0, 1)
    >>> qlasim.simulate(bell).probabilities
    array([0.5, 0. , 0. , 0.5])

Qubit 0 is the least significant bit of a basis index, as in `qlasim run`. The learner and the
register compiler are in qlasim.qla. See docs/python.md.
"""
import os as _os

# Idle OpenMP threads sleep instead of spinning (libgomp reads this once, when the extension loads
# it just below); a user's own OMP_WAIT_POLICY or GOMP_SPINCOUNT is kept. As `qlasim run` does.
if "OMP_WAIT_POLICY" not in _os.environ and "GOMP_SPINCOUNT" not in _os.environ:
    _os.environ["OMP_WAIT_POLICY"] = "passive"

from ._core import (  # noqa: F401,E402
    Circuit,
    Gate,
    ParseError,
    ResourceLimit,
    Result,
    StateVector,
    __version__,
    simulate,
)
from . import qla  # noqa: F401

__all__ = ["Circuit", "Gate", "ParseError", "ResourceLimit", "Result", "StateVector", "simulate", "qla", "__version__"]
