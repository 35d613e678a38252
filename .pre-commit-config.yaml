# pre-commit hooks (CONTRIBUTING.md): `pre-commit install` once, in the project's venv.
# Every hook is local and runs the tools of the project's venv (.venv, as in the README), so
# they need no network and check with the versions the project pins.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types_or: [python, pyi]
        require_serial: true
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format --force-exclude
        language: system
        types_or: [python, pyi]
        require_serial: true
      - id: mypy
        name: mypy (tools/typecheck.py)
        entry: .venv/bin/python tools/typecheck.py
        language: system
        types: [python]
        pass_filenames: false
        require_serial: true
      - id: clang-format
        name: clang-format (.clang-format)
        entry: clang-format -i
        language: system
        files: '^(fmus/native/c|tests/native_host)/.*\.[ch]$'
      - id: trailing-whitespace
        name: no trailing whitespace
        entry: '[ \t]+$'
        language: pygrep
        types: [text]
        exclude: '\.(ssp|fmu|parquet|png)$'
