"""What the command lines share: an argument parser whose errors are one line, and a one-line error report."""

from __future__ import annotations

import argparse
import sys


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line, ``prog: error: message``, exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def fail(prog: str, error: BaseException | str, status: int = 2) -> int:
    """Write ``error`` on one line as ``prog: error: ...`` (its whitespace folded) to stderr; returns ``status``."""
    sys.stderr.write(f"{prog}: error: {' '.join(str(error).split())}\n")
    return status
