"""One exception hierarchy for the master, mapped to the CLI's exit codes.

* :class:`HydrocosimError` — base; ``exit_code`` tells the CLI what to return.
* Bad input (exit 2): :class:`ScenarioError` (a scenario file or override), :class:`ModelError`
  (an FMU that cannot be loaded or lacks a variable), :class:`InvalidConnectionError`
  (a coupling that fails its checks).
* Run failure (exit 1): :class:`FMUError` (an FMU call failed or produced NaN/Inf),
  :class:`RunInterrupted` (Ctrl-C), :class:`RunError` (anything else that stopped the stepping).

Every message is one line (:func:`one_line`).
"""

from __future__ import annotations

EXIT_OK = 0
"""Exit status of a successful command."""
EXIT_RUN_FAILURE = 1
"""Exit status when a run stopped early (FMU failure, NaN/Inf, interrupt)."""
EXIT_BAD_INPUT = 2
"""Exit status for bad input: scenario file, override, FMU file or connection."""


def printable(text: object) -> str:
    """``text`` safe for a terminal: control and format characters (ANSI escape sequences,
    carriage returns, bidirectional overrides, ...) shown as escapes (``\\x1b``), line
    breaks and tabs kept. Every line the command line prints goes through it: a scenario's
    ``case`` or an FMU's log message cannot drive the terminal."""
    import unicodedata

    out = []
    for ch in str(text):
        if ch in "\n\t" or unicodedata.category(ch) not in ("Cc", "Cf", "Zl", "Zp"):
            out.append(ch)
        else:
            code = ord(ch)
            out.append(f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}")
    return "".join(out)


def one_line(text: str) -> str:
    """``text`` with its line breaks (and the blanks around them) turned into single spaces."""
    return " ".join(part.strip() for part in str(text).splitlines() if part.strip())


class HydrocosimError(Exception):
    """Base class of every error the master raises on purpose."""

    exit_code: int = EXIT_RUN_FAILURE

    def __str__(self) -> str:
        return one_line(super().__str__())


class ScenarioError(HydrocosimError):
    """A scenario file or command-line override is invalid.

    The message names the file, the field and what was expected, on one line.
    """

    exit_code = EXIT_BAD_INPUT

    def __init__(self, file: str, field: str, expected: str) -> None:
        self.file = file
        """Scenario file (or ``"command line"`` for an override)."""
        self.field = field
        """Dotted field name, e.g. ``coupling.step``."""
        self.expected = one_line(expected)
        """What was expected, and what was found."""
        self.option: str | None = None
        """For an override: how it was given (``--set T_w``, the keyword ``T_w``); the
        message names it, :attr:`field` stays the dotted field."""
        super().__init__(f"{file}: {field}: {self.expected}")


class ModelError(HydrocosimError):
    """An FMU cannot be loaded or used (missing file, not co-simulation, unknown variable)."""

    exit_code = EXIT_BAD_INPUT


class InvalidConnectionError(HydrocosimError):
    """A connection fails its checks (unknown end, wrong causality or type, unit mismatch)."""

    exit_code = EXIT_BAD_INPUT


class InterfaceMismatch(InvalidConnectionError, ScenarioError):
    """An FMU named in a scenario's ``[fmus]`` whose interface differs from its block's:
    both a connection error and a scenario error on that field (``file: fmus.Block: ...``)."""


class FMUError(HydrocosimError):
    """An FMU failed during the run: a call returned Discard/Error/Fatal, raised, or an output
    became NaN/Inf. Names the block, the variable (if one) and the simulation time [s]."""

    exit_code = EXIT_RUN_FAILURE

    def __init__(
        self,
        block: str,
        time: float,
        reason: str,
        variable: str | None = None,
        status: str | None = None,
    ) -> None:
        self.block = block
        """Name of the failing block (FMU instance)."""
        self.time = time
        """Communication point [s] at which the failure was seen (start of the failing step)."""
        self.reason = reason
        """What happened, with the FMU's own last log message if it sent one."""
        self.variable = variable
        """Variable concerned (NaN/Inf output), or ``None`` for a failed call."""
        self.status = status
        """FMI status name (``"discard"``, ``"error"``, ``"fatal"``) or ``None``."""
        where = f"{block}.{variable}" if variable else block
        super().__init__(f"FMU {where} at t = {time:.6g} s: {reason}")


class RunInterrupted(HydrocosimError):
    """The run was interrupted (Ctrl-C, SIGTERM or SIGHUP); partial results are kept."""

    exit_code = EXIT_RUN_FAILURE

    def __init__(self, time: float, signum: int | None = None) -> None:
        import signal

        self.time = time
        """Last communication point reached [s]."""
        self.signal = signum
        """The signal that ended the run (``None``: Ctrl-C or a KeyboardInterrupt)."""
        by = ""
        if signum is not None and signum != signal.SIGINT:
            from .signals import signal_name

            by = f" by {signal_name(signum)}"
        super().__init__(f"interrupted{by} at t = {time:.6g} s")


class RunError(HydrocosimError):
    """The stepping stopped on an unexpected exception (not an FMU call failure, e.g. a
    simulator adapter or a manipulator raised); partial results are kept."""

    exit_code = EXIT_RUN_FAILURE

    def __init__(self, time: float, reason: str) -> None:
        self.time = time
        """Last communication point reached [s]."""
        self.reason = reason
        """The exception, as ``Type: message``."""
        super().__init__(f"run stopped at t = {time:.6g} s by an unexpected error: {reason}")


OPTIONAL_PACKAGES: dict[str, tuple[str, str]] = {
    "dask": ("studies", "the study verbs sweep, optimize, calibrate"),
    "distributed": ("studies", "the study verbs sweep, optimize, calibrate"),
    "pymoo": ("studies", "hydrocosim optimize"),
    "bokeh": ("studies", "the Dask dashboard"),
    "tomli_w": ("studies", "the scenario files a study writes"),
    "pythonfmu3": ("interop", "FMI 3.0 pythonfmu FMUs, --fmi 3"),
    "libcosimpy": ("interop", "libcosim"),
    "ecospy": ("interop", "ecos"),
    "pyinstrument": ("bench", "profiling"),
}
"""The packages of hydrocosim's extras (pyproject.toml): import name -> (extra, what needs it)."""


def missing_extra(exc: BaseException) -> str | None:
    """For a :class:`ModuleNotFoundError` of a package of an extra, the one-line message that
    says which extra to install (the command line exits 2 with it); None for anything else."""
    if not isinstance(exc, ModuleNotFoundError) or not exc.name:
        return None
    top = exc.name.split(".")[0]
    if top not in OPTIONAL_PACKAGES:
        return None
    extra, what = OPTIONAL_PACKAGES[top]
    return (
        f"the package {top!r} (for {what}) is not installed: install hydrocosim[{extra}] "
        f"(pip install 'hydrocosim[{extra}]', or '.[{extra}]' in the source folder)"
    )
