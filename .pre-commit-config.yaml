# pre-commit hooks: `pip install pre-commit && pre-commit install` (see CONTRIBUTING.md).
# The same checks run in .ci/run. The tree is not reformatted: no ruff-format hook on purpose.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff
  - repo: local
    hooks:
      # mypy and import-linter run from the project's own environment (`pip install -e '.[test,lint]'`):
      # both must import numpy, transitions, PySide6 ... to check what CI checks, which an isolated
      # hook environment would not have.
      - id: mypy
        name: mypy (packages listed in [tool.mypy] files)
        entry: mypy
        language: system
        types: [python]
        pass_filenames: false
      - id: lint-imports
        name: import-linter (layering contracts in pyproject.toml)
        entry: lint-imports
        language: system
        types: [python]
        pass_filenames: false
