"""The one line a command prints when SIGINT or SIGTERM ends it (docs/faults.md, "Endings of every command").

`run`, `paper` and `sweep` end with their own line (the iterations or tasks done, where they are) and a
summary.json / sweep.json whose status is "interrupted". The others (`crosscheck`, `bench`, `replay`,
`identify`, `analyze`, `transfer`) write their files only at their end, each through a temporary file renamed
into place (`mjilc.io.outputs.atomic_write`), so an interrupted one has written no complete output it did not
finish: `interrupted_line` names the signal and the command, exit 130.
"""

from __future__ import annotations

from typing import Sequence

__all__ = ["interrupted_line"]


def interrupted_line(exc: BaseException, argv: Sequence[str]) -> str:
    """"mjilc: COMMAND interrupted by SIGTERM|SIGINT; ..." for the KeyboardInterrupt (or `Terminated`) `exc`.

    Imports nothing: the signal may have come in the middle of the command's import of scipy, and importing the
    learning driver now would import scipy again from its half-made modules (a NameError or ImportError
    traceback instead of this line). `Terminated` is `mjilc.startup`'s (light) class, or the learning driver's
    when that module is loaded (it is then imported already, so looking it up costs nothing)."""
    import sys

    from ..startup import Terminated

    driver = sys.modules.get("mjilc.learning.driver")
    kinds = (Terminated, getattr(driver, "Terminated", Terminated))
    name = "SIGTERM" if isinstance(exc, kinds) else "SIGINT"
    command = next((a for a in argv if not a.startswith("-")), "")
    what = f"mjilc {command}" if command else "mjilc"
    return f"mjilc: interrupted: {what} ended by {name} before it finished; its outputs are not complete"
