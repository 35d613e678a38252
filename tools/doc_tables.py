"""The result tables of the documentation, made from the JSON the commands write: the command
of :mod:`doctables` (tools/doctables/, whose docstring says how it works and how a table is
added).

    python tools/doc_tables.py            # rewrite every generated table of the docs
    python tools/doc_tables.py --check    # exit 1, naming the pages, if a page differs
    python tools/doc_tables.py --refresh suite.json [...]   # rerun what writes a source first
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from doctables import *  # noqa: F403  (the tests use the names)
from doctables import main

if __name__ == "__main__":
    sys.exit(main())
