"""The one exception hierarchy of compliant-grasp."""


class CompliantGraspError(Exception):
    """Base class of every error this package raises on purpose."""


class ParameterError(CompliantGraspError, ValueError):
    """An input is outside its valid range; the message names the field, the value and the range."""


class MissingDependencyError(CompliantGraspError, ImportError):
    """An optional dependency a command needs is not installed; the message says how to install it."""
