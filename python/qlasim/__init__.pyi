from . import qla as qla
from ._core import (
    Circuit as Circuit,
    Gate as Gate,
    ParseError as ParseError,
    ResourceLimit as ResourceLimit,
    Result as Result,
    StateVector as StateVector,
    __version__ as __version__,
    simulate as simulate,
)
