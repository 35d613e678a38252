"""What an error message adds to help: "did you mean" for a misspelt name, and the line where a
TOML syntax error really is.

:func:`did_you_mean` finds the names closest to a misspelt one (``difflib``, as Python's own
``NameError`` does); :func:`toml_error` words a ``tomllib`` error, naming for an array or
inline table that is never closed the line where it was opened, not the line where the parser
noticed (which is the next table header, often lines later).
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable
from typing import Any

_AT = re.compile(r"\(at line (\d+), column (\d+)\)")
_UNCLOSED = ("Unclosed array", "Unclosed inline table")


def close_names(name: str, candidates: Iterable[str], n: int = 3) -> list[str]:
    """The candidates most like ``name`` (case ignored first, then ``difflib``'s ratio)."""
    pool = sorted(set(candidates))
    lower = {c.lower(): c for c in pool}
    if name.lower() in lower and lower[name.lower()] != name:
        return [lower[name.lower()]]
    found = difflib.get_close_matches(name.lower(), list(lower), n=n, cutoff=0.6)
    if not found:
        return []
    # only those about as close as the closest: "stepp" is step, not also min_step
    ratio = {f: difflib.SequenceMatcher(None, name.lower(), f).ratio() for f in found}
    best = max(ratio.values())
    return [lower[f] for f in found if ratio[f] >= best - 0.05]


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """``"; did you mean T_w?"`` (or ``T_w or T_ab``), or ``""`` when nothing is close."""
    found = close_names(name, candidates)
    if not found:
        return ""
    return "; did you mean " + " or ".join(found) + "?"


def field_names(model: Any, path: Iterable[str | int]) -> list[str]:
    """The fields of the pydantic model at ``path`` under ``model`` (e.g. ``("coupling",)``
    -> the fields of the coupling section), [] where the path leaves the models."""
    for part in path:
        fields = getattr(model, "model_fields", None)
        if not fields or not isinstance(part, str) or part not in fields:
            return []
        model = fields[part].annotation
        model = next(
            (a for a in getattr(model, "__args__", ()) if hasattr(a, "model_fields")), model
        )
    fields = getattr(model, "model_fields", None) or {}
    return [info.alias or name for name, info in fields.items()]


def _unclosed_opening(text: str, line: int, column: int) -> int | None:
    """The line (1-based) of the outermost ``[`` or ``{`` still open at the start of line
    ``line`` of ``text`` (or at ``column`` of it for an error inside the line), skipping strings
    and comments; None if every bracket is closed there."""
    lines = text.splitlines(keepends=True)
    end = sum(len(x) for x in lines[: line - 1]) + column - 1
    stack: list[int] = []
    i, n, lineno = 0, min(end, len(text)), 1
    while i < n:
        ch = text[i]
        if ch == "\n":
            lineno += 1
        elif ch == "#":
            while i < n and text[i] != "\n":
                i += 1
            continue
        elif ch in "\"'":
            quote = text[i : i + 3] if text[i : i + 3] in ('"""', "'''") else ch
            i += len(quote)
            while i < n and not text.startswith(quote, i):
                if text[i] == "\n":
                    lineno += 1
                    if len(quote) == 1:
                        break
                if ch == '"' and text[i] == "\\":
                    i += 1
                i += 1
            i += len(quote)
            continue
        elif ch in "[{":
            stack.append(lineno)
        elif ch in "]}" and stack:
            stack.pop()
        i += 1
    return stack[0] if stack else None


def toml_error(text: str, exc: Exception) -> str:
    """``tomllib``'s message for ``text``, with an unclosed array or inline table blamed on the
    line that opened it."""
    message = str(exc)
    at = _AT.search(message)
    if at is None:
        return message
    line, column = int(at.group(1)), int(at.group(2))
    opened = _unclosed_opening(text, line, column)
    lines = text.splitlines()
    # a table header read as a value: the array before it was never closed
    header = 0 < line <= len(lines) and lines[line - 1].lstrip().startswith("[")
    if opened is None or not (message.startswith(_UNCLOSED) or (header and opened < line)):
        return message
    what, closer = ("table", "}") if "inline table" in message else ("array", "]")
    return (
        f"the {what} opened at line {opened} is not closed (a '{closer}' is missing after "
        f"it; the parser stopped at line {at.group(1)}, column {at.group(2)})"
    )
