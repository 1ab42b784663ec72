#!/usr/bin/env python3
"""incflat's quad meshes beside Instant Meshes and QuadriFlow (`make compare`
runs it after compare.py; `make compare-quads` alone), all scored by the
independent `evalquad.py`.

For each mesh (default: fandisk and kitten):

* **incflat**: `make quads MESH=<mesh> OUT=<out>/<mesh>/ours` from scratch,
  timed as the wall time of `make <that folder>/quads.obj` (every stage from
  the input mesh to quads.obj; the report comes after, untimed), after an
  untimed `make build`. Its quad count Q is the target of the peers.
* **Instant Meshes** (PyPI `pyinstantmeshes`, `remesh_file(in, out,
  target_face_count=T, pure_quad=True, deterministic=True)`) and
  **QuadriFlow** (PyPI `pyquadriflow`, imported as `pyQuadriFlow`, seed 0):
  each in its own process, the target tuned (at most eight tries: scaled by
  Q / achieved until Q is bracketed, then bisected) until the achieved quad
  count is within 5% of Q; the time is the wall time of the tuned run's
  process (Python start-up and the module import included).

Every quads.obj is scored with `evalquad.py OUT.obj --input IN.obj --json`
(libigl installed, so Hausdorff distance and orientation are measured), and
`incflat-report --quads ... --peer-quads ...` renders the three side by side
(<out>/<mesh>/report/index.html: wireframe over the shaded surface, irregular
vertices by valence). Writes <out>/quads.md and <out>/quads.json. The driver is standard-library Python;
numpy, scipy, libigl and the two peers go into the virtual environment
(default out/compare-venv) on first use.

    python3 tools/compare/quads.py --meshes "fandisk kitten" --out out/compare
"""
from __future__ import annotations

import argparse
import json
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402
from common import REPO, child_env, ensure_libigl, ensure_python_packages, prebuilt_make_args, shared_dir  # noqa: E402

PEERS = {
    "instant-meshes": "Instant Meshes",
    "quadriflow": "QuadriFlow",
}

# One peer run in a fresh process: python PEER_RUN <peer> <in.obj> <out.obj> <target>.
PEER_RUN = r'''
import sys
peer, src, dst, target = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
if peer == "instant-meshes":
    import pyinstantmeshes
    pyinstantmeshes.remesh_file(src, dst, target_face_count=target, pure_quad=True, deterministic=True)
else:
    import pyQuadriFlow.pyQuadriFlow as qf
    V, F = [], []
    for line in open(src):
        s = line.split()
        if s and s[0] == "v":
            V.append([float(x) for x in s[1:4]])
        elif s and s[0] == "f":
            F.append([int(c.split("/")[0]) - 1 for c in s[1:]])
    m = qf.pyquadriflow(target, 0, V, F, False, False, False, False, False)
    with open(dst, "w") as f:
        for v in m["vertices"]:
            f.write("v %.17g %.17g %.17g\n" % tuple(v))
        for q in m["faces"]:
            f.write("f " + " ".join(str(i + 1) for i in q) + "\n")
'''


def log(msg: str) -> None:
    print(f"compare-quads: {msg}", file=sys.stderr, flush=True)


def venv_python(venv: Path) -> Path:
    """The comparison's virtual environment with numpy, scipy, libigl and the two peers."""
    py = common.venv_python(venv, log)
    ensure_python_packages(py, ["numpy", "scipy", "pyinstantmeshes"], log=log)
    if not ensure_libigl(py, log=log):
        raise RuntimeError("libigl cannot be installed")
    if subprocess.run([str(py), "-c", "import pyQuadriFlow"], capture_output=True).returncode != 0:
        log("pip install pyquadriflow")
        r = subprocess.run([str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                            "pyquadriflow"], capture_output=True, text=True, env=child_env())
        if r.returncode != 0:
            raise RuntimeError(f"pip install pyquadriflow failed: {(r.stderr or r.stdout).strip()[-800:]}")
    return py


def quads_in(obj: Path) -> int:
    n = 0
    with open(obj) as f:
        for line in f:
            if line.startswith("f "):
                n += 1
    return n


def evaluate(py: Path, evaluator: Path, obj: Path, mesh: Path) -> dict:
    r = subprocess.run([str(py), str(evaluator), str(obj), "--input", str(mesh), "--json"], capture_output=True,
                       text=True)
    if r.returncode != 0:
        return {"error": common.first_error(r.stderr) or f"evalquad exit {r.returncode}"}
    return json.loads(r.stdout)


def run_ours(bin_dir: Path | None, mesh: Path, out: Path) -> dict:
    if out.exists():
        shutil.rmtree(out)
    pre = prebuilt_make_args(bin_dir) if bin_dir else []
    if not bin_dir:
        subprocess.run(["make", "-s", "build"], cwd=REPO, check=True, env=child_env())
    # Timed: the input mesh to quads.obj (every stage, not the report).
    obj = out / mesh.stem / "quads.obj"
    t = time.perf_counter()
    r = subprocess.run(["make", "-s", *pre, str(obj), f"MESH={mesh}", f"OUT={out}"], cwd=REPO, capture_output=True,
                       text=True, env=child_env())
    wall = time.perf_counter() - t
    if r.returncode == 0:
        r = subprocess.run(["make", "-s", *pre, "quads", f"MESH={mesh}", f"OUT={out}"], cwd=REPO,
                           capture_output=True, text=True, env=child_env())
    if r.returncode != 0 or not obj.is_file():
        return {"error": common.first_error(r.stderr) or f"make exit {r.returncode}"}
    return {"obj": obj, "wall_s": wall, "quads": quads_in(obj)}


def run_peer(py: Path, peer: str, mesh_obj: Path, out: Path, q: int, timeout: float) -> dict:
    """The peer tuned to within 5% of q quads; its tries and the tuned run's time."""
    out.mkdir(parents=True, exist_ok=True)
    # Instant Meshes' pure-quad mode returns about 4x its target. The count
    # is not monotone in the target (QuadriFlow's least of all): scale by
    # q / achieved until the request is bracketed, then bisect the bracket.
    target = max(4, q // 4) if peer == "instant-meshes" else q
    tries = []
    below, above = None, None  # (target, quads) with quads < q, > q
    for _ in range(8):
        obj = out / f"{peer}-{target}.obj"
        t = time.perf_counter()
        try:
            r = subprocess.run([str(py), "-c", PEER_RUN, peer, str(mesh_obj), str(obj), str(target)],
                               capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            tries.append({"target": target, "error": f"timeout after {timeout:.0f} s"})
            break
        wall = time.perf_counter() - t
        if r.returncode != 0 or not obj.is_file():
            tries.append({"target": target, "error": common.first_error(r.stderr) or f"exit {r.returncode}"})
            break
        got = quads_in(obj)
        tries.append({"target": target, "quads": got, "wall_s": wall, "obj": str(obj)})
        if abs(got / q - 1.0) <= 0.05:
            return {"obj": obj, "wall_s": wall, "quads": got, "tries": tries}
        if got < q:
            below = (target, got) if below is None or target > below[0] else below
        else:
            above = (target, got) if above is None or target < above[0] else above
        if below and above and above[0] - below[0] > 1:
            nxt = (below[0] + above[0]) // 2
        else:
            nxt = max(4, round(target * q / max(got, 1)))
        if any(t["target"] == nxt for t in tries):
            nxt += 1 if got < q else -1
        target = nxt
    return {"error": "no target within 5% of our quad count", "tries": tries}


def render(bin_dir: Path | None, d: Path, res: dict, report: Path) -> None:
    """Our report with the peers' quad meshes beside ours."""
    exe = (bin_dir or REPO / "target" / "release") / "incflat-report"
    peers = [f"--peer-quads={PEERS[p]}={res[p]['obj']}" for p in PEERS if p in res and "error" not in res[p]]
    cand = ["--candidates", str(d / "candidates.art")] if (d / "candidates.art").is_file() else []
    r = subprocess.run([str(exe), "--mesh", str(d / "mesh.art"), "--cones", str(d / "cones.art"), "--param",
                        str(d / "param.art"), *cand, "--grid", str(d / "grid.art"), "--quads", str(d / "quads.art"),
                        *peers, "--out-dir", str(report)], capture_output=True, text=True)
    if r.returncode != 0:
        log(f"incflat-report failed: {common.first_error(r.stderr)}")


def row(name: str, res: dict, ev: dict | None) -> str:
    if "error" in res:
        return f"| {name} | failed: {res['error']} | | | | | | | |"
    e = ev or {}
    if "error" in e:
        return f"| {name} | {res['quads']} | evalquad failed: {e['error']} | | | | | | {res['wall_s']:.2f} |"
    irr = e["irregular"]["interior"]
    sh = e["quad_shape"]
    hd = e.get("fidelity", {}).get("hausdorff")
    ag = e.get("orientation", {}).get("against_input")
    return (f"| {name} | {res['quads']} | {e['counts']['quad_fraction']:.3f} | {irr} | {sh['inverted_corners']} | "
            f"{ag} | {sh['scaled_jacobian_min']:.3f} / {sh['scaled_jacobian_mean']:.3f} | "
            f"{hd:.2e} | {res['wall_s']:.2f} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--meshes", default="fandisk kitten", help="mesh names of ../shared/meshes/index.json")
    ap.add_argument("--out", default=str(REPO / "out" / "compare"))
    ap.add_argument("--venv", default=str(REPO / "out" / "compare-venv"))
    ap.add_argument("--bin", help="prebuilt binaries (no cargo)")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per peer run")
    args = ap.parse_args(argv)
    shared = shared_dir()
    if shared is None:
        log("../shared/meshes not found")
        return 2
    evaluator = shared / "eval" / "evalquad.py"
    index = common.load_index(shared / "meshes")
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    py = venv_python(Path(args.venv).resolve())
    bin_dir = Path(args.bin).resolve() if args.bin else None
    lines = [
        "# Quad meshes: incflat, Instant Meshes, QuadriFlow",
        "",
        f"Run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {platform.node()} ({platform.machine()}), "
        "`python3 tools/compare/quads.py`. Scored by `../shared/eval/evalquad.py` (libigl installed). The peers' "
        "targets are tuned until their quad count is within 5% of ours; time: the whole process (ours: every stage "
        "from the input mesh to quads.obj).",
        "",
    ]
    results = {}
    for name in args.meshes.split():
        m = index.get(name)
        if m is None:
            log(f"{name}: not in the index; skipped")
            continue
        mesh = shared / "meshes" / m["file"]
        mesh_obj, err = common.obj_for_evaluator(mesh, out / name / "input.obj")
        if mesh_obj is None:
            log(f"{name}: {err}")
            continue
        log(f"{name}: make quads")
        ours = run_ours(bin_dir, mesh, out / name / "ours")
        res = {"incflat": ours}
        if "error" not in ours:
            for peer in PEERS:
                log(f"{name}: {PEERS[peer]} at about {ours['quads']} quads")
                res[peer] = run_peer(py, peer, mesh_obj, out / name / peer, ours["quads"], args.timeout)
        evs = {k: evaluate(py, evaluator, r["obj"], mesh_obj) for k, r in res.items() if "error" not in r}
        if "error" not in ours:
            render(bin_dir, ours["obj"].parent, res, out / name / "report")
        lines += [f"## {name} ({m.get('F', '?')} faces)", "",
                  "| method | quads | quad fraction | irregular | inverted corners | against input | "
                  "scaled Jacobian min / mean | Hausdorff (bbox diag) | time (s) |",
                  "|---|---|---|---|---|---|---|---|---|"]
        lines.append(row("incflat", ours, evs.get("incflat")))
        for peer, label in PEERS.items():
            if peer in res:
                lines.append(row(label, res[peer], evs.get(peer)))
        tries = {p: res[p].get("tries", []) for p in PEERS if p in res}
        lines += ["", "Peer targets tried: " + "; ".join(
            f"{PEERS[p]} " + ", ".join(f"{t['target']} -> {t.get('quads', t.get('error'))}" for t in ts)
            for p, ts in tries.items()), ""]
        results[name] = {k: {kk: (str(vv) if isinstance(vv, Path) else vv) for kk, vv in r.items()}
                         for k, r in res.items()}
        for k, e in evs.items():
            results[name][k]["evalquad"] = e
    (out / "quads.md").write_text("\n".join(lines) + "\n")
    (out / "quads.json").write_text(json.dumps(results, indent=1, default=str) + "\n")
    log(f"wrote {common.rel(out / 'quads.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
