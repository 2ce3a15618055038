# `pip install pre-commit && pre-commit install`: ruff (lint, then format) and snakefmt on
# every commit; `pre-commit run --all-files` checks the whole tree. Versions as in pyproject.toml.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff
      - id: ruff-format
  - repo: https://github.com/snakemake/snakefmt
    rev: v2.1.0
    hooks:
      - id: snakefmt
