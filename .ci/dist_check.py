"""Build the wheel and the sdist, check what they hold, install the wheel alone and walk with it.

Run by ``make dist-check`` (and so by CI). Steps:

1. ``python -m build``: the sdist, then the wheel built from the unpacked sdist (so a file missing
   from the sdist breaks the wheel's build too), into ``dist/``.
2. The sdist holds every tracked file under ``src/``, ``tests/``, ``docs/``, ``examples/`` and
   ``benchmarks/`` and the top-level project files; the wheel holds every module, the shipped
   scenarios and data, the license, and no tests; both carry the version of
   ``vhwalkgen/__init__.py``.
3. A fresh venv gets the wheel WITHOUT extras (what ``pip install vhwalkgen`` gives), then, from a
   folder outside the checkout: ``vhwalkgen --version``, and ``vhwalkgen simulate paper-sim1
   --duration 2`` with its figures, whose files must be there and not empty.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOP_LEVEL = (
    "pyproject.toml",
    "README.md",
    "LICENSE",
    "CHANGELOG.md",
    "mkdocs.yml",
    "Makefile",
    "MANIFEST.in",
)
SDIST_TREES = ("src", "tests", "docs", "examples", "benchmarks")
WHEEL_DATA = (
    "vhwalkgen/py.typed",
    "vhwalkgen/data/example_problem.json",
    "vhwalkgen/scenarios/paper-sim1.toml",
    "vhwalkgen/scenarios/paper-sim2.toml",
    "vhwalkgen/scenarios/bumps.npy",
)
RUN_FILES = ("trajectory.csv", "summary.json", "fig2_feet.png", "fig3_tracking.png", "top_view.png")


def fail(message: str) -> None:
    """Stop with one line on standard error."""
    print(f"dist-check: FAILED: {message}", file=sys.stderr)
    raise SystemExit(1)


def run(*args: str | Path, cwd: Path | None = None) -> str:
    """Run a command, echo it, return its standard output; stop if it fails."""
    print("+", " ".join(str(a) for a in args), flush=True)
    start = time.monotonic()
    done = subprocess.run([str(a) for a in args], cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.stderr.write(done.stdout + done.stderr)
        fail(f"{args[0]} exited {done.returncode}")
    print(f"  ({time.monotonic() - start:.1f} s)", flush=True)
    return done.stdout


def source_version() -> str:
    """``__version__`` as written in ``src/vhwalkgen/__init__.py`` (the one source)."""
    tree = ast.parse((ROOT / "src/vhwalkgen/__init__.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__version__" for t in node.targets
        ):
            return str(ast.literal_eval(node.value))
    fail("no __version__ in src/vhwalkgen/__init__.py")
    raise AssertionError


def expected_sdist_files() -> set[str]:
    """Every file the sdist must hold, relative to its top folder (tracked files when in git)."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "--", *SDIST_TREES], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout
        tracked = {line for line in out.splitlines() if line}
    except (OSError, subprocess.CalledProcessError):
        tracked = {
            str(p.relative_to(ROOT))
            for tree in SDIST_TREES
            for p in (ROOT / tree).rglob("*")
            if p.is_file() and "__pycache__" not in p.parts and ".egg-info" not in str(p)
        }
    return tracked | set(TOP_LEVEL)


def check_sdist(sdist: Path, version: str) -> None:
    """The sdist holds the tracked sources, tests, docs and examples, and the project files."""
    with tarfile.open(sdist) as tar:
        names = tar.getnames()
    top = f"vhwalkgen-{version}/"
    held = {n[len(top) :] for n in names if n.startswith(top)}
    missing = sorted(expected_sdist_files() - held)
    if missing:
        fail(f"{sdist.name} lacks {len(missing)} file(s): {', '.join(missing[:10])}")
    junk = sorted(n for n in held if "__pycache__" in n or n.endswith(".pyc"))
    if junk:
        fail(f"{sdist.name} holds caches: {', '.join(junk[:5])}")
    print(f"dist-check: {sdist.name}: {len(held)} entries, every expected file there")


def check_wheel(wheel: Path, version: str) -> None:
    """The wheel holds every module, the shipped scenarios and data, the license, and no tests."""
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        metadata = zf.read(f"vhwalkgen-{version}.dist-info/METADATA").decode()
    modules = {
        str(p.relative_to(ROOT / "src"))
        for p in (ROOT / "src/vhwalkgen").rglob("*.py")
        if "__pycache__" not in p.parts
    }
    scenarios = {
        str(p.relative_to(ROOT / "src"))
        for p in (ROOT / "src/vhwalkgen/scenarios").iterdir()
        if p.suffix in (".toml", ".npy")
    }
    missing = sorted((modules | scenarios | set(WHEEL_DATA)) - names)
    if missing:
        fail(f"{wheel.name} lacks {', '.join(missing[:10])}")
    if f"vhwalkgen-{version}.dist-info/licenses/LICENSE" not in names:
        fail(f"{wheel.name} lacks the license file")
    if any(n.startswith("tests/") for n in names):
        fail(f"{wheel.name} ships the tests")
    if f"\nVersion: {version}\n" not in metadata:
        fail(f"{wheel.name}: metadata version is not {version}")
    for extra in ("fast", "plot"):
        if f"Provides-Extra: {extra}\n" not in metadata:
            fail(f"{wheel.name}: the kept extra {extra!r} is not declared")
    print(f"dist-check: {wheel.name}: {len(names)} entries, modules, scenarios and data there")


def smoke(wheel: Path, python: str, work: Path, version: str) -> None:
    """Install the wheel without extras into a fresh venv and walk two seconds with figures."""
    venv = work / "venv"
    run(python, "-m", "venv", venv)
    bin_ = venv / "bin"
    run(bin_ / "python", "-m", "pip", "install", "--quiet", wheel)
    outside = work / "cwd"
    outside.mkdir()
    where = run(bin_ / "python", "-c", "import vhwalkgen; print(vhwalkgen.__file__)", cwd=outside).strip()
    if not Path(where).is_relative_to(venv):
        fail(f"vhwalkgen imported from {where}, not from the fresh venv")
    printed = run(bin_ / "vhwalkgen", "--version", cwd=outside).strip()
    if printed != f"vhwalkgen, version {version}":
        fail(f"vhwalkgen --version printed {printed!r}")
    out = work / "run"
    run(bin_ / "vhwalkgen", "simulate", "paper-sim1", "--duration", "2", "--quiet", "--out", out, cwd=outside)
    for name in RUN_FILES:
        if not (out / name).is_file() or (out / name).stat().st_size == 0:
            fail(f"simulate wrote no {name} (folder holds: {sorted(p.name for p in out.iterdir())})")
    summary = json.loads((out / "summary.json").read_text())
    if summary.get("ticks") != 400:
        fail(f"summary.json: {summary.get('ticks')} ticks, expected 400 (2 s at 5 ms)")
    print(f"dist-check: fresh venv, no extras: --version {version}, simulate wrote {', '.join(RUN_FILES)}")


def main() -> None:
    """Build, check both archives, smoke-test the wheel."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--python", default="python3", help="interpreter for the fresh venv")
    parser.add_argument("--outdir", type=Path, default=ROOT / "dist")
    args = parser.parse_args()
    start = time.monotonic()
    version = source_version()
    shutil.rmtree(args.outdir, ignore_errors=True)
    run(sys.executable, "-m", "build", "--outdir", args.outdir, ROOT)
    sdists = list(args.outdir.glob("*.tar.gz"))
    wheels = list(args.outdir.glob("*.whl"))
    if len(sdists) != 1 or len(wheels) != 1:
        fail(f"expected one sdist and one wheel in {args.outdir}, found {sorted(os.listdir(args.outdir))}")
    if sdists[0].name != f"vhwalkgen-{version}.tar.gz" or not wheels[0].name.startswith(
        f"vhwalkgen-{version}-"
    ):
        fail(f"archives not of version {version}: {sdists[0].name}, {wheels[0].name}")
    check_sdist(sdists[0], version)
    check_wheel(wheels[0], version)
    with tempfile.TemporaryDirectory(prefix="vhwalkgen-dist-check-") as tmp:
        smoke(wheels[0].resolve(), args.python, Path(tmp), version)
    print(f"dist-check: passed in {time.monotonic() - start:.0f} s")


if __name__ == "__main__":
    main()
