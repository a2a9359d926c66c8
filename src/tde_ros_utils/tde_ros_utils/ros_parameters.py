"""The rclpy side of :mod:`.parameter_schema`: descriptors and declarations from a schema."""

from __future__ import annotations

from typing import Any, Iterable

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from tde_ros_utils.parameter_schema import ParameterSpec, Schema

__all__ = ['declare_parameters', 'descriptor']


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """Return the descriptor ``ros2 param describe`` shows for ``spec``."""
    return ParameterDescriptor(description=spec.description,
                               additional_constraints=spec.constraints,
                               read_only=spec.read_only, dynamic_typing=spec.dynamic_typing)


def declare_parameters(node: Node, schema: Schema,
                       names: Iterable[str] | None = None) -> dict[str, Any]:
    """
    Declare ``names`` (default: every fixed parameter of ``schema``) with their defaults.

    Returns ``{name: value}`` as declared (overrides applied), not yet validated: the caller
    validates them with the schema, together with its cross-field rules.
    """
    values = {}
    for name in schema.parameters if names is None else names:
        spec = schema.parameters[name]
        values[name] = node.declare_parameter(name, spec.default, descriptor(spec)).value
    return values
