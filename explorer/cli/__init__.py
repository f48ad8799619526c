"""The command line (`python -m explorer ...`, `explorer ...`) and the benchmark."""

from explorer.cli.commands import main  # noqa: E402

__all__ = ["main"]
