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
from rclpy.node import Node
from rclpy.parameter import Parameter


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
