"""Benchmarks: each module's ``measure(quick=False)`` returns rows of
``{quantity, value, unit, command}``; ``python -m bench.run`` (``make bench``) collects them."""

from __future__ import annotations

import argparse
from collections.abc import Callable


def table(rows: list[dict]) -> str:
    """Rows as a markdown table."""
    lines = ["| quantity | value | unit | command |", "|---|---|---|---|"]
    lines += [f"| {r['quantity']} | {r['value']} | {r['unit']} | `{r['command']}` |" for r in rows]
    return "\n".join(lines)


def script(measure: Callable[..., list[dict]], description: str | None) -> int:
    """The command line of one benchmark module: ``[--quick]``, prints its table."""
    parser = argparse.ArgumentParser(description=(description or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    print(table(measure(quick=args.quick)), flush=True)
    return 0
