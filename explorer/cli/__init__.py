"""The command line (`python -m explorer ...`, `explorer ...`) and the benchmark."""

__all__ = ["main"]


def __getattr__(name: str):
    """`main`, imported on first use: `explorer.cli.serve` (launch.py) imports this package without the
    commands (and numba, which they import)."""
    if name == "main":
        from explorer.cli.commands import main

        return main
    raise AttributeError(f"module 'explorer.cli' has no attribute {name!r}")
