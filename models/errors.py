"""The one exception hierarchy of compliant-grasp."""


class CompliantGraspError(Exception):
    """Base class of every error this package raises on purpose."""


class ParameterError(CompliantGraspError, ValueError):
    """An input is outside its valid range; the message names the field, the value and the range."""


class NotBuiltError(CompliantGraspError, NotImplementedError):
    """A command or backend of the documented contract that is not implemented yet."""
