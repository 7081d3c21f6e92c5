"""Domain errors. Each message names the file or value at fault and what to do."""


class SemregError(Exception):
    """Base class for every error the engine raises on bad input or state."""


class InputError(SemregError):
    """An input file or parameter cannot be used (missing, corrupt, empty, wrong kind)."""


class CrsError(InputError):
    """A CRS is missing or two inputs disagree on it."""


class OverlapError(InputError):
    """Two inputs do not overlap."""


class ModelError(InputError):
    """An ONNX model does not have the inputs/outputs the stage needs."""


class EstimationError(SemregError):
    """Too few or degenerate observations to estimate a transform."""


class Cancelled(SemregError):
    """The user cancelled; partial outputs have been removed."""


class RefusedError(EstimationError):
    """The data do not support a transform: no or too few markings, an ambiguous alignment,
    or a verification that failed. The message says why and what to try."""
