"""Is an FMU that hydrocosim built still what it built? The instantiation token (FMI 2.0 GUID)
of every FMU hydrocosim builds is a hash of the FMU's content: the native FMUs' a UUID 5 of
the model description and the sources (:func:`hydrocosim.fmus.native.generate.
instantiation_token`; the binary holds the same token and refuses another), the pythonfmu
FMUs' a UUID 5 of every member (:func:`hydrocosim.fmus.build.content_guid`). An FMU whose
model description was edited afterwards (value references swapped, a unit changed) keeps its
token but no longer its content: :func:`content_problem` recomputes the hash and says so,
before the FMU is loaded. FMUs of other tools are not judged."""

from __future__ import annotations

import os
import re
import zipfile
from functools import lru_cache
from pathlib import Path

_TOKEN = re.compile(r'\b(?:guid|instantiationToken)="([^"]*)"')
_TOOL = re.compile(r'\bgenerationTool="([^"]*)"')
NATIVE_TOOL = "(native C, fmus/native)"
"""The end of the native FMUs' ``generationTool``."""
PYTHONFMU_PACKAGE = "resources/hcs_"
"""Where the pythonfmu FMUs hydrocosim builds keep their package (``hcs_<hash>_<fmu>``)."""


def content_problem(path: Path | str) -> str | None:
    """None unless ``path`` is an FMU built by hydrocosim whose token is not the hash of its
    content; then what is wrong, one line. Results are cached by the file's size, time and
    inode."""
    path = Path(path)
    try:
        st = os.stat(path)
    except OSError:
        return None  # a missing file is reported where it is opened
    return _problem(str(path.resolve()), st.st_size, st.st_mtime_ns, st.st_ino)


@lru_cache(maxsize=256)
def _problem(path: str, size: int, mtime: int, inode: int) -> str | None:
    try:
        with zipfile.ZipFile(path) as z:
            md = z.read("modelDescription.xml").decode("utf-8")
            tool = _TOOL.search(md)
            token = _TOKEN.search(md)
            if tool is None or token is None:
                return None
            names = [i.filename for i in z.infolist() if not i.is_dir()]
            if tool.group(1).endswith(NATIVE_TOOL):
                expected = _native_token(z, names, token.group(1))
            elif any(n.startswith(PYTHONFMU_PACKAGE) for n in names):
                expected = _pythonfmu_guid(z, names, md)
            else:
                return None
    except (OSError, KeyError, UnicodeDecodeError, zipfile.BadZipFile):
        return None  # not readable as an FMU: reported where it is read
    if expected == token.group(1):
        return None
    return (
        f"its model description is not the one it was built with: its instantiation token "
        f"{token.group(1)} is not the hash of its content ({expected}), it was edited after "
        "the build (value references, units, ...); rebuild it"
    )


def _native_token(z: zipfile.ZipFile, names: list[str], token: str) -> str:
    from .native.generate import TOKEN_PLACEHOLDER, instantiation_token

    old, new = token.encode(), TOKEN_PLACEHOLDER.encode()
    contents = {n: z.read(n).replace(old, new) for n in names if not n.startswith("binaries/")}
    return instantiation_token(contents)


def _pythonfmu_guid(z: zipfile.ZipFile, names: list[str], md: str) -> str:
    from .build import content_guid

    return content_guid(md, {n: z.read(n) for n in names})
