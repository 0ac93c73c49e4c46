"""The whole benchmark from a checkout: ``vhwalkgen bench``'s suite plus the developers' sections.

Adds section 7 (instructions per tick under valgrind's callgrind, ``instructions.py``: a cost
the host's noise cannot touch) and, with ``--against REV``, section 8 (this tree's walks timed
side by side with git revision REV's, ``compare.py``), then writes one report.

    python benchmarks/bench.py --out benchmarks/results [--quick] [--against REV] [--no-instructions]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from compare import compare_trees, export_revision  # noqa: E402
from instructions import instructions_per_tick, valgrind_available  # noqa: E402

from vhwalkgen.benchmark.report import targets, write_report  # noqa: E402
from vhwalkgen.benchmark.suite import BenchSettings, run_benchmarks  # noqa: E402


def instruction_rows(say) -> list[dict[str, Any]]:  # type: ignore[no-untyped-def]
    """Section 7: instructions per tick of the default and the paper-faithful walk."""
    rows = []
    for name, mode in (("paper-sim1", "inside"), ("paper-sim2", "paper")):
        say(f"instructions: {name} ({mode}) under callgrind")
        label = "default" if mode == "inside" else "paper-faithful"
        measured: dict[str, Any] = {"scenario": name, "mode": label}
        try:
            measured["instructions_per_tick"] = instructions_per_tick(name, mode)
        except (RuntimeError, OSError) as error:
            measured.update(instructions_per_tick=float("nan"), error=str(error))
        rows.append(measured)
    return rows


def compare_rows(revision: str, duration: float, rounds: int, say) -> list[dict[str, Any]]:  # type: ignore[no-untyped-def]
    """Section 8: this tree against ``revision``, walk by walk."""
    import vhwalkgen

    here = Path(vhwalkgen.__file__).resolve().parents[1]  # this tree's src
    with tempfile.TemporaryDirectory() as folder:
        before = export_revision(revision, here.parent, Path(folder))
        rows = compare_trees(before, here, duration=duration, rounds=rounds, progress=say)
    for row in rows:
        row["against"] = revision
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--against", metavar="REV", default=None)
    parser.add_argument("--compare-rounds", type=int, default=3)
    parser.add_argument("--no-instructions", action="store_true")
    args = parser.parse_args()
    start = time.perf_counter()

    def say(line: str) -> None:
        print(f"[{time.perf_counter() - start:6.1f} s] {line}", file=sys.stderr, flush=True)

    settings = BenchSettings.quick() if args.quick else BenchSettings()
    result = run_benchmarks(settings, say)
    if not (args.no_instructions or args.quick) and valgrind_available():
        result.sections["instructions"] = instruction_rows(say)
    if args.against:
        result.sections["compare"] = compare_rows(args.against, settings.duration, args.compare_rounds, say)
    paths = write_report(result, args.out, "python benchmarks/bench.py " + " ".join(sys.argv[1:]))
    for target, measured, _how, met in targets(result):
        print(f"{'met ' if met else 'open'}  {target}: {measured}")
    print(f"wrote {', '.join(str(p) for p in paths)} in {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
