"""Declared, described and validated ROS parameters for the suite's nodes.

Each node lists ParamSpecs; ``ParamNode.declare_specs`` declares them with descriptors
(description, ranges, read-only) and installs one on-set callback that checks every new
value (type, range, choices, custom check) and refuses the whole change with a reason
naming the parameter, so the node keeps running on the old values.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import ParameterException
from rclpy.node import Node


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: Any
    description: str
    min: float | None = None
    max: float | None = None
    choices: tuple = ()
    read_only: bool = False
    check: Callable[[Any], str | None] | None = None   # returns an error text or None

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(description=self.description, read_only=self.read_only)
        if self.choices:
            d.additional_constraints = "one of: " + ", ".join(map(str, self.choices))
        if isinstance(self.default, float) and self.min is not None and self.max is not None:
            d.floating_point_range = [FloatingPointRange(from_value=float(self.min),
                                                         to_value=float(self.max))]
        if isinstance(self.default, int) and not isinstance(self.default, bool) and \
                self.min is not None and self.max is not None:
            d.integer_range = [IntegerRange(from_value=int(self.min), to_value=int(self.max))]
        return d

    def validate(self, value: Any) -> str | None:
        if isinstance(self.default, float) and isinstance(value, int) and \
                not isinstance(value, bool):
            value = float(value)
        if isinstance(self.default, (int, float)) and not isinstance(self.default, bool):
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                return f"{self.name}: expected a number, got {value!r}"
            if isinstance(value, float) and not math.isfinite(value):
                return f"{self.name}: must be finite, got {value}"
            if self.min is not None and value < self.min:
                return f"{self.name}: {value} is below the minimum {self.min}"
            if self.max is not None and value > self.max:
                return f"{self.name}: {value} is above the maximum {self.max}"
        if self.choices and value not in self.choices:
            return f"{self.name}: {value!r} is not one of {list(self.choices)}"
        if self.check:
            err = self.check(value)
            if err:
                return f"{self.name}: {err}"
        return None


class ParameterError(ValueError):
    """An invalid parameter at start-up; the message names it."""


class ParamNode(Node):
    """A Node whose parameters come from ParamSpecs; values live in ``self.p``."""

    def declare_specs(self, specs: list[ParamSpec]) -> None:
        self._specs = {s.name: s for s in specs}
        self.p: dict[str, Any] = {}
        for s in specs:
            try:
                value = self.declare_parameter(s.name, s.default, s.descriptor()).value
            except ParameterException as exc:   # out of a descriptor range, wrong type
                raise ParameterError(f"{s.name}: {exc}") from None
            if isinstance(s.default, float) and isinstance(value, int):
                value = float(value)
            err = s.validate(value)
            if err:
                raise ParameterError(err)
            self.p[s.name] = value
        self.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, params) -> SetParametersResult:
        updates = {}
        for prm in params:
            spec = self._specs.get(prm.name)
            if spec is None:
                continue
            value = prm.value
            err = spec.validate(value)
            if err is None:
                err = self.check_update(prm.name, value)
            if err:
                self.get_logger().warning(f"parameter refused: {err}")
                return SetParametersResult(successful=False, reason=err)
            updates[prm.name] = float(value) if isinstance(spec.default, float) else value
        self.p.update(updates)
        if updates:
            self.on_params_changed(set(updates))
        return SetParametersResult(successful=True)

    def check_update(self, name: str, value: Any) -> str | None:
        """Hook: a node-specific check of a new value (e.g. a loadable track)."""
        return None

    def on_params_changed(self, names: set[str]) -> None:
        """Hook: react to accepted parameter changes."""
