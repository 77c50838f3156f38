# ruff lint and format on every commit, with the ruff of the project's environment
# (pip install -e '.[test]' installs it): `pip install pre-commit && pre-commit install`.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
