"""Messages that help: "did you mean" for misspelt parameter and field names, a TOML syntax
error at the line where it is, a missing extra named as the extra to install (exit 2, never an
internal error), and the command line's help and version."""

from __future__ import annotations

import builtins
from pathlib import Path

import pytest

import hydrocosim
from hydrocosim import cli
from hydrocosim.errors import missing_extra
from hydrocosim.unit.hints import close_names, toml_error

ROOT = Path(__file__).resolve().parents[1]
STEADY = ROOT / "scenarios" / "load" / "steady.toml"


def _error(argv, capsys) -> str:
    assert cli.main([*argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


def test_a_misspelt_parameter_gets_the_closest_names(tmp_path, capsys):
    err = _error(["run", str(STEADY), "--set", "T_ww=2", "--out", str(tmp_path / "o")], capsys)
    assert err.rstrip().endswith("did you mean T_w?")
    with pytest.raises(hydrocosim.ScenarioError, match=r"did you mean T_w\?$"):
        hydrocosim.run(STEADY, T_ww=2.0)
    with pytest.raises(hydrocosim.ScenarioError, match=r"did you mean end_time"):
        hydrocosim.run(STEADY, end_tme=2.0)
    assert close_names("OMEGA_R", ["omega_r", "mu"]) == ["omega_r"]  # case ignored first
    assert close_names("zzzz", ["T_w", "T_ab"]) == []


@pytest.mark.parametrize(
    ("edit", "field", "hint"),
    [
        (("step = 0.01", "stepp = 0.01"), "coupling.stepp", "did you mean step?"),
        (("[coupling]", "[couplng]"), "couplng", "did you mean coupling?"),
        (("end_time", "end_tim"), "scenario.end_tim", "did you mean end_time?"),
    ],
)
def test_a_misspelt_field_gets_the_closest_names(tmp_path, capsys, edit, field, hint):
    path = tmp_path / "x.toml"
    path.write_text(STEADY.read_text().replace(*edit, 1))
    err = _error(["run", str(path)], capsys)
    assert f"{path}: {field}: unknown field" in err and err.rstrip().endswith(hint)


def test_an_unclosed_array_is_blamed_on_the_line_that_opened_it(tmp_path, capsys):
    text = (
        '[scenario]\ncase = "x"\nformulation = "per-unit"\nparameter_set = "fit5"\n\n'
        '[governor]\nmode = "law"\nlaw = [[0.0, 1.0], [4.0, 0.7], [20.0, 0.0]\n\n[output]\n'
    )
    path = tmp_path / "x.toml"
    path.write_text(text)
    err = _error(["run", str(path)], capsys)
    assert "the array opened at line 8 is not closed" in err
    assert "the parser stopped at line 10" in err
    # brackets inside strings and comments do not count; other errors keep tomllib's line
    import tomllib

    text = 'a = "[" # [\nlaw = [\n  [1, 2],\n\n[b]\n'
    with pytest.raises(tomllib.TOMLDecodeError) as exc:
        tomllib.loads(text)
    assert toml_error(text, exc.value).startswith("the array opened at line 2 is not closed")
    with pytest.raises(tomllib.TOMLDecodeError) as exc:
        tomllib.loads("x =\n")
    assert toml_error("x =\n", exc.value) == str(exc.value)


@pytest.mark.parametrize(
    ("module", "extra"),
    [("distributed", "studies"), ("pymoo", "studies"), ("pythonfmu3", "interop")],
)
def test_a_missing_extra_is_bad_input_naming_the_extra(monkeypatch, capsys, module, extra):
    real_import = builtins.__import__

    def without(name, *args, **kwargs):
        if name.split(".")[0] == module:
            raise ModuleNotFoundError(f"No module named {module!r}", name=module)
        return real_import(name, *args, **kwargs)

    def command(args):  # a verb that needs the package, as sweep needs distributed
        __import__(module)
        return 0

    parser = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    sub = next(a for a in parser._actions if a.dest == "command")
    sub.choices["build"].set_defaults(func=command)
    monkeypatch.setattr(builtins, "__import__", without)
    assert cli.main(["build"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error" not in err
    assert f"install hydrocosim[{extra}] (pip install 'hydrocosim[{extra}]'" in err
    # a module that is not an extra's stays an internal error (a broken install)
    assert missing_extra(ModuleNotFoundError("x", name="numpy")) is None


def test_fmi_3_without_pythonfmu3_names_the_interop_extra(tmp_path, monkeypatch, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "pythonfmu3", None)  # as if not installed
    assert cli.main(["build", "--fmi", "3", "--out", str(tmp_path / "fmus")]) == 2
    err = capsys.readouterr().err
    assert "the package 'pythonfmu3' (for FMI 3.0 pythonfmu FMUs, --fmi 3) is not installed" in err
    assert "install hydrocosim[interop]" in err and not (tmp_path / "fmus").exists()


def test_help_and_version_say_what_they_should(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"hydrocosim {hydrocosim.__version__}"
    text = cli.build_parser()._subparsers._group_actions[0].choices["run"].format_help()
    assert "input option" not in text and "extrapolated (linear)" in " ".join(text.split())
    assert "report" in cli.build_parser().format_help()
