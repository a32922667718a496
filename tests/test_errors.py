"""The one error hierarchy (sim/errors.py): each family's exit status, the raise sites'
classes in it, the same class and line through the command line and the API, and any
error of the hierarchy reaching main as one line with its status."""
from __future__ import annotations

import ast
import contextlib
import io
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import auvswarm as aw
from auvswarm.codegen import build
from auvswarm.sim import errors
from auvswarm.sim.cli import main as cli
from auvswarm.sim.cli import run as run_command
from auvswarm.sim.output import animation

FAMILIES = {errors.InvalidScenario: 2, errors.RunError: 2, errors.UsageError: 2,
            errors.EnvironmentRefusal: 2}
#: Each class of sim/errors.py below a family root, with its family.
MEMBERS = {errors.FieldError: errors.InvalidScenario, errors.ScenarioError: errors.InvalidScenario,
           errors.TopologyError: errors.InvalidScenario, errors.TooLarge: errors.InvalidScenario,
           errors.SweepError: errors.UsageError, errors.AnimateError: errors.UsageError}
#: The classes of the hierarchy defined in sim/errors.py.
CLASSES = [v for v in vars(errors).values()
           if isinstance(v, type) and issubclass(v, errors.AuvswarmError)]


@pytest.mark.parametrize("family", FAMILIES, ids=lambda f: f.__name__)
def test_every_family_has_its_exit_status(family):
    assert issubclass(family, errors.AuvswarmError)
    assert family.exit_status == FAMILIES[family]
    assert family("x").exit_status == FAMILIES[family]


def test_every_class_is_in_exactly_one_family():
    for cls in CLASSES:
        if cls is errors.AuvswarmError:
            continue
        families = [f for f in FAMILIES if issubclass(cls, f)]
        assert len(families) == 1, (cls, families)
        assert cls in FAMILIES or MEMBERS[cls] is families[0], cls
    assert set(CLASSES) == {errors.AuvswarmError, *FAMILIES, *MEMBERS}


def test_classes_keep_their_builtin_bases():
    """Code that catches ValueError or RuntimeError catches what it caught before."""
    for cls in (errors.FieldError, errors.SweepError, errors.AnimateError):
        assert issubclass(cls, ValueError), cls
    assert issubclass(errors.RunError, RuntimeError)


def test_errors_imports_only_the_standard_library_and_the_limits():
    """At the top, the standard library and sim/limits.py; codegen's classes only when an
    error is translated (codegen loads CasADi)."""
    tree = ast.parse(Path(errors.__file__).read_text())
    top = {a.name for n in tree.body if isinstance(n, ast.Import) for a in n.names}
    top |= {n.module for n in tree.body if isinstance(n, ast.ImportFrom)}
    ours = {name for name in top if name.startswith("auvswarm")}
    assert ours == {"auvswarm.sim.limits"}
    assert {name.split(".")[0] for name in top - ours} <= set(sys.stdlib_module_names) | {
        "__future__"}
    inner = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} - top
    assert inner == {"auvswarm.codegen.build"}


def test_environment_classes():
    assert errors.environment_classes() == (OSError, build.CompilerMissing)
    assert issubclass(build.DamagedLibrary, OSError)   # mapped as an OSError
    assert errors.translate(build.BuildError("cc failed")) is None   # a bug: exit 3


@pytest.mark.parametrize("exc, line", [
    (OSError(28, "No space left on device", "/r/timeseries.nc"),
     "/r/timeseries.nc: No space left on device"),
    (OSError(18, "Invalid cross-device link", "/a", None, "/b"), "/a -> /b: Invalid cross-device link"),
    (OSError("plain"), "plain"),
    (build.CompilerMissing("no C compiler found (set $CC or install cc)"),
     "no C compiler found (set $CC or install cc)"),
    (build.DamagedLibrary("/c/lib.so: sha256 differs; not loaded (rebuild it)"),
     "/c/lib.so: sha256 differs; not loaded (rebuild it)"),
])
def test_refusing_environment_is_translated(exc, line):
    got = errors.translate(exc)
    assert type(got) is errors.EnvironmentRefusal and str(got) == line


@pytest.mark.parametrize("exc", [build.BuildError("cc failed"), ValueError("x"), KeyError("k")])
def test_other_errors_stay_unexpected(exc):
    assert errors.translate(exc) is None


def _main(argv, monkeypatch):
    """(status, stderr, the classes main was handed) of ``auvswarm argv``."""
    seen = []
    translate = errors.translate

    def recording(exc):
        seen.append(type(exc))
        return translate(exc)

    monkeypatch.setattr(errors, "translate", recording)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return code, err.getvalue(), seen


BAD_SCENARIOS = {
    "value": "base: paper\ntime: {t_final: -1.0}\n",
    "topology": ("base: paper\ntopology: {graphs: {G1: {leader: [1], edges: [[2, 3]]}},\n"
                 "  schedule: [{graph: G1, duration: 1.0}]}\n"),
    "too deep": "base: paper\nx: " + "[" * 100 + "]" * 100 + "\n",
}


@pytest.mark.parametrize("text", BAD_SCENARIOS.values(), ids=BAD_SCENARIOS)
def test_bad_scenario_same_class_and_line_in_cli_and_api(text, tmp_path, monkeypatch):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(aw.ScenarioError) as api_err:
        aw.load(path)
    code, err, seen = _main(["run", str(path), "--no-figures", "--no-progress"], monkeypatch)
    assert (code, seen) == (2, [errors.ScenarioError])
    assert err == f"auvswarm: error: {api_err.value}\n"


def test_bad_method_same_class_and_line_in_cli_and_api(tmp_path, monkeypatch):
    with pytest.raises(aw.RunError) as api_err:
        aw.simulate("paper", method="M9")
    code, err, seen = _main(["run", "paper", "--method", "M9", "--no-figures",
                             "--out", str(tmp_path / "r")], monkeypatch)
    assert (code, seen) == (2, [errors.RunError])
    assert err == f"auvswarm: error: {api_err.value}\n"
    assert not (tmp_path / "r").exists()


def test_run_directory_that_cannot_be_read_is_a_run_error(tmp_path, monkeypatch):
    """One family for one fault: animate, view and open_run refuse a directory that is
    no run with a RunError (animate's AnimateError is for its output name)."""
    with pytest.raises(errors.RunError) as direct:
        animation.animate(tmp_path / "none")
    code, err, seen = _main(["animate", str(tmp_path / "none")], monkeypatch)
    assert (code, seen) == (2, [errors.RunError])
    assert err == f"auvswarm: error: {direct.value}\n"
    code, err, seen = _main(["view", str(tmp_path / "none")], monkeypatch)
    assert (code, seen) == (2, [errors.RunError])
    with pytest.raises(errors.RunError):
        aw.open_run(tmp_path / "none")


def test_animation_output_name_is_an_animate_error(tmp_path, monkeypatch):
    with pytest.raises(errors.AnimateError, match=r"\.gif \(or \.mp4"):
        animation.output_path(tmp_path, tmp_path / "a.png")


@pytest.mark.parametrize("argv, where", [(["lyapunov"], "lyapunov: name a term"),
                                         (["lyapunov", "no\nterm"], "unknown Lyapunov term")])
def test_lyapunov_bad_term_is_a_usage_error_main_prints(argv, where, monkeypatch):
    """main prints the line (escaped, as every line): the command raises, prints nothing."""
    code, err, seen = _main(argv, monkeypatch)
    assert (code, seen) == (2, [errors.UsageError])
    assert err.startswith(f"auvswarm: error: {where}") and err.count("\n") == 1


def test_command_line_usage_error(monkeypatch):
    code, err, seen = _main(["run"], monkeypatch)
    assert (code, seen) == (2, [errors.UsageError])
    assert err.startswith("auvswarm: error: ") and err.count("\n") == 1


def test_missing_compiler_is_a_refusing_environment(tmp_path, monkeypatch):
    monkeypatch.setattr(build, "find_compiler", lambda: None)
    code, err, seen = _main(["codegen", "paper", "--build", "--out", str(tmp_path / "g")],
                            monkeypatch)
    assert (code, seen) == (2, [build.CompilerMissing])
    assert err == "auvswarm: error: no C compiler found (set $CC or install cc)\n"


def test_missing_dask_is_a_refusing_environment(monkeypatch):
    from auvswarm.sim.studies.sweep import pool

    monkeypatch.setitem(sys.modules, "dask.distributed", None)   # import fails
    with pytest.raises(errors.EnvironmentRefusal, match="--scheduler needs dask.distributed"):
        next(pool.run_dask([], "tcp://127.0.0.1:8786"))


def _instance(cls: type[errors.AuvswarmError], text: str) -> errors.AuvswarmError:
    return cls(text, text) if issubclass(cls, errors.FieldError) else cls(text)


@st.composite
def hierarchy_errors(draw: st.DrawFn) -> errors.AuvswarmError:
    """An instance of a class of the hierarchy, or of a subclass of one with its own
    status, with any text."""
    cls = draw(st.sampled_from(CLASSES))
    if draw(st.booleans()):
        cls = type("Own", (cls,), {"exit_status": draw(st.integers(1, 125))})
    return _instance(cls, draw(st.text(max_size=300)))


@settings(max_examples=200, deadline=None)
@given(hierarchy_errors())
def test_any_hierarchy_error_reaching_main_is_one_line_and_its_status(exc):
    with pytest.MonkeyPatch.context() as mp:
        def fail(args):
            raise exc

        mp.setattr(run_command, "_cmd_scenarios", fail)
        code, err, seen = _main(["scenarios"], mp)
    assert code == exc.exit_status and seen == [type(exc)]
    assert err == cli.one_line(f"auvswarm: error: {exc}") + "\n"
    assert err.count("\n") == 1 and "Traceback" not in err


def test_api_exposes_the_hierarchy():
    for name in ("AuvswarmError", "InvalidScenario", "ScenarioError", "RunError", "UsageError",
                 "SweepError", "EnvironmentRefusal"):
        assert name in aw.__all__ and getattr(aw, name) is getattr(errors, name)
