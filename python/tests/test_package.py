"""Defaults, stubs, progress, the GIL, the picture and the README example."""

import ast
import os
import pathlib
import re
import sys
import threading
import time

import numpy as np

import rbfskel
from conftest import CAPSULE, ROOT

PACKAGE = pathlib.Path(rbfskel.__file__).parent


def test_defaults_are_the_libraries_and_the_stubs_agree():
    assert rbfskel.DEFAULTS["lambda_surf"] > 0 and rbfskel.DEFAULTS["solver"] == "auto"
    stub = ast.parse((PACKAGE / "__init__.pyi").read_text())
    fn = next(n for n in stub.body if isinstance(n, ast.FunctionDef) and n.name == "skeletonize")
    stubbed = {a.arg: ast.literal_eval(d) for a, d in zip(fn.args.kwonlyargs, fn.args.kw_defaults)}
    stubbed.pop("threads"), stubbed.pop("progress")
    assert stubbed == rbfskel.DEFAULTS
    assert (PACKAGE / "py.typed").exists()


def test_progress_reaches_a_receiver():
    class Recorder:
        def __init__(self):
            self.stages, self.done = [], {}

        def start(self, stage, total):
            self.stages.append((stage, total))
            self.done[stage] = 0

        def advance(self, n):
            self.done[self.stages[-1][0]] += n

        def finish(self):
            pass

    r = Recorder()
    rbfskel.skeletonize(str(CAPSULE), solver="pou", progress=r)
    names = [s for s, _ in r.stages]
    assert names == ["fitting the field", "shrinking (ascents)", "building the skeleton"]
    shrinking_total = dict(r.stages)["shrinking (ascents)"]
    # Every vertex that climbs is counted; vertices on no triangle are not.
    assert 0.9 * shrinking_total <= r.done["shrinking (ascents)"] <= shrinking_total


def test_progress_true_draws_a_bar(capsys):
    rbfskel.skeletonize(str(CAPSULE), solver="pou", progress=True)
    assert "shrinking" in capsys.readouterr().err


def test_progress_without_tqdm_is_a_plain_line(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)  # import fails
    rbfskel.skeletonize(str(CAPSULE), solver="pou", progress=True)
    err = capsys.readouterr().err
    assert "shrinking" in err and "building the skeleton" in err
    assert "it/s" not in err  # not tqdm's


def test_the_gil_is_released_while_it_runs():
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=ticker)
    t.start()
    try:
        t0 = time.perf_counter()
        rbfskel.skeletonize(str(CAPSULE), solver="pou", threads=1)
        t1 = time.perf_counter()
    finally:
        stop.set()
        t.join()
    during = [x for x in ticks if t0 + 0.02 < x < t1 - 0.02]
    # Holding the GIL, the ticker would get a tick in every 5 ms switch
    # interval at most, and none while native code runs.
    assert (t1 - t0) < 0.1 or len(during) > 0.3 * (t1 - t0) / 0.005


def test_repr_png_is_a_picture(py_capsule):
    png = py_capsule._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert "nodes" in repr(py_capsule)


def test_a_loaded_skeleton_has_no_picture(py_capsule, tmp_path):
    py_capsule.save(tmp_path / "s.obj")
    assert rbfskel.Skeleton.load(tmp_path / "s.obj")._repr_png_() is None


def test_readme_example_runs_as_written(tmp_path, monkeypatch):
    text = (ROOT / "python" / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "python/README.md has no python example"
    (tmp_path / "data").symlink_to(ROOT / "data")
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        exec(compile(code, "python/README.md", "exec"), {})
    assert (tmp_path / "capsule-skeleton.json").exists()


def test_root_readme_example_runs_as_written(tmp_path, monkeypatch):
    text = (ROOT / "README.md").read_text()
    section = text.split("## From Python", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    (tmp_path / "data").symlink_to(ROOT / "data")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {"np": np, "os": os})
