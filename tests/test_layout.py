"""The package layout: old flat module paths still import, as the moved modules."""

from __future__ import annotations

import importlib
import subprocess
import sys
import warnings

import pytest

import apfplan


@pytest.mark.parametrize(("old", "new"), sorted(apfplan.MOVED_MODULES.items()))
def test_an_old_path_imports_the_moved_module(old: str, new: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        module = importlib.import_module(f"apfplan.{old}")
    assert module is importlib.import_module(f"apfplan.{new}")
    assert getattr(apfplan, old) is module


def test_an_old_path_warns_once_where_it_is_imported() -> None:
    code = (
        "import warnings\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        "    from apfplan.planners import plan\n"
        "    import apfplan.planning.planners as p\n"
        "assert plan is p.plan\n"
        "msgs = [str(x.message) for x in w if x.category is DeprecationWarning]\n"
        "assert msgs == ['apfplan.planners has moved to apfplan.planning.planners'], msgs\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_an_unknown_module_is_still_an_import_error() -> None:
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("apfplan.no_such_module")
