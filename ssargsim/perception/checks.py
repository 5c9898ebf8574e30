"""Validation helpers of the perception configurations: ConfigError messages that name the field,
its value and what it should be."""

from __future__ import annotations

from ssargsim.errors import ConfigError


def is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and value == value


def require(config: object, name: str, ok: bool, expected: str) -> None:
    if not ok:
        raise ConfigError(f"{type(config).__name__}.{name} = {getattr(config, name)!r}: expected {expected}")


def counts(config: object, **minimum: int) -> None:
    for name, low in minimum.items():
        value = getattr(config, name)
        require(config, name, is_int(value) and value >= low, f"an integer >= {low}")


def probability(config: object, name: str) -> None:
    value = getattr(config, name)
    require(config, name, is_number(value) and 0.0 <= value < 1.0, "a probability in [0, 1)")


def boolean(config: object, *names: str) -> None:
    for name in names:
        require(config, name, isinstance(getattr(config, name), bool), "True or False")


def int_tuple(value: object, low: int) -> bool:
    """A tuple of integers, each at least `low`."""
    return isinstance(value, tuple) and all(is_int(v) and v >= low for v in value)
