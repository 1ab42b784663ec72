"""Tests of the Python package (`make python-test`: builds the wheel, installs
it into a fresh venv with numpy and pytest, runs these).

The UVs must be exactly (same float64) what `make run` writes to param.obj;
`make run` is run here with the prebuilt stage binaries (INCFLAT_BIN, by
default target/release).
"""
from __future__ import annotations

import os
import re
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import incflat

REPO = Path(__file__).resolve().parents[3]
SHARED = REPO.parent / "shared"
FANDISK = SHARED / "meshes" / "paper" / "fandisk.obj"


def read_obj(path: Path):
    """v/vt lines and the f lines' v and vt indices (0-based) of a triangle OBJ."""
    v, vt, fv, ft = [], [], [], []
    for line in path.read_text().splitlines():
        p = line.split()
        if not p:
            continue
        if p[0] == "v":
            v.append([float(x) for x in p[1:4]])
        elif p[0] == "vt":
            vt.append([float(x) for x in p[1:3]])
        elif p[0] == "f":
            c = [x.split("/") for x in p[1:4]]
            fv.append([int(x[0]) - 1 for x in c])
            if len(c[0]) > 1 and c[0][1]:
                ft.append([int(x[1]) - 1 for x in c])
    return np.array(v), np.array(vt), np.array(fv, dtype=np.int64), np.array(ft, dtype=np.int64)


def make_run(mesh: Path, out: Path) -> Path:
    # Not the parent make's flags (make python-test ARAP_CONFIG=... must not leak in).
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    r = subprocess.run(["make", "-s", "run", f"MESH={mesh}", f"OUT={out}"], cwd=REPO, env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out / mesh.stem / "param.obj"


@pytest.fixture(scope="module")
def torus():
    return REPO / "fixtures" / "meshes" / "torus.obj"


def test_same_uvs_as_make_run_on_a_small_mesh(torus, tmp_path):
    V, _, F, _ = read_obj(torus)
    UV, FUV, info = incflat.parametrize(V, F)
    _, vt, fv, ft = read_obj(make_run(torus, tmp_path))
    assert UV.dtype == np.float64 and FUV.dtype == np.int64
    assert UV.shape == vt.shape and np.array_equal(UV, vt)  # exact, not close
    assert np.array_equal(FUV, ft)
    assert np.array_equal(info["faces"], fv)
    s = info["stats"]
    assert s["n_faces"] == 576 and s["flipped"] == 0
    assert s["n_cones"] == len(info["cones"]) > 0
    # Gauss-Bonnet for cones: the k sum to 4 chi = 0 on the torus.
    assert sum(c["k"] for c in info["cones"]) == 0
    assert info["seams"].shape == (s["n_seam_edges"], 2)
    assert 0 < s["mean_distortion"] < 1
    assert set(info["seconds"]) >= {"cone-flatten", "arap-global"}


@pytest.mark.skipif(not FANDISK.is_file(), reason="needs ../shared/meshes")
def test_fandisk_gives_exactly_param_obj(tmp_path):
    V, _, F, _ = read_obj(FANDISK)
    UV, FUV, info = incflat.parametrize(V, F)
    _, vt, fv, ft = read_obj(make_run(FANDISK, tmp_path))
    assert np.array_equal(UV, vt)
    assert np.array_equal(FUV, ft)
    assert info["stats"]["n_faces"] == 14454


@pytest.mark.parametrize("name", ["unreferenced_vertex.obj", "bowtie.obj", "duplicate_face.obj"])
def test_repaired_meshes_are_in_param_objs_numbering(name, tmp_path):
    # The import repairs these (drops a vertex or a face, splits a vertex), so
    # param.obj's v and f lines are not the arrays given: info says which.
    mesh = REPO / "fixtures" / "meshes" / "dirty" / name
    V, _, F, _ = read_obj(mesh)
    UV, FUV, info = incflat.parametrize(V, F)
    v, vt, fv, ft = read_obj(make_run(mesh, tmp_path))
    assert np.array_equal(UV, vt) and np.array_equal(FUV, ft)
    assert np.array_equal(info["vertices"], v) and np.array_equal(info["faces"], fv)
    assert info["repairs"], "the fixture needs a repair"
    for c in info["cones"]:
        assert 0 <= c["vertex"] < len(v)
    assert any(d.startswith("mesh-io: ") for d in info["diagnostics"])


def test_parametrize_file_writes_make_runs_files(torus, tmp_path):
    UV, FUV, info = incflat.parametrize_file(str(torus), tmp_path / "py")
    ref = make_run(torus, tmp_path / "make")
    for name in ("param.obj", "param.glb", "repair.json"):
        assert (tmp_path / "py" / name).read_bytes() == (ref.parent / name).read_bytes(), name
    assert sorted(Path(f).name for f in info["files"]) == ["param.glb", "param.obj", "repair.json", "stats.json"]
    assert np.array_equal(UV, read_obj(ref)[1])


@pytest.mark.parametrize(
    "V, F, message",
    [
        (np.zeros((3, 2)), np.array([[0, 1, 2]]), r"V must be an \(n, 3\) array .* got shape \(3, 2\)"),
        (np.eye(3), np.array([[0.0, 1.0, 2.0]]), r"F must be .*\(integer\), got dtype float64"),
        (np.eye(3), np.array([[0, 1, 5]]), r"face 0 .* refers to vertex 5"),
        (np.array([[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]), r"vertex 1"),
        (np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32), r"the mesh is empty"),
        (np.eye(3), np.array([[0, 1, 2**63]], dtype=np.uint64), r"F holds the index 9223372036854775808"),
        ([[0, 0, 0], [1, 0, 0]], [[0, 1, -1]], r"face 0"),
    ],
)
def test_bad_arrays_raise_value_error_with_a_clear_message(V, F, message):
    with pytest.raises(ValueError, match=message):
        incflat.parametrize(V, F)


def test_options_reach_the_stages(torus):
    V, _, F, _ = read_obj(torus)
    _, _, full = incflat.parametrize(V, F)
    _, _, one = incflat.parametrize(V, F, arap={"max_iterations": 1})
    assert one["stats"]["iterations"] == 1 < full["stats"]["iterations"]
    with pytest.raises(ValueError, match="max_iteration"):
        incflat.parametrize(V, F, arap={"max_iteration": 1})
    with pytest.raises(TypeError, match="unexpected keyword argument `bogus`"):
        incflat.parametrize(V, F, bogus=True)


def test_integer_grid_map(torus):
    V, _, F, _ = read_obj(torus)
    _, _, info = incflat.parametrize(V, F, quads=True)
    g = info["grid"]
    assert g["flipped"] == 0 and g["achieved_quads"] > 100
    uv = g["uv"]
    faces, fuv = info["faces"], g["fuv"]
    for c in g["cones"]:
        # The cone's corner in every triangle around it sits at an integer UV
        # (to 1e-9, issue 17's bar; its wedges across seams at images of it).
        f, i = np.nonzero(faces == c["vertex"])
        at = uv[fuv[f, i]]
        assert len(at) >= 3
        assert np.abs(at - np.round(at)).max() < 1e-9
        assert np.any(np.all(np.round(at) == c["uv"], axis=1))
    q = info["quads"]
    assert q["quads"].shape[1] == 4 and len(q["irregular"]) == len(g["cones"])


def test_missing_file_is_os_error(tmp_path):
    with pytest.raises(OSError, match="nothing.obj"):
        incflat.parametrize_file(tmp_path / "nothing.obj")


def test_the_gil_is_released_while_it_runs(torus):
    V, _, F, _ = read_obj(FANDISK if FANDISK.is_file() else torus)
    done = threading.Event()
    ticks = 0

    def work():
        for _ in range(3):
            incflat.parametrize(V, F)
        done.set()

    t = threading.Thread(target=work)
    start = time.perf_counter()
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - start
    # With the GIL held this thread could not tick during the computation.
    assert ticks > 0.2 * elapsed / 0.001, (ticks, elapsed)


def test_the_readme_python_quick_start_runs(tmp_path):
    text = (REPO / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "README.md has no ```python block"
    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        for code in blocks:
            exec(compile(code, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
