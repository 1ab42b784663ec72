#!/usr/bin/env python3
"""The integer-grid map and its quad mesh checked by the independent evaluators (`make grid-eval`, part of `make test`).

Runs `make grid` (default density) on the shipped double torus and, when the
shared folder is there, two small closed shared meshes, into a scratch folder,
and scores each grid.obj with
`../shared/eval/evalparam.py --quantized --seam-tol 1e-9`: every seam
translation and every cone UV must be integral, the map seamless, no UV
triangle flipped or degenerate, and the quad count (the GRID artifact's UV
area) within 5% of the request. Then `make quads` and
`../shared/eval/evalquad.py` on quads.obj: a pure quad mesh with the input's
topology, exactly the cones irregular, no inverted quad corner and no quad
facing against the input are reported; the first three must hold (the quad
corners' 3D shape is not yet guaranteed: see BENCHMARKS.md). The evaluators ship in the shared folder
(`../shared/eval`, or `INCFLAT_SHARED`); without it the check is skipped with
a note. Their dependencies, numpy, scipy and libigl, are installed with pip
when missing.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import REPO, child_env, ensure_libigl, ensure_python_packages, inspect_json, shared_dir  # noqa: E402

FIXTURES = ["fixtures/meshes/double_torus.obj"]           # shipped
SHARED = ["small/bunny_1k.obj", "small/torus_4k.obj"]     # below ../shared/meshes


def main() -> int:
    shared = shared_dir()
    if shared is None:
        print("grid-eval: ../shared/meshes not found; skipped")
        return 0
    evaluator = shared / "eval" / "evalparam.py"
    if not evaluator.is_file():
        print(f"grid-eval: {evaluator} not found; skipped")
        return 0
    try:
        ensure_python_packages(sys.executable, ["numpy", "scipy"], log=lambda m: print(f"grid-eval: {m}"))
    except RuntimeError as e:
        print(f"grid-eval: the evaluator's dependencies are missing: {e}", file=sys.stderr)
        return 1
    ensure_libigl(sys.executable, log=lambda m: print(f"grid-eval: {m}"))
    meshes = [(rel, REPO / rel) for rel in FIXTURES]
    meshes += [(rel, shared / "meshes" / rel) for rel in SHARED if (shared / "meshes" / rel).is_file()]
    work = Path(tempfile.mkdtemp(prefix="incflat-grid-eval-"))
    failed = []
    try:
        for rel, mesh in meshes:
            name = mesh.stem
            r = subprocess.run(["make", "-s", "grid", "quads", f"MESH={mesh}", f"OUT={work}"], cwd=REPO,
                               capture_output=True, text=True, env=child_env())
            if r.returncode != 0:
                print(f"grid-eval: make grid MESH={rel} failed (exit {r.returncode}):\n{r.stderr[-2000:]}",
                      file=sys.stderr)
                failed.append(name)
                continue
            obj = work / name / "grid.obj"
            e = subprocess.run([sys.executable, str(evaluator), str(obj), "--input", str(mesh), "--json",
                                "--quantized", "--seam-tol", "1e-9"], capture_output=True, text=True)
            if e.returncode != 0:
                print(f"grid-eval: the evaluator failed on {rel} (exit {e.returncode}): {e.stderr[-1000:]}",
                      file=sys.stderr)
                failed.append(name)
                continue
            d = json.loads(e.stdout)
            q, raw = d["quantized"], d["distortion"]["raw"]
            doc, err = inspect_json(REPO / "target" / "release" / "incflat-inspect", work / name / "grid.art")
            if doc is None:
                print(f"grid-eval: {rel}: {err}", file=sys.stderr)
                failed.append(name)
                continue
            g = doc["summary"]["grid"]
            req, got = g.get("requested_quads"), g.get("achieved_quads")
            checks = {
                "integral": q["integral"] is True,
                "seamless": d["seams"]["seamless"] is True,
                "no flipped triangle": raw["flipped"] == 0,
                "no degenerate triangle": raw["degenerate"] == 0,
                "quad count within 5%": bool(req and got and abs(got / req - 1.0) <= 0.05),
            }
            line = (f"grid-eval: {rel}: {got:.0f} quads of {req:.0f}, translations off by "
                    f"{q['translation_integrality_deviation_max']:.1e}, cones by "
                    f"{q['cone_uv_integrality_deviation_max']:.1e}, flipped {raw['flipped']}, "
                    f"degenerate {raw['degenerate']}")
            if not verdict(line, checks):
                failed.append(name)
            if not check_quads(shared / "eval" / "evalquad.py", rel, mesh, work / name, int(g["cones"])):
                failed.append(f"{name} (quads)")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failed else 0


def check_quads(evaluator: Path, rel: str, mesh: Path, d: Path, n_cones: int) -> bool:
    """evalquad.py on quads.obj: pure quads, the input's topology, the cones exactly irregular."""
    if not evaluator.is_file():
        print(f"grid-eval: {evaluator} not found; quads not checked")
        return True
    e = subprocess.run([sys.executable, str(evaluator), str(d / "quads.obj"), "--input", str(mesh), "--json"],
                       capture_output=True, text=True)
    if e.returncode != 0:
        print(f"grid-eval: evalquad failed on {rel} (exit {e.returncode}): {e.stderr[-1000:]}", file=sys.stderr)
        return False
    q = json.loads(e.stdout)
    irr = q["irregular"]["interior"]
    shape = q["quad_shape"]
    against = q.get("orientation", {}).get("against_input")
    checks = {
        "pure quads": q["counts"]["quad_fraction"] == 1,
        "topology matches the input": q["topology_matches_input"] is True,
        f"irregular vertices = the {n_cones} cones": irr == n_cones,
        "orientation measured (libigl)": against is not None,
    }
    line = (f"grid-eval: {rel}: {q['counts']['quads']} quads, {irr} irregular ({n_cones} cones), "
            f"{shape['inverted_corners']} inverted corners, {against} against the input, "
            f"scaled Jacobian min {shape['scaled_jacobian_min']:.3f}, "
            f"Hausdorff {q.get('fidelity', {}).get('hausdorff', float('nan')):.2e}")
    return verdict(line, checks)


def verdict(line: str, checks: dict) -> bool:
    """Prints `line` with ok, or FAILED and the checks that failed; whether all passed."""
    bad = [k for k, ok in checks.items() if not ok]
    if bad:
        print(f"{line}: FAILED ({', '.join(bad)})", file=sys.stderr)
        return False
    print(f"{line}: ok")
    return True


if __name__ == "__main__":
    sys.exit(main())
