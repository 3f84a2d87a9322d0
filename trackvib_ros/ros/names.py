"""ROS names given on the command line, checked with rclpy's own validators before use: a
bad name is a ConfigError naming it (one line), not an exception from deep inside rclpy."""
from __future__ import annotations

from rclpy.exceptions import NameValidationException
from rclpy.validate_namespace import validate_namespace
from rclpy.validate_topic_name import validate_topic_name

from ..core.errors import ConfigError
from ..core.validate import short


def _first_line(exc: Exception) -> str:
    return str(exc).splitlines()[0].rstrip(":")


def check_topic(name: str, what: str = "topic") -> str:
    """``name`` if it is a valid ROS topic name, else ConfigError."""
    try:
        validate_topic_name(name)
    except NameValidationException as exc:
        raise ConfigError(f"{what} {short(name)}: {_first_line(exc)}") from None
    return name


def check_namespace(name: str) -> str:
    """``name`` if it is a valid ROS namespace, else ConfigError."""
    try:
        validate_namespace(name)
    except NameValidationException as exc:
        raise ConfigError(f"namespace {short(name)}: {_first_line(exc)}") from None
    return name
