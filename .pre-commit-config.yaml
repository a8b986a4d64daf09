# pre-commit hooks (STYLE.md §5.18: the Gymnasium/hpp-python set). Every hook runs a tool that
# `make setup` installs in .venv (ruff, codespell, pre-commit-hooks; versions in pyproject.toml),
# so nothing is fetched from hook repositories and the versions match `make lint`.
#
#   make setup && .venv/bin/pre-commit install   # then the hooks run on every `git commit`
#   .venv/bin/pre-commit run --all-files         # or run them once over the whole tree
#
# pyright is not a hook (it checks the whole project at once): `make lint` runs it.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check --fix
        entry: .venv/bin/ruff check --fix --force-exclude
        language: system
        types_or: [python, pyi]
        require_serial: true
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format --force-exclude
        language: system
        types_or: [python, pyi]
        require_serial: true
      - id: codespell
        name: codespell
        entry: .venv/bin/codespell
        language: system
        types: [text]
      - id: check-added-large-files  # keeps stray MCAP recordings out (default limit 500 kB)
        name: check for added large files
        entry: .venv/bin/check-added-large-files
        language: system
        stages: [pre-commit, pre-push, manual]
      - id: check-toml
        name: check toml
        entry: .venv/bin/check-toml
        language: system
        types: [toml]
      - id: check-yaml
        name: check yaml
        entry: .venv/bin/check-yaml
        language: system
        types: [yaml]
      - id: end-of-file-fixer
        name: fix end of files
        entry: .venv/bin/end-of-file-fixer
        language: system
        types: [text]
        stages: [pre-commit, pre-push, manual]
      - id: debug-statements
        name: debug statements (python)
        entry: .venv/bin/debug-statement-hook
        language: system
        types: [python]
      - id: detect-private-key
        name: detect private key
        entry: .venv/bin/detect-private-key
        language: system
        types: [text]
