"""One version: ``vhwalkgen.__version__``, the installed distribution's metadata, ``--version``."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

import vhwalkgen
from vhwalkgen.cli import cli

ROOT = Path(__file__).resolve().parents[1]


def test_version_is_the_installed_distributions():
    installed = importlib.metadata.version("vhwalkgen")
    assert vhwalkgen.__version__ == installed, (
        f"vhwalkgen.__version__ is {vhwalkgen.__version__} but the installed metadata says {installed}: "
        "reinstall (pip install -e .) after changing the version"
    )


def test_cli_prints_the_version():
    result = CliRunner().invoke(cli, ["--version"])
    assert result.exit_code == 0
    assert result.output.strip() == f"vhwalkgen, version {vhwalkgen.__version__}"


def test_installed_command_prints_the_version():
    script = Path(sys.executable).with_name("vhwalkgen")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "vhwalkgen.cli"]
    out = subprocess.run([*command, "--version"], capture_output=True, text=True, check=True).stdout
    assert out.strip() == f"vhwalkgen, version {importlib.metadata.version('vhwalkgen')}"


def test_pyproject_reads_the_version_from_the_package():
    """The version is written once: pyproject takes it from ``vhwalkgen.__version__``."""
    text = (ROOT / "pyproject.toml").read_text()
    assert 'dynamic = ["version"]' in text
    assert 'version = { attr = "vhwalkgen.__version__" }' in text
    assert "\nversion =" not in text.split("[tool.setuptools.dynamic]")[0]
