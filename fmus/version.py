"""The one version number of hydrocosim: the distribution's (``pyproject.toml`` reads it from
here) and every FMU's ``version`` attribute. Between releases it is the next release's
development version (``X.Y.Z.dev0``, CHANGELOG.md's *Unreleased - X.Y.Z*); cutting a release
sets it to ``X.Y.Z`` and dates that section (tests/test_api.py checks the two agree)."""

__version__ = "0.3.0.dev0"
