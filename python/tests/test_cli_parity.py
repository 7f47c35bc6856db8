"""The package gives the CLI's skeleton, node for node, whatever the mesh's form."""

import json

import numpy as np
import pytest

import rbfskel
from rbfskel import _rbfskel
from conftest import CAPSULE, run_cli


def assert_same_as_cli(skel, cli):
    assert np.array_equal(skel.nodes, np.array(cli["nodes"], dtype=np.float64))
    assert np.array_equal(skel.edges, np.array(cli["edges"], dtype=np.int64).reshape(-1, 2))
    assert np.array_equal(skel.radius, np.array(cli["radius"], dtype=np.float64))
    assert skel.is_maximum.tolist() == cli["is_maximum"]
    assert skel.vertex_map.tolist() == [-1 if c is None else c for c in cli["correspondence"]]


def test_the_flags_for_resampling_and_the_clean_up_match_the_cli(tmp_path):
    out = tmp_path / "flags.json"
    flags = ["--no-extend", "--no-straighten", "--max-edge", "0.05", "--no-thin-split", "--sheet-points", "1000"]
    run_cli("skeleton", CAPSULE, "-o", out, "--solver", "pou", "--quiet", *flags)
    skel = rbfskel.skeletonize(
        str(CAPSULE), solver="pou", no_extend=True, no_straighten=True, max_edge=0.05, no_thin_split=True, sheet_points=1000
    )
    assert_same_as_cli(skel, json.loads(out.read_text()))
    # They change the capsule's skeleton, so a keyword taken and ignored
    # would show.
    assert not np.array_equal(skel.nodes, rbfskel.skeletonize(str(CAPSULE), solver="pou").nodes)


def test_path_input_matches_cli(py_capsule, cli_capsule):
    assert_same_as_cli(py_capsule, cli_capsule[1])


def test_array_input_matches_cli(cli_capsule):
    mesh, _ = _rbfskel.Mesh.read(str(CAPSULE))
    vertices, faces = mesh.vertices(), mesh.faces()
    skel = rbfskel.skeletonize(vertices, faces, solver="pou")
    assert_same_as_cli(skel, cli_capsule[1])
    assert skel.vertex_map.shape == (len(vertices),)
    # Other dtypes are converted: float32 vertices would change the mesh, so
    # only the faces' dtype is varied here.
    again = rbfskel.skeletonize(vertices.tolist(), faces.astype(np.uint32), solver="pou")
    assert np.array_equal(again.nodes, skel.nodes)


def test_trimesh_input_matches_cli(cli_capsule):
    trimesh = pytest.importorskip("trimesh", reason="trimesh is not installed")
    mesh = trimesh.load(str(CAPSULE), process=False)
    skel = rbfskel.skeletonize(mesh, solver="pou")
    assert_same_as_cli(skel, cli_capsule[1])
    assert skel.vertex_map.shape == (len(mesh.vertices),)


def test_vertex_map_has_one_entry_per_vertex(py_capsule):
    n = py_capsule.report["n_vertices"]
    assert py_capsule.vertex_map.shape == (n,)
    assert py_capsule.vertex_map.dtype == np.int64
    assert py_capsule.vertex_map.min() >= -1
    assert py_capsule.vertex_map.max() < len(py_capsule.nodes)
    assert (py_capsule.vertex_map >= 0).sum() > n // 2


def test_arrays_have_the_promised_shapes(py_capsule):
    s = py_capsule
    assert s.nodes.dtype == np.float64 and s.nodes.shape == (len(s), 3)
    assert s.edges.dtype == np.int64 and s.edges.shape[1] == 2
    assert s.radius.shape == (len(s),)
    assert not s.nodes.flags.writeable


def test_report_holds_timings_solver_warnings_resolved_and_params(py_capsule, cli_capsule):
    r = py_capsule.report
    assert r["fit"]["solver"] == "pou"
    assert r["timings"]["total"] > 0
    assert isinstance(r["warnings"], list)
    assert r["resolved"]["rbf_radius"] > 0
    assert r["params"] == cli_capsule[1]["meta"]["params"]


def test_saved_json_has_the_cli_meta(py_capsule, cli_capsule, tmp_path):
    out = tmp_path / "s.json"
    py_capsule.save(out)
    ours, theirs = json.loads(out.read_text()), cli_capsule[1]
    assert ours.keys() == theirs.keys()
    assert ours["meta"].keys() == theirs["meta"].keys()
    assert ours["meta"]["params"] == theirs["meta"]["params"]
    assert ours["meta"]["stats"] == theirs["meta"]["stats"]
    assert ours["meta"]["report"].keys() == theirs["meta"]["report"].keys()
    for key in ("nodes", "edges", "radius", "is_maximum", "correspondence"):
        assert ours[key] == theirs[key], key


@pytest.mark.parametrize("ext", ["obj", "json", "ply", "swc"])
def test_save_writes_every_format(py_capsule, tmp_path, ext):
    out = tmp_path / f"s.{ext}"
    py_capsule.save(out)
    back = rbfskel.Skeleton.load(out)
    assert len(back) == len(py_capsule) and len(back.edges) == len(py_capsule.edges)


def test_evaluate_matches_cli_eval(cli_capsule):
    path, _ = cli_capsule
    cli = json.loads(run_cli("eval", CAPSULE, path, "--json", "--truth", CAPSULE.with_suffix(".truth.json")).stdout)
    ours = rbfskel.evaluate(str(CAPSULE), rbfskel.Skeleton.load(path), truth=CAPSULE.with_suffix(".truth.json"))
    assert ours == cli


def test_threads_do_not_change_the_result(py_capsule):
    one = rbfskel.skeletonize(str(CAPSULE), solver="pou", threads=1)
    two = rbfskel.skeletonize(str(CAPSULE), solver="pou", threads=2)
    assert one.report["resolved"]["threads"] == 1
    assert two.report["resolved"]["threads"] == 2
    for s in (one, two):
        assert np.array_equal(s.nodes, py_capsule.nodes)
        assert np.array_equal(s.edges, py_capsule.edges)
        assert np.array_equal(s.vertex_map, py_capsule.vertex_map)
