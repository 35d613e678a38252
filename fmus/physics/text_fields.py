"""The numbers of the closure-law and load-schedule strings (``"t0 y0; t1 y1"``), read exactly
as the native FMUs read them (``hc_strip``, ``hc_split_fields`` and ``hc_parse_double`` of
``fmus/native/c/hc_common.c``), so that both kinds of FMU accept the same strings:

* items are separated by ``;``, the fields of an item by ASCII white space or ``,``;
* a number is at most :attr:`~.parameters.Limits.token_chars` characters (bytes of UTF-8) long:
  a longer one is refused, never cut;
* a number is a decimal ``[+-]digits[.digits][e[+-]digits]`` (or ``.digits``), or ``inf``,
  ``infinity``, ``nan`` in any case, with a sign: nothing else that Python's ``float`` reads
  (underscores, other digits, other white space).
"""

from __future__ import annotations

import re

from .parameters import limits

SPACE = " \t\n\r\v\f"
"""White space between fields (C's isspace in the C locale)."""

_NUMBER = re.compile(
    r"[+-]?(?:(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|inf|infinity|nan)",
    re.IGNORECASE,
)


def strip(item: str) -> str:
    """``item`` without the white space around it."""
    return item.strip(SPACE)


def split_fields(item: str) -> list[str]:
    """The fields of one item: separated by white space or commas."""
    return [f for f in re.split(f"[{re.escape(SPACE)},]+", item) if f]


def parse_number(token: str, what: str) -> float:
    """The number of a field of a ``what`` string (``"closure law"``); ``ValueError`` for a
    field longer than the limit or one that is not a number."""
    n = limits().token_chars
    if len(token.encode("utf-8", "surrogatepass")) > n:
        raise ValueError(f"a number of the {what} is longer than {n} characters")
    if _NUMBER.fullmatch(token) is None:
        raise ValueError(f"could not convert string to float: {token!r}")
    return float(token)
