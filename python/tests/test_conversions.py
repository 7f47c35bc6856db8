"""networkx, navis and trimesh conversions round-trip the graph."""

import numpy as np
import pytest

import rbfskel
from conftest import CAPSULE


def edge_set(edges):
    return {tuple(sorted(map(int, e))) for e in edges}


def test_networkx_round_trip(py_capsule):
    nx = pytest.importorskip("networkx", reason="networkx is not installed")
    g = py_capsule.to_networkx()
    assert isinstance(g, nx.Graph)
    assert sorted(g.nodes) == list(range(len(py_capsule)))
    assert edge_set(g.edges) == edge_set(py_capsule.edges)
    pos = np.array([g.nodes[i]["pos"] for i in range(len(py_capsule))])
    assert np.array_equal(pos, py_capsule.nodes)
    radius = np.array([g.nodes[i]["radius"] for i in range(len(py_capsule))])
    assert np.array_equal(radius, py_capsule.radius)


def test_navis_round_trip(py_capsule):
    navis = pytest.importorskip("navis", reason="navis is not installed")
    n = py_capsule.to_navis()
    assert isinstance(n, navis.TreeNeuron)
    table = n.nodes.sort_values("node_id")
    assert table.node_id.tolist() == list(range(len(py_capsule)))
    assert np.array_equal(table[["x", "y", "z"]].to_numpy(dtype=np.float64), py_capsule.nodes)
    assert np.array_equal(table.radius.to_numpy(dtype=np.float64), py_capsule.radius)
    child = table[table.parent_id >= 0]
    assert edge_set(zip(child.node_id, child.parent_id)) == edge_set(py_capsule.edges)


def test_navis_refuses_loops_naming_them(tmp_path):
    pytest.importorskip("navis", reason="navis is not installed")
    # A square 0-1-2-3 with a tail 3-4.
    obj = tmp_path / "loop.obj"
    obj.write_text(
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 2 0\nl 1 2\nl 2 3\nl 3 4\nl 4 1\nl 4 5\n"
    )
    skel = rbfskel.Skeleton.load(obj)
    assert skel.loops() == [[0, 1, 2, 3]]
    with pytest.raises(ValueError, match=r"1 loop\(s\).*cycles through nodes 0 - 1 - 2 - 3;"):
        skel.to_navis()


def test_trimesh_path(py_capsule):
    trimesh = pytest.importorskip("trimesh", reason="trimesh is not installed")
    path = py_capsule.to_trimesh()
    assert isinstance(path, trimesh.path.Path3D)
    # trimesh joins the segments into polylines; the points and the length stay.
    assert {tuple(p) for p in path.vertices} == {tuple(p) for p in py_capsule.nodes}
    assert np.isclose(path.length, sum(np.linalg.norm(py_capsule.nodes[a] - py_capsule.nodes[b]) for a, b in py_capsule.edges))


def test_unwelded_arrays_give_the_welded_skeleton():
    # An exporter's soup: each triangle on its own corners. The arrays are
    # welded as a file is, so the capsule stays one closed body with one
    # skeleton, and the vertex map covers every array vertex.
    trimesh = pytest.importorskip("trimesh", reason="trimesh is not installed")
    welded = trimesh.load(CAPSULE, process=False)
    soup = welded.vertices[welded.faces.reshape(-1)]
    faces = np.arange(len(soup)).reshape(-1, 3)
    with pytest.warns(RuntimeWarning, match="welded"):
        skel = rbfskel.skeletonize(soup, faces, solver="pou")
    want = rbfskel.skeletonize(welded.vertices, welded.faces, solver="pou")
    # The welded soup numbers its vertices in another order, which moves
    # the nodes by round-off of the fit, not the skeleton's shape.
    assert len(skel.nodes) == len(want.nodes) and len(skel.edges) == len(want.edges)
    gap = max(np.linalg.norm(skel.nodes[:, None] - want.nodes[None], axis=2).min(axis=a).max() for a in (0, 1))
    assert gap < 0.01 * np.linalg.norm(np.ptp(welded.vertices, axis=0))
    assert skel.vertex_map.shape == (len(soup),)
    # Each corner maps where its welded vertex does: corners of one vertex agree.
    corner_of = welded.faces.reshape(-1)
    for v in range(len(welded.vertices)):
        assert len(set(skel.vertex_map[corner_of == v])) == 1
