"""Declaring node parameters from one table of specs, with descriptions and ranges.

Each node lists its parameters once as :class:`ParamSpec` rows; this module
turns them into ``declare_parameter`` calls with a ``ParameterDescriptor``
(description, integer or floating-point range, read-only flag), so
``ros2 param describe`` shows the same text as the README.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.node import Node
from rclpy.parameter import Parameter

import sepso_msgs_json


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter: name, default, description and an optional closed range."""

    name: str
    default: Any
    description: str
    range: tuple[float, float] | None = None
    read_only: bool = False

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(name=self.name, description=self.description, read_only=self.read_only)
        if self.range is not None and isinstance(self.default, bool):
            raise TypeError(f"{self.name}: a bool parameter has no range")
        if self.range is not None and isinstance(self.default, int):
            d.integer_range = [IntegerRange(from_value=int(self.range[0]), to_value=int(self.range[1]), step=1)]
        elif self.range is not None:
            d.floating_point_range = [FloatingPointRange(from_value=float(self.range[0]), to_value=float(self.range[1]))]
        return d


def declare(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Declare every spec on ``node`` and return the resulting values by name."""
    values = {}
    for spec in specs:
        values[spec.name] = node.declare_parameter(spec.name, spec.default, spec.descriptor()).value
    return values


def values_after(node: Node, specs: Iterable[ParamSpec], changes: list[Parameter]) -> dict[str, Any]:
    """The parameter values the node would have once ``changes`` are applied."""
    values = {s.name: node.get_parameter(s.name).value for s in specs}
    values.update({p.name: p.value for p in changes})
    return values


def refuse(reason: str) -> SetParametersResult:
    return SetParametersResult(successful=False, reason=reason)


def accept() -> SetParametersResult:
    return SetParametersResult(successful=True)


def check_frame_id(frame_id) -> None:
    """``ValueError`` unless ``frame_id`` is one an obstacle message may carry (so frames in it can arrive)."""
    try:
        sepso_msgs_json.check_frame_id(frame_id)
    except sepso_msgs_json.ObstacleMessageError as exc:
        raise ValueError(f"frame_id {frame_id!r}: {exc.reason}") from exc


class NamesUndeclared:
    """Node mixin: setting an undeclared parameter is refused with its name.

    rclpy 7.1.6 builds its ParameterNotDeclaredException from a generator that
    ``any()`` has already used up, so the reason the parameter service returns
    reads "undeclared parameter(s): []".  Both entry points the service calls
    check first and raise one that names the parameters.
    """

    def set_parameters(self, parameter_list):
        self._refuse_undeclared(parameter_list)
        return super().set_parameters(parameter_list)

    def set_parameters_atomically(self, parameter_list):
        self._refuse_undeclared(parameter_list)
        return super().set_parameters_atomically(parameter_list)

    def _refuse_undeclared(self, parameter_list) -> None:
        names = sorted({p.name for p in parameter_list if isinstance(p, Parameter) and not self.has_parameter(p.name)})
        if names and not self._allow_undeclared_parameters:
            raise ParameterNotDeclaredException(names)
