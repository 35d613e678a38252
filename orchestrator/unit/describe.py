"""A run summary in words: the lines ``hydrocosim run`` prints and the rows of ``report.html``.

Every comparison reads true as written: ``speed rise 50.05 % > 45 %: FAIL``, ``head rise
16.13 % <= 30 %: pass``; a rise that passes only once rounded to the guarantee's resolution
says so (``30.06 %, 30 % rounded``). Both amplitude windows of a closure law are given: the
metric window [0, T_close], which the paper reports, and the whole run, which holds the
passage through the critical speed after the vanes have closed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class RiseCheck:
    """One half of the guarantee verdict: a rise against its limit."""

    quantity: str
    """``speed`` or ``head``."""
    rise_pct: float
    """The rise [% of rated], unrounded."""
    rounded_pct: float
    """The rise rounded half up to the resolution [%] (what the verdict compares)."""
    limit_pct: float
    """The limit [% of rated]."""
    resolution_pct: float
    """The resolution of the rounding [%] (0: none)."""

    @property
    def passed(self) -> bool:
        """The rounded rise within the limit (as :func:`~hydrocosim.unit.metrics.guarantee_check`
        compares them)."""
        return round(self.rounded_pct, 9) <= round(self.limit_pct, 9)

    @property
    def marginal(self) -> bool:
        """Passes once rounded, fails unrounded."""
        return self.passed and round(self.rise_pct, 9) > round(self.limit_pct, 9)

    @property
    def margin_pct(self) -> float:
        """``limit − rise`` [percentage points], unrounded: negative over the limit."""
        return self.limit_pct - self.rise_pct

    def text(self, le: str = "<=") -> str:
        """``speed rise 50.05 % > 45 %: FAIL`` (``le`` is the sign for "at most")."""
        shown = f"{self.rise_pct:.2f} %"
        unrounded = round(self.rise_pct, 9) <= round(self.limit_pct, 9)
        if unrounded != self.passed:  # the rounding decides: show what was compared
            shown += f" ({self.rounded_pct:g} % rounded)"
        sign = le if self.passed else ">"
        verdict = "pass" if self.passed else "FAIL"
        if self.marginal:
            verdict += (
                f", marginal: it fails unrounded ({self.rise_pct:.2f} % > {self.limit_pct:g} %)"
            )
        return f"{self.quantity} rise {shown} {sign} {self.limit_pct:g} %: {verdict}"


UNITS_BY_SUFFIX = (
    ("_mm", "mm"),
    ("_um", "µm"),
    ("_time", "s"),
    ("_times", "s"),
    ("_pu", "pu"),
    ("_m", "m"),
    ("_pct", "%"),
)
"""Units of summary keys by the end of their name."""
UNITS = {
    "speed_max": "pu",
    "speed_min": "pu",
    "head_max": "pu",
    "head_min": "pu",
    "speed_max_law": "pu",
    "head_max_law": "pu",
    "speed_max_full": "pu",
    "head_max_full": "pu",
    "rotor_amplitude_max": "mm",
    "runner_amplitude_max": "mm",
    "settled_amplitude": "mm",
    "response_time": "s",
    "response_time_1pct": "s",
    "closing_time": "s",
    "step": "s",
    "end_time": "s",
    "tank_level_max": "m",
    "tank_level_min": "m",
    "tank_level_initial": "m",
}
"""Units of summary keys whose name does not end in one (:data:`UNITS_BY_SUFFIX`)."""
FRACTIONS = ("_rise", "_margin", "settled_change_")
"""Keys that are fractions of rated (a rise of 0.3 is 30 %)."""


def metric_label(key: str) -> str:
    """``key [unit]`` for an axis: the unit of a summary key, a study input (``T_w``: the
    catalogue's unit; ``law.1.time`` [s]; ``law.1.opening``, ``load.change`` [pu]) or a
    fraction of rated; the key alone if it has none (a count, a verdict)."""
    unit = UNITS.get(key)
    if unit is None:
        unit = next((u for suffix, u in UNITS_BY_SUFFIX if key.endswith(suffix)), None)
    if unit is None and any(f in key for f in FRACTIONS):
        unit = "fraction of rated"
    if unit is None and key.startswith(("law.", "load.")):
        unit = "s" if key.endswith(".time") else "pu"
    if unit is None:
        from hydrocosim.fmus.physics.parameters import catalogue

        entry = catalogue().get(key)
        unit = getattr(entry, "unit", None) if entry is not None else None
    return f"{key} [{unit}]" if unit else key


def rise_checks(s: dict[str, Any]) -> list[RiseCheck]:
    """The speed and head rise checks of a judged closure-law summary ([] if not judged)."""
    if s.get("guarantee_pass") is None or s.get("speed_rise") is None:
        return []
    res = 100.0 * float(s.get("guarantee_resolution") or 0.0)
    return [
        RiseCheck(
            q,
            100.0 * float(s[f"{q}_rise"]),
            100.0 * float(s.get(f"{q}_rise_rounded", s[f"{q}_rise"])),
            100.0 * float(s[f"{q}_rise_limit"]),
            res,
        )
        for q in ("speed", "head")
    ]


def verdict(s: dict[str, Any]) -> str:
    """``PASS``, ``FAIL``, ``not judged: ...`` or ``""`` (no guarantee for this scenario)."""
    if s.get("guarantee_pass") is not None:
        return "PASS" if s["guarantee_pass"] else "FAIL"
    return s.get("guarantee_note") or ""


def _fmt(v: Any, spec: str = ".4f") -> str:
    return "n/a" if v is None else format(v, spec)


def status_line(s: dict[str, Any]) -> str:
    """``case 1.1 (fit5, per-unit): complete, ended early: ...``."""
    state = (
        "complete"
        if s["complete"]
        else f"INCOMPLETE, results up to t = {_fmt(s.get('last_time'), '.6g')} s "
        f"(the last good point): {s.get('error')}"
    )
    ended = f", ended early: {s['end_reason']}" if s.get("end_reason") else ""
    return f"case {s['case']} ({s['parameter_set']}, {s['formulation']}): {state}{ended}"


def amplitude_lines(s: dict[str, Any]) -> list[str]:
    """Rotor and runner amplitudes, over [0, T_close] and over the whole run for a closure
    law, with the paper's values where it gives them."""
    p = s.get("paper") or {}

    def vs(key: str, pkey: str | None = None) -> str:
        ref = p.get(pkey or key)
        return _fmt(s.get(key), ".3f") + (f" (paper {ref:g})" if ref is not None else "")

    t_close = s.get("closing_time")
    window = f" over [0, {t_close:g}] s" if t_close is not None else ""
    lines = [
        f"  rotor{window}: max |x1| {vs('rotor_x_max_mm')} mm, max |y1| "
        f"{vs('rotor_y_max_mm')} mm, radial {_fmt(s.get('rotor_radial_max_mm'), '.3f')} mm",
        f"  runner{window}: max |x2| {_fmt(s.get('runner_x_max_mm'), '.3f')} mm, max |y2| "
        f"{_fmt(s.get('runner_y_max_mm'), '.3f')} mm, radial "
        f"{_fmt(s.get('runner_radial_max_mm'), '.3f')} mm",
    ]
    if t_close is not None and s.get("rotor_radial_max_full_mm") is not None:
        line = (
            f"  rotor over the whole run: radial {s['rotor_radial_max_full_mm']:.3f} mm at "
            f"t = {_fmt(s.get('rotor_peak_full_time'), '.2f')} s (speed "
            f"{_fmt(s.get('rotor_peak_full_speed_pu'), '.3f')} pu)"
        )
        passages = s.get("critical_passage_times") or []
        if passages and s.get("critical_speed_pu") is not None:
            line += (
                f"; passes the critical speed {s['critical_speed_pu']:.3f} pu at "
                f"t = {passages[0]:.2f} s"
            )
        lines.append(line)
    return lines


def guarantee_lines(s: dict[str, Any]) -> list[str]:
    """The verdict and each rise against its limit (or why there is no verdict)."""
    lines = []
    if s.get("guarantee_note"):
        lines.append(f"  guarantee: {s['guarantee_note']}")
    checks = rise_checks(s)
    if checks:
        ref = (s.get("paper") or {}).get("guarantee_pass")
        paper = "" if ref is None else f" (paper: {'pass' if ref else 'fail'})"
        lines.append(f"  guarantee NB/T 10342-2019: {verdict(s)}{paper}")
        lines.extend(f"    {c.text()}" for c in checks)
    return lines


def tank_lines(s: dict[str, Any]) -> list[str]:
    """Upsurge and downsurge of the surge tank level (runs with a tank)."""
    if s.get("tank_upsurge_m") is None:
        return []
    return [
        f"  surge tank: upsurge {s['tank_upsurge_m']:.3f} m (level {s['tank_level_max']:.3f} m "
        f"at t = {s['tank_level_max_time']:.2f} s), downsurge {s['tank_downsurge_m']:.3f} m "
        f"(level {s['tank_level_min']:.3f} m at t = {s['tank_level_min_time']:.2f} s)"
    ]


def format_summary(s: dict[str, Any]) -> str:
    """Human-readable lines of a run summary, with the paper's values where given."""
    p = s.get("paper") or {}

    def vs(key: str, pkey: str | None = None, spec: str = ".4f") -> str:
        ref = p.get(pkey or key)
        return _fmt(s.get(key), spec) + (f" (paper {ref:g})" if ref is not None else "")

    law = ""
    if s.get("closing_time") is not None and (
        s.get("speed_max_law") != s.get("speed_max") or s.get("head_max_law") != s.get("head_max")
    ):
        law = (
            f"; over the law's [0, {s['closing_time']:g}] s: speed "
            f"{_fmt(s.get('speed_max_law'))}, head {_fmt(s.get('head_max_law'))}"
        )
    lines = [
        status_line(s),
        f"  max speed {vs('speed_max')} at {vs('speed_max_time', spec='.2f')} s{law}",
        f"  max head  {vs('head_max')} at {vs('head_max_time', spec='.2f')} s",
        *amplitude_lines(s),
        *tank_lines(s),
    ]
    if "load_change_time" in s:
        lines.append(
            f"  steady |x1| {vs('steady_x_max_mm', 'steady_x_mm', '.3f')} mm; settled "
            f"|x1| {vs('settled_x_max_mm', 'settled_x_mm', '.3f')} mm, change "
            f"{vs('settled_change_x', spec='+.3f')}; response time "
            f"{vs('response_time', spec='.2f')} s"
        )
    lines.extend(guarantee_lines(s))
    return "\n".join(lines)
