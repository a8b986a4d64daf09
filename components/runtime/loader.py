"""Build a component from ``module:Class`` and a plain config mapping (from graph.toml/CLI)."""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any

import msgspec

from components.runtime.contract import Component, ComponentError, validate_spec


def import_component_class(path: str) -> type[Any]:
    """Import ``package.module:ClassName``. Raises ComponentError with what went wrong."""
    module_name, _, class_name = path.partition(":")
    if not module_name or not class_name:
        raise ComponentError(f"component {path!r} must be 'package.module:ClassName'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ComponentError(
            f"cannot import {module_name!r} for component {path!r}: {exc}"
        ) from exc
    try:
        return getattr(module, class_name)
    except AttributeError:
        raise ComponentError(f"module {module_name!r} has no class {class_name!r}") from None


def build_config(cls: type[Any], config: Mapping[str, Any]) -> Any:
    """Validate a config mapping into the component's Config type.

    Raises:
        ComponentError: Naming the component, the field and what is expected.
    """
    config_type = getattr(cls, "Config", None)
    if config_type is None:
        raise ComponentError(f"{cls.__name__} has no Config type")
    try:
        return msgspec.convert(dict(config), type=config_type, strict=False)
    except msgspec.ValidationError as exc:
        raise ComponentError(f"{cls.__name__} config: {exc}") from None


def build_component(path: str, config: Mapping[str, Any] | None = None) -> Component[Any]:
    """Import, configure and build a component, and check its spec against the topic table."""
    cls = import_component_class(path)
    component = cls(build_config(cls, config or {}))
    validate_spec(component.spec)
    return component
