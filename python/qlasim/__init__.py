"""qlasim: a gate-level quantum circuit simulator with a QLA compiler backend.

    >>> import qlasim
    >>> bell = qlasim.Circuit(2).h(0).cx(0, 1)
    >>> qlasim.simulate(bell).probabilities
    array([0.5, 0. , 0. , 0.5])

Qubit 0 is the least significant bit of a basis index, as in `qlasim run`. The learner and the
register compiler are in qlasim.qla. See docs/python.md.
"""
from ._core import (  # noqa: F401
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
