"""Curve skeletons of triangle meshes from an RBF field.

rbfskel fits an implicit radial basis function field to a mesh, lets every
vertex climb it to an interior maximum, clusters the maxima and links them
with snakes. This package binds the Rust library directly (not the CLI)::

    import rbfskel
    skel = rbfskel.skeletonize("data/shapes/capsule.off", solver="pou")
    skel.nodes, skel.edges, skel.radius      # numpy arrays
    skel.save("capsule.json")                # .obj .json .ply .swc

Parameters are the CLI's flags with underscores (``lambda_surf=...`` for
``--lambda-surf``), with the same defaults (:data:`DEFAULTS`) and checks.
"""

from __future__ import annotations

import json
import os
import warnings

import numpy as np

from . import _rbfskel
from ._progress import make_progress

__all__ = ["skeletonize", "evaluate", "Skeleton", "DEFAULTS", "SOLVERS", "__version__"]

__version__: str = _rbfskel.__version__

#: The solvers ``skeletonize`` accepts (``"sparse"`` is an alias of ``"pou"``).
SOLVERS: tuple[str, ...] = tuple(_rbfskel.SOLVERS)

#: Every keyword of :func:`skeletonize` and its default, ``None`` where the
#: mesh decides (as the CLI's defaults; read from the Rust ``Params::default``).
DEFAULTS: dict = dict(_rbfskel.defaults())


def skeletonize(mesh, faces=None, *, solver="auto", threads=None, progress=False, **params) -> "Skeleton":
    """Extract the curve skeleton of a triangle mesh.

    ``mesh`` is a ``trimesh.Trimesh``, a ``(V, 3)`` vertex array with
    ``faces`` an ``(F, 3)`` integer array, or the path of a mesh file in any
    format the CLI reads (.obj .ply .off .stl; duplicate vertices welded).

    ``solver`` is one of :data:`SOLVERS`. ``threads=N`` runs on a pool of N
    threads of its own (default: rayon's shared pool, every core); the
    skeleton does not depend on it. ``progress=True`` shows a bar on stderr
    (tqdm's when installed); an object with ``start(stage, total)``,
    ``advance(n)`` and ``finish()`` methods receives the progress instead.

    Every other keyword is a CLI flag with underscores: rbf_radius,
    lambda_surf, lambda_ex, offset, step, refinements, max_steps, max_turn,
    cluster_range, snake_alpha, snake_beta, snake_gamma, max_memory (bytes),
    no_prune, no_centre, no_centre_clusters, no_centre_flat, spur_factor,
    pou_spacing, csrbf_support, max_edge, sheet_points, no_thin_split,
    no_straighten, no_extend; see :data:`DEFAULTS`. Lengths are in cube units (the mesh
    scaled so its longest side is 2).

    Raises ``ValueError`` for bad input (arrays of the wrong shape or type,
    non-finite coordinates, face indices out of range, parameters out of
    range, an unreadable file), ``TypeError`` for an unknown keyword, and
    ``RuntimeError`` when the run fails. The GIL is released while it runs.
    """
    native_mesh, label = _as_mesh(mesh, faces)
    if threads is not None:
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
            raise ValueError(f"threads must be a positive integer, got {threads!r}")
        threads = int(threads)
    if not isinstance(solver, str):
        raise TypeError(f"solver must be a string, got {type(solver).__name__}")
    native, run_warnings = _rbfskel.skeletonize(
        native_mesh,
        solver=solver,
        threads=threads,
        progress=make_progress(progress),
        input=label,
        params=params,
    )
    for w in run_warnings:
        warnings.warn(f"{label}: {w}", RuntimeWarning, stacklevel=2)
    return Skeleton(native)


def evaluate(mesh, skeleton, truth=None, *, samples=20_000, seed=1) -> dict:
    """Measure a skeleton against its mesh, as ``rbfskel eval --json`` does.

    ``mesh`` is anything :func:`skeletonize` takes, or a ``(vertices,
    faces)`` pair; ``skeleton`` a :class:`Skeleton` or a skeleton file;
    ``truth`` the ground truth (a JSON file from ``cargo xtask shapes``, or
    its content as a dict), optional. ``samples`` and ``seed`` are the CLI's
    ``--samples`` and ``--seed``. Returns the report as a dict: the mesh
    summary, the Appendix B error, the inside fraction, the topology and,
    with ``truth``, the comparison with it.
    """
    if isinstance(mesh, tuple) and len(mesh) == 2:
        mesh = _as_mesh(*mesh)[0]
    else:
        mesh = _as_mesh(mesh, None)[0]
    if not isinstance(skeleton, Skeleton):
        skeleton = Skeleton.load(skeleton)
    if truth is not None and not isinstance(truth, dict):
        with open(truth, encoding="utf-8") as f:
            truth = json.load(f)
    truth_text = None if truth is None else json.dumps(truth)
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ValueError(f"samples must be a positive integer, got {samples!r}")
    report = _rbfskel.evaluate(mesh, skeleton._native, truth_text, int(samples), int(seed))
    return json.loads(report)


class Skeleton:
    """A curve skeleton: a graph of nodes in the mesh's coordinates.

    Attributes (read-only numpy arrays):

    - ``nodes``: ``(N, 3)`` float64 positions;
    - ``edges``: ``(E, 2)`` int64 node pairs, ``a < b``;
    - ``radius``: ``(N,)`` float64, each node's distance to the surface;
    - ``is_maximum``: ``(N,)`` bool, whether a node is a cluster of maxima;
    - ``vertex_map``: ``(V,)`` int64, the node each mesh vertex shrank to,
      -1 for none (one entry per vertex of the mesh the pipeline ran on);
    - ``report``: the run's report as a dict (stage timings, solver,
      warnings, resolved values) with the parameters under ``"params"``.
    """

    def __init__(self, native: "_rbfskel.Skeleton"):
        self._native = native
        self.nodes = _readonly(native.nodes())
        self.edges = _readonly(native.edges())
        self.radius = _readonly(native.radius())
        self.is_maximum = _readonly(native.is_maximum())
        self.vertex_map = _readonly(native.vertex_map())
        self._meta = json.loads(native.meta_json())

    @classmethod
    def load(cls, path) -> "Skeleton":
        """Read a skeleton file (.obj .json .ply .swc); it has no mesh."""
        return cls(_rbfskel.Skeleton.load(os.fspath(path)))

    @property
    def meta(self) -> dict:
        """What ``save`` writes as ``meta`` in .json: input, params, report, stats."""
        return self._meta

    @property
    def report(self) -> dict:
        """The pipeline's report with the parameters under ``"params"``."""
        meta = self._meta if isinstance(self._meta, dict) else {}
        report = dict(meta.get("report") or {})
        report["params"] = meta.get("params")
        return report

    def __len__(self) -> int:
        return len(self.nodes)

    def __repr__(self) -> str:
        return f"<rbfskel.Skeleton: {len(self.nodes)} nodes, {len(self.edges)} edges, {len(self.loops())} loops>"

    def save(self, path) -> None:
        """Write the skeleton; the extension picks the format (.obj .json
        .ply .swc), and .json keeps the same meta as the CLI's output."""
        self._native.save(os.fspath(path))

    def render(self, size: int = 800, view: str | None = None) -> bytes:
        """A PNG of the mesh (grey) and the skeleton (green, maxima red),
        ``size`` pixels square, seen from ``view`` (front, side, top, iso, or
        None for the view showing the most skeleton). Needs the mesh, which
        a skeleton from :func:`skeletonize` keeps."""
        return self._native.render_png(size, view)

    def _repr_png_(self):
        # Shown by Jupyter; None (no picture) for a skeleton read from a file.
        if self._native.mesh() is None:
            return None
        return self.render(600)

    def loops(self) -> list[list[int]]:
        """Each independent cycle as its list of nodes (empty for a forest)."""
        return _cycles(len(self.nodes), self.edges)

    def to_networkx(self):
        """A ``networkx.Graph``: node ``i`` with ``pos`` (x, y, z), ``radius``
        and ``is_maximum`` attributes where known; the skeleton's edges."""
        import networkx as nx

        g = nx.Graph()
        for i, p in enumerate(self.nodes):
            attrs = {"pos": tuple(float(x) for x in p)}
            if len(self.radius) == len(self.nodes):
                attrs["radius"] = float(self.radius[i])
            if len(self.is_maximum) == len(self.nodes):
                attrs["is_maximum"] = bool(self.is_maximum[i])
            g.add_node(i, **attrs)
        g.add_edges_from((int(a), int(b)) for a, b in self.edges)
        return g

    def to_navis(self, **kwargs):
        """A ``navis.TreeNeuron`` with radii, node ids the node indices, each
        component rooted at its lowest node. Raises ``ValueError`` naming the
        loops when the skeleton has any (a neuron is a tree). ``kwargs`` go
        to ``navis.TreeNeuron`` (e.g. ``units``, ``name``)."""
        import navis
        import pandas as pd

        loops = self.loops()
        if loops:
            shown = "; ".join(" - ".join(map(str, c)) for c in loops[:5])
            more = f" and {len(loops) - 5} more" if len(loops) > 5 else ""
            raise ValueError(
                f"the skeleton has {len(loops)} loop(s), but a navis.TreeNeuron must be a tree: "
                f"cycles through nodes {shown}{more}; use to_networkx() instead"
            )
        parent = _forest_parents(len(self.nodes), self.edges)
        radius = self.radius if len(self.radius) == len(self.nodes) else np.full(len(self.nodes), np.nan)
        table = pd.DataFrame(
            {
                "node_id": np.arange(len(self.nodes), dtype=np.int64),
                "parent_id": parent,
                "x": self.nodes[:, 0],
                "y": self.nodes[:, 1],
                "z": self.nodes[:, 2],
                "radius": radius,
            }
        )
        kwargs.setdefault("name", self._meta.get("input") if isinstance(self._meta, dict) else None)
        return navis.TreeNeuron(table, **kwargs)

    def to_trimesh(self):
        """A ``trimesh.path.Path3D`` of the skeleton's edges as line segments."""
        import trimesh

        return trimesh.load_path(self.nodes[self.edges])


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _as_mesh(mesh, faces):
    """The native mesh for any input ``skeletonize`` takes, and its label."""
    if isinstance(mesh, _rbfskel.Mesh):
        return mesh, "<mesh>"
    if isinstance(mesh, (str, os.PathLike)):
        if faces is not None:
            raise ValueError("faces must be None when the mesh is a file")
        path = os.fspath(mesh)
        native, read_warnings = _rbfskel.Mesh.read(path)
        for w in read_warnings:
            warnings.warn(f"{path}: {w}", RuntimeWarning, stacklevel=3)
        return native, path
    if faces is None and hasattr(mesh, "vertices") and hasattr(mesh, "faces"):
        # A trimesh.Trimesh, or anything shaped like one.
        return _from_arrays(mesh.vertices, mesh.faces), "<trimesh>"
    if faces is None:
        raise ValueError(
            "mesh must be a trimesh.Trimesh, a path, or a (V, 3) vertex array with faces; faces is missing"
        )
    return _from_arrays(mesh, faces), "<arrays>"


def _from_arrays(vertices, faces):
    v = np.asarray(vertices)
    f = np.asarray(faces)
    if v.dtype.kind not in "iuf":
        raise ValueError(f"vertices must be a real number array, got dtype {v.dtype}")
    if f.dtype.kind not in "iu":
        raise ValueError(f"faces must be an integer array, got dtype {f.dtype}")
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must have shape (V, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must have shape (F, 3), got {f.shape}")
    if f.dtype.kind == "u" and f.size and f.max() > np.iinfo(np.int64).max:
        raise ValueError("faces refer to vertices beyond the int64 range")
    native, repairs = _rbfskel.Mesh.from_arrays(v.astype(np.float64, copy=False), f.astype(np.int64, copy=False))
    for w in repairs:
        warnings.warn(w, RuntimeWarning, stacklevel=4)
    return native


def _spanning_forest(n, edges):
    """BFS forest from each component's lowest node: (parent, depth, edges
    left out, which close the loops)."""
    adj = [[] for _ in range(n)]
    for a, b in edges:
        adj[int(a)].append(int(b))
        adj[int(b)].append(int(a))
    parent = np.full(n, -1, dtype=np.int64)
    depth = np.full(n, -1, dtype=np.int64)
    for root in range(n):
        if depth[root] >= 0:
            continue
        depth[root] = 0
        queue = [root]
        for v in queue:
            for u in adj[v]:
                if depth[u] < 0:
                    depth[u], parent[u] = depth[v] + 1, v
                    queue.append(u)
    extra = [(int(a), int(b)) for a, b in edges if parent[int(a)] != b and parent[int(b)] != a]
    return parent, depth, extra


def _forest_parents(n, edges):
    return _spanning_forest(n, edges)[0]


def _cycles(n, edges):
    """One cycle per edge outside the spanning forest: the edge and the
    forest path between its ends."""
    parent, depth, extra = _spanning_forest(n, edges)
    cycles = []
    for a, b in extra:
        left, right = [a], [b]
        while left[-1] != right[-1]:
            if depth[left[-1]] >= depth[right[-1]]:
                left.append(int(parent[left[-1]]))
            else:
                right.append(int(parent[right[-1]]))
        cycle = left + right[-2::-1]
        # Told from the lowest node, towards its lower neighbour.
        k = cycle.index(min(cycle))
        cycle = cycle[k:] + cycle[:k]
        if len(cycle) > 2 and cycle[-1] < cycle[1]:
            cycle = cycle[:1] + cycle[:0:-1]
        cycles.append(cycle)
    return sorted(cycles)
