"""Seamless global parametrization by incremental flattening (Myles and Zorin).

``UV, FUV, info = incflat.parametrize(V, F)``: ``UV`` holds one row per wedge,
exactly param.obj's ``vt`` lines (the same float64 values) that ``make run``
writes; ``FUV[f, i]`` is the 0-based UV row of corner ``i`` of triangle ``f``
(param.obj's face ``vt`` indices minus one); ``info["faces"]`` and
``info["vertices"]`` are param.obj's faces and ``v`` lines (the input's, unless
the import repaired the mesh: see ``info["repairs"]``).
"""

from os import PathLike
from typing import Any, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Cone(TypedDict):
    vertex: int  # row of info["vertices"]
    k: int  # curvature k*pi/2
    angle: float  # cone angle 2*pi - k*pi/2, radians

class Stats(TypedDict):
    n_vertices: int
    n_faces: int
    n_components: int
    mean_distortion: float  # per face min_R ||J - R||_F, averaged
    area_weighted_distortion: float
    max_distortion: float
    fraction_below_0_2: float
    flipped: int
    folded_cones: int
    n_cones: int
    n_seam_edges: int
    max_seam_residual: float
    iterations: int

class Repair(TypedDict):
    code: str
    action: str
    count: int

class GridCone(TypedDict):
    vertex: int
    k: int
    uv: list[int]  # [u, v], integers

class Grid(TypedDict):
    uv: npt.NDArray[np.float64]  # (w, 2), grid units (one unit is one quad edge)
    fuv: npt.NDArray[np.int64]  # (m, 3)
    cones: list[GridCone]
    scale: float
    requested_quads: float
    achieved_quads: float
    mean_distortion: float
    flipped: int

class Quads(TypedDict):
    vertices: npt.NDArray[np.float64]  # (q, 3)
    quads: npt.NDArray[np.int64]  # (n, 4), counter-clockwise
    irregular: list[Tuple[int, int]]  # (vertex, valence): the cones
    edge_length: float

class Info(TypedDict, total=False):
    vertices: npt.NDArray[np.float64]  # (n, 3): param.obj's v lines
    faces: npt.NDArray[np.int64]  # (m, 3): param.obj's faces, 0-based
    distortion: npt.NDArray[np.float64]  # (m,): per face
    cones: list[Cone]
    seams: npt.NDArray[np.int64]  # (s, 2): seam edges as vertex pairs
    stats: Stats
    seconds: dict[str, float]  # per stage
    repairs: list[Repair]
    diagnostics: list[str]  # "stage: line", the stages' notes and warnings
    grid: Grid  # with grid=True, grid_quads=..., grid_edge=... or quads=True
    quads: Quads  # with quads=True
    files: list[str]  # parametrize_file with out_dir

ArrayLike = Union[npt.ArrayLike, Sequence[Sequence[float]]]

def parametrize(
    V: ArrayLike,
    F: ArrayLike,
    /,
    *,
    weld: bool = False,
    strict: bool = False,
    reject_zero_area: bool = False,
    cones: Optional[Union[str, PathLike[str]]] = None,
    grid: bool = False,
    quads: bool = False,
    grid_quads: Optional[float] = None,
    grid_edge: Optional[float] = None,
    verbose: bool = False,
    flatten: Optional[dict[str, Any]] = None,
    round: Optional[dict[str, Any]] = None,
    arap: Optional[dict[str, Any]] = None,
    integer_grid: Optional[dict[str, Any]] = None,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], Info]:
    """Parametrizes the triangle mesh (V, F).

    V: (n, 3) vertex positions (any real dtype, converted to float64).
    F: (m, 3) 0-based vertex indices (any integer dtype).
    Options: ``weld`` merges exactly equal positions; ``strict`` refuses to
    repair non-manifold or non-orientable input; ``cones`` is a cone file of
    another method (JSON, *_Th_hat, .sings, .rawfield); ``grid``/``quads`` add
    the integer-grid map and the quad mesh (``grid_quads``/``grid_edge`` set
    the density); ``flatten``, ``round``, ``arap``, ``integer_grid`` override
    keys of the stages' TOML configs. The GIL is released while it runs.

    Raises ValueError for invalid input (the message names the vertex or
    face), OSError for unreadable files, RuntimeError for internal or
    numerical failures; TypeError for an unknown keyword.
    """

def parametrize_file(
    path: Union[str, PathLike[str]],
    out_dir: Optional[Union[str, PathLike[str]]] = None,
    **options: Any,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], Info]:
    """Parametrizes a mesh file (OBJ, OFF, PLY, glTF/GLB), what ``make run
    MESH=path`` computes; with ``out_dir`` writes param.obj, param.glb,
    repair.json and stats.json there (grid.* and quads.* when asked), as
    ``incflat run path -o out_dir`` does. Options as for :func:`parametrize`.
    """
