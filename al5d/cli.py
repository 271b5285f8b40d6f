"""What every command shares: one-line errors and exit codes."""

from __future__ import annotations

from collections.abc import Callable
from functools import wraps
from typing import TypeVar

from rich.console import Console

from al5d.errors import AL5DError

F = TypeVar("F", bound=Callable[..., int])
err_console = Console(stderr=True, highlight=False)


def fail(message: str, prog: str = "", code: int = 1) -> int:
    """Print ``prog: error: message`` on one line of stderr; return the exit code."""
    prefix = f"{prog}: " if prog else ""
    err_console.print(f"{prefix}[bold red]error:[/] {message}", markup=True, soft_wrap=True)
    return code


def friendly_errors(prog: str) -> Callable[[F], F]:
    """Turn our errors into ``prog: error: ...`` and exit 1; Ctrl-C into exit 130."""

    def deco(fn: F) -> F:
        @wraps(fn)
        def run(*args: object, **kwargs: object) -> int:
            try:
                return fn(*args, **kwargs)
            except AL5DError as e:
                return fail(str(e), prog)
            except KeyboardInterrupt:
                err_console.print(f"{prog}: interrupted")
                return 130

        return run  # type: ignore[return-value]

    return deco


def console_entry(main: Callable[[], int], prog: str) -> int:
    """Run a command's ``main``; an OSError (disk, permissions) becomes one line, not a traceback."""
    try:
        return main()
    except OSError as e:
        return fail(str(e), prog)
