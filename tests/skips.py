"""The skips a run may have: ``tests/allowed_skips.txt`` lists the reasons, and with
``HYDROCOSIM_CHECK_SKIPS=1`` (``.ci/run``) a test skipped for any other reason fails the run
(tests/conftest.py). A missing build, package or tool is a failure, never a skip."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

ALLOWED = Path(__file__).with_name("allowed_skips.txt")
"""One regular expression a line, searched in the skip reason; ``#`` starts a comment."""
CHECK = "HYDROCOSIM_CHECK_SKIPS"
"""Environment variable: set to 1, a skip whose reason :data:`ALLOWED` lacks fails the run."""


def allowed_reasons(path: Path = ALLOWED) -> list[re.Pattern[str]]:
    """The patterns of the allowed skip reasons in ``path``."""
    lines = (line.split("#", 1)[0].strip() for line in path.read_text().splitlines())
    return [re.compile(line) for line in lines if line]


def reason_of(report: Any) -> str:
    """The reason of a skipped test or collector (its report's ``longrepr``)."""
    text = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
    return text.removeprefix("Skipped: ")


def unexpected(
    skips: list[tuple[str, str]], allowed: list[re.Pattern[str]]
) -> list[tuple[str, str]]:
    """The ``(test, reason)`` pairs of ``skips`` whose reason no pattern of ``allowed`` finds."""
    return [(node, why) for node, why in skips if not any(p.search(why) for p in allowed)]
