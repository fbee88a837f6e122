"""``make bench``: run every benchmark module and write ``bench/results.md`` and ``results.json``.

Each module exposes ``measure(quick=False) -> list[dict]`` (quantity, value, unit, command).
A module that cannot run here (missing data, a failing peer) is reported, not fatal.
Benchmarks are never timed tests: numbers live here, with the command behind each.
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import time
from pathlib import Path

MODULES = (
    "accuracy_bench",
    "stream_bench",
    "false_command_bench",
    "eval_bench",
    "sim_bench",
    "service_bench",
    "tracker_bench",
    "tracker_agreement_bench",
    "live_chain_bench",
    "tracker_peer_bench",
    "tracker_pose_bench",
    "stall_bench",
    "brake_bench",
    "flight_bench",
    "console_bench",
    "people_bench",
    "rest_load_bench",
)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--only", nargs="*", default=None)
    args = parser.parse_args()
    here = Path(__file__).parent
    sections: dict[str, list[dict] | str] = {}
    previous = here / "results.json"
    if args.only and previous.exists():  # a partial run updates its sections, keeps the rest
        sections = {k: v for k, v in json.loads(previous.read_text()).items() if k in MODULES}
    for name in MODULES:
        if args.only and name not in args.only:
            continue
        try:
            module = importlib.import_module(f"bench.{name}")
        except ModuleNotFoundError as error:
            sections[name] = f"not available: {error}"
            continue
        started = time.perf_counter()
        try:
            try:
                rows = module.measure(quick=args.quick)
            except TypeError:
                rows = module.measure()
            sections[name] = rows
        except Exception as error:  # a benchmark failing must not hide the others
            sections[name] = f"failed: {type(error).__name__}: {error}"
        print(f"{name}: {time.perf_counter() - started:.0f} s")
    machine = f"{platform.machine()}, {platform.python_version()}, {platform.node()}"
    lines = [
        "# Benchmarks",
        "",
        f"Written by `make bench` on {time.strftime('%Y-%m-%d')} ({machine}).",
        "",
    ]
    for name in (m for m in MODULES if m in sections):
        rows = sections[name]
        lines += [f"## {name}", ""]
        if isinstance(rows, str):
            lines += [rows, ""]
            continue
        lines += ["| quantity | value | unit | command |", "|---|---|---|---|"]
        lines += [
            f"| {r['quantity']} | {r['value']} | {r['unit']} | `{r['command']}` |" for r in rows
        ]
        lines.append("")
    (here / "results.md").write_text("\n".join(lines))
    (here / "results.json").write_text(json.dumps(sections, indent=2, default=str))
    print((here / "results.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
