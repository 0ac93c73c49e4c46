"""The public API: everything in ``__all__`` exists, is documented, and nothing public is missed."""

from __future__ import annotations

import inspect

import vhwalkgen


def test_all_names_exist_and_are_documented():
    for name in vhwalkgen.__all__:
        member = getattr(vhwalkgen, name)
        if inspect.isclass(member) or inspect.isfunction(member):
            assert inspect.getdoc(member), f"{name} has no docstring"


def test_public_members_are_in_all():
    public = {
        name
        for name, member in vars(vhwalkgen).items()
        if not name.startswith("_") and (inspect.isclass(member) or inspect.isfunction(member))
    }
    assert public <= set(vhwalkgen.__all__), sorted(public - set(vhwalkgen.__all__))


def test_import_stays_light():
    """``import vhwalkgen`` loads neither SciPy's interpolation nor a QP solver nor matplotlib."""
    import subprocess
    import sys

    heavy = "('scipy.interpolate', 'matplotlib', 'casadi', 'proxsuite')"
    code = f"import sys, vhwalkgen; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
