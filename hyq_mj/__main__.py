"""``python -m hyq_mj``: the package's commands, one line each; ``python -m hyq_mj COMMAND [options]`` runs one."""

from __future__ import annotations

import importlib
import sys

COMMANDS = {
    "run": "the paper's experiment: the walking cycle under PID and gain scheduling, Table 3's criteria, figures, "
           "CSV and an optional video",
    "tune": "the paper's design path: valve bench, linear against non-linear, PID gains tuned to the step "
            "specification (about 70 s)",
    "demo": "a PID hold, a 20° move and a hold, the read-outs printed every 100 ms",
}


def usage() -> str:
    """The list of commands."""
    width = max(len(name) for name in COMMANDS)
    lines = ["usage: python -m hyq_mj COMMAND [options]   (or python -m hyq_mj.COMMAND; --help on each)", "",
             "commands:"]
    lines += [f"  {name:<{width}}  {text}" for name, text in COMMANDS.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if not args or args[0] in ("-h", "--help"):
        print(usage())
        return 0
    if args[0] not in COMMANDS:
        print(f"error: unknown command {args[0]!r}; choose one of {', '.join(COMMANDS)}", file=sys.stderr)
        return 2
    return importlib.import_module(f"hyq_mj.{args[0]}").main(args[1:])


if __name__ == "__main__":
    raise SystemExit(main())
