"""Typed errors of the core. The core raises them and never logs."""


class TrackvibError(ValueError):
    """Base of every error the core raises on bad input."""


class InputError(TrackvibError):
    """Samples, rates or arguments that cannot give a meaningful number."""


class ConfigError(TrackvibError):
    """An invalid configuration value; the message names the field."""
