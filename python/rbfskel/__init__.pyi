"""Type stubs of the rbfskel package (the defaults are those of rbfskel.DEFAULTS)."""

import os
from typing import Any, Literal, Protocol, Sequence, Union

import numpy as np
import numpy.typing as npt

from . import _rbfskel

__version__: str
SOLVERS: tuple[str, ...]
DEFAULTS: dict[str, Any]

_PathLike = Union[str, os.PathLike[str]]
_MeshLike = Any  # a trimesh.Trimesh, a (V, 3) array (with faces), or a path

class _ProgressReceiver(Protocol):
    def start(self, stage: str, total: int) -> None: ...
    def advance(self, n: int) -> None: ...
    def finish(self) -> None: ...

def skeletonize(
    mesh: _MeshLike,
    faces: npt.ArrayLike | None = None,
    *,
    solver: Literal["auto", "dense", "pou", "sparse", "csrbf", "fmm"] = "auto",
    threads: int | None = None,
    progress: bool | _ProgressReceiver = False,
    rbf_radius: float | None = None,
    lambda_surf: float = 0.1,
    lambda_ex: float = 0.1,
    offset: float = 0.01,
    step: float = 0.02,
    refinements: int = 3,
    max_steps: int = 2000,
    max_turn: float = 60.0,
    cluster_range: float | None = None,
    snake_alpha: float = 1.0,
    snake_beta: float = 1.0,
    snake_gamma: float = 10.0,
    max_memory: int | None = None,
    no_prune: bool = False,
    no_centre: bool = False,
    no_centre_clusters: bool = False,
    no_centre_flat: bool = False,
    spur_factor: float = 1.5,
    pou_spacing: float = 0.012,
    csrbf_support: float = 0.2,
    max_edge: float = 0.1,
    sheet_points: int = 0,
    no_thin_split: bool = False,
    no_straighten: bool = False,
    no_extend: bool = False,
) -> Skeleton: ...
def evaluate(
    mesh: _MeshLike | tuple[npt.ArrayLike, npt.ArrayLike],
    skeleton: Skeleton | _PathLike,
    truth: _PathLike | dict[str, Any] | None = None,
    *,
    samples: int = 20000,
    seed: int = 1,
) -> dict[str, Any]: ...

class Skeleton:
    nodes: npt.NDArray[np.float64]
    edges: npt.NDArray[np.int64]
    radius: npt.NDArray[np.float64]
    is_maximum: npt.NDArray[np.bool_]
    vertex_map: npt.NDArray[np.int64]
    def __init__(self, native: _rbfskel.Skeleton) -> None: ...
    @classmethod
    def load(cls, path: _PathLike) -> Skeleton: ...
    @property
    def meta(self) -> dict[str, Any]: ...
    @property
    def report(self) -> dict[str, Any]: ...
    def __len__(self) -> int: ...
    def save(self, path: _PathLike) -> None: ...
    def render(self, size: int = 800, view: Literal["front", "side", "top", "iso"] | None = None) -> bytes: ...
    def _repr_png_(self) -> bytes | None: ...
    def loops(self) -> list[list[int]]: ...
    def to_networkx(self) -> Any: ...
    def to_navis(self, **kwargs: Any) -> Any: ...
    def to_trimesh(self) -> Any: ...

__all__: Sequence[str]
