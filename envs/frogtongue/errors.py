"""The frogtongue exception tree. Every error the native core reports is one of these."""

from __future__ import annotations

__all__ = [
    "FrogtongueError",
    "ParameterError",
    "InputError",
    "SimulationDiverged",
    "TrialFormatError",
    "InternalError",
]


class FrogtongueError(Exception):
    """Base class of every frogtongue error."""


class ParameterError(FrogtongueError, ValueError):
    """An invalid parameter set. ``field`` is the dotted path of the offending field."""

    field: str = ""


class InputError(FrogtongueError, ValueError):
    """Bad arguments to a call (shape, NaN, empty series, ...). ``argument`` names it."""

    def __init__(self, message: str, argument: "str | None" = None) -> None:
        super().__init__(message)
        # Messages read "argument: what is wrong"; the native core sets `argument` itself.
        self.argument = argument if argument is not None else message.split(":", 1)[0]


class SimulationDiverged(FrogtongueError, ArithmeticError):
    """The state became non-finite or implausibly fast. ``time_s`` and ``state`` say where."""

    time_s: float = float("nan")
    state = None


class TrialFormatError(FrogtongueError, ValueError):
    """A malformed trial folder (DESIGN §4). ``file``, ``column`` and ``row`` say where.

    ``file`` is the offending file's path (a string), ``column`` the CSV column header (or the
    ``trial.toml`` key, dotted, e.g. ``"provenance.seed"``) and ``row`` the 1-based data row (row 1 is
    the first line after the CSV header). Any of them is ``None`` where it does not apply.
    ``reason`` is the message without the location prefix.
    """

    def __init__(self, reason: str, file: "str | None" = None, column: "str | None" = None,
                 row: "int | None" = None) -> None:
        where = [str(file)] if file is not None else []
        if column is not None:
            where.append(f"column {column!r}")
        if row is not None:
            where.append(f"row {row}")
        super().__init__(f"{', '.join(where)}: {reason}" if where else reason)
        self.reason = reason
        self.file = None if file is None else str(file)
        self.column = column
        self.row = row

    def __reduce__(self):
        return (type(self), (self.reason, self.file, self.column, self.row))


class InternalError(FrogtongueError, RuntimeError):
    """A bug in the native core: a Rust panic, caught at the binding and reported here instead of
    aborting the interpreter or raising pyo3's ``PanicException`` (a ``BaseException``). The
    message says where it happened; please report it."""
