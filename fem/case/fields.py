"""The value types of the case schema: quantities with units, counts, choices, lists.

Each type is a ``typing.Annotated`` float/int/str/tuple with a pydantic validator that
reads the value as the user wrote it (``'35 mm'``, a bare SI number) and returns the SI
value, or raises :func:`fail` with a message that reads as one sentence.  The schema
(:mod:`fem.case.schema`) turns the error's location into the dotted key the user wrote.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from typing import Annotated, Any, NoReturn

from pydantic_core import PydanticCustomError, core_schema

from fem.case.plausibility import did_you_mean
from fem.case.ranges import RANGES, outside
from fem.errors import CaseError
from fem.units import parse_quantity, shown

ERROR_TYPE = "jerkfem_case"


class PlainValidator:
    """Validate a field with ``function`` alone (``Annotated[float, PlainValidator(f)]``).

    Like pydantic's own PlainValidator, but it does not also build the schema of the
    annotated type (which jerkfem never serialises): that halves the schema's build time.
    """

    def __init__(self, function: Callable[[Any], Any]):
        self.function = function

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> core_schema.CoreSchema:
        return core_schema.no_info_plain_validator_function(self.function)


def fail(message: str, sub: str = "") -> NoReturn:
    """Refuse a value: ``message`` is the sentence, ``sub`` a key path below the value's
    own location (``'[2]'``, ``'base.width'``) when a part of it is at fault."""
    raise PydanticCustomError(ERROR_TYPE, "{message}", {"message": message, "sub": sub})


def sub_key(parent: str, child: str | int) -> str:
    """``sub_key('', 2) == '[2]'``, ``sub_key('a', 'b') == 'a.b'``."""
    if isinstance(child, int):
        return f"{parent}[{child}]"
    return f"{parent}.{child}" if parent else child


# --------------------------------------------------------------------------- quantities


def check_range(x: float, quantity: str, value: Any, sub: str = "") -> None:
    """Refuse ``x`` (SI) outside the plausible range of ``quantity``."""
    limits = outside(x, quantity)
    if limits is not None:
        guess = did_you_mean(value, quantity, lambda si: outside(si, quantity) is None)
        fix = (
            f"did you mean {guess} (a bare number is SI)?"
            if guess
            else "check the value and its unit (a bare number is SI)."
        )
        fail(
            f"{shown(value)} is outside the range jerkfem accepts for {limits.noun} "
            f"({limits.text}); {fix}",
            sub,
        )


def quantity_value(
    value: Any, dimension: str, quantity: str | None, sign: str = "", sub: str = ""
) -> float:
    """One quantity in SI: ``sign`` is ``'positive'``, ``'non_negative'`` or ``''``."""
    try:
        x = parse_quantity(value, dimension, "")
    except CaseError as err:
        fail(err.message, sub)
    if sign == "positive" and x <= 0:
        fail(f"must be greater than zero, got {shown(value)}.", sub)
    if sign == "non_negative" and x < 0:
        fail(f"must be zero or more, got {shown(value)}.", sub)
    if quantity is not None:
        check_range(x, quantity, value, sub)
    return x


def Quantity(dimension: str, quantity: str | None, sign: str = "") -> Any:
    """A float field holding a quantity of ``dimension`` in SI, within ``quantity``'s range."""
    return Annotated[float, PlainValidator(lambda v: quantity_value(v, dimension, quantity, sign))]


def items_of(value: Any, what: str, length: int | None = None) -> list:
    """A list (of exactly ``length`` items, else non-empty), or :func:`fail`."""
    count = f"{length} " if length else ""
    if not isinstance(value, list):
        fail(f"expected a list of {count}{what}, got {shown(value)}.")
    if length is not None and len(value) != length:
        fail(f"expected a list of exactly {length} {what}, got {len(value)} items.")
    if not value:
        fail(f"expected a non-empty list of {what}, got an empty list.")
    return value


def QuantityList(
    dimension: str, quantity: str, what: str, sign: str = "", length: int | None = None
) -> Any:
    """A tuple field: a list of quantities (exactly ``length`` of them, else at least one)."""

    def validate(value: Any) -> tuple[float, ...]:
        items = items_of(value, what, length)
        return tuple(
            quantity_value(v, dimension, quantity, sign, sub_key("", i))
            for i, v in enumerate(items)
        )

    return Annotated[tuple[float, ...], PlainValidator(validate)]


def frequency_pair(value: Any, positive: bool = False) -> tuple[float, float]:
    """Two frequencies ``lo < hi`` in Hz (both >= 0, or > 0 if ``positive``)."""
    items = items_of(value, "frequencies such as [0 Hz, 300 Hz]", length=2)
    sign = "positive" if positive else "non_negative"
    lo, hi = (
        quantity_value(v, "frequency", "frequency", sign, sub_key("", i))
        for i, v in enumerate(items)
    )
    if lo >= hi:
        fail(
            f"the first frequency must be below the second, got [{shown(items[0])}, "
            f"{shown(items[1])}]."
        )
    return lo, hi


FrequencyPair = Annotated[tuple[float, float], PlainValidator(frequency_pair)]
PositiveFrequencyPair = Annotated[
    tuple[float, float], PlainValidator(lambda v: frequency_pair(v, positive=True))
]


def damping_ratio(value: Any, sub: str = "") -> float:
    """A damping ratio, above 0 (an undamped response is infinite at resonance) and below 1."""
    try:
        x = parse_quantity(value, "dimensionless", "")
    except CaseError as err:
        fail(err.message, sub)
    if not 0 <= x < 1:
        fail(
            f"a damping ratio must be at least 0 and below 1 (0.02 is 2 %), got {shown(value)}.",
            sub,
        )
    if x == 0:
        fail(
            "zero damping makes the response infinite at resonance; give a small ratio "
            "such as 0.02 (2 %).",
            sub,
        )
    check_range(x, "damping_ratio", value, sub)
    return x


# --------------------------------------------------------------------------- plain values


def count_value(value: Any, minimum: int, quantity: str) -> int:
    """A whole number >= ``minimum`` within the range of ``quantity`` (booleans, floats
    and text are refused; the range is checked before anything else uses the number)."""
    if isinstance(value, bool) or not isinstance(value, int):
        fail(f"expected a whole number of at least {minimum}, got {shown(value)}.")
    if value < minimum:
        fail(f"must be at least {minimum}, got {shown(value)}.")
    limits = RANGES[quantity]
    if value > limits.high:
        fail(f"{value} is more than jerkfem accepts for {limits.noun} ({limits.text}).")
    return value


def Count(minimum: int, quantity: str) -> Any:
    """An int field: a whole number >= ``minimum`` within ``quantity``'s range."""
    return Annotated[int, PlainValidator(lambda v: count_value(v, minimum, quantity))]


def _bool(value: Any) -> bool:
    if not isinstance(value, bool):
        fail(f"expected true or false, got {shown(value)}.")
    return value


Flag = Annotated[bool, PlainValidator(_bool)]


def Choice(choices: Sequence[str]) -> Any:
    """A str field: one of ``choices``."""

    def validate(value: Any) -> str:
        if not isinstance(value, str) or value not in choices:
            fail(f"expected one of {', '.join(choices)}, got {shown(value)}.")
        return value

    return Annotated[str, PlainValidator(validate)]


def Text(pattern: re.Pattern[str], expected: str) -> Any:
    """A str field that must match ``pattern`` in full."""

    def validate(value: Any) -> str:
        if not isinstance(value, str) or not pattern.fullmatch(value):
            fail(f"{expected}, got {shown(value)}.")
        return value

    return Annotated[str, PlainValidator(validate)]


def Checked(check: Callable[[Any], Any], output: Any = Any) -> Any:
    """A field validated by ``check`` (which returns the value to store)."""
    return Annotated[output, PlainValidator(check)]
