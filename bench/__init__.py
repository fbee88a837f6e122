"""Benchmarks: each module's ``measure(quick=False)`` returns rows of
``{quantity, value, unit, command}``; ``python -m bench.run`` (``make bench``) collects them."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path

PX4_SITL = Path(__file__).with_name("px4_sitl.json")
"""Rows measured by hand on PX4 SITL (it cannot run in CI), each with its command and date:
the benchmarks that fly append them beside their simulator rows."""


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


def px4_sitl_rows(section: str) -> list[dict]:
    """The recorded PX4 SITL rows of ``section`` (``[]`` if none are recorded)."""
    if not PX4_SITL.exists():
        return []
    return list(json.loads(PX4_SITL.read_text()).get(section, []))
