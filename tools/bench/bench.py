#!/usr/bin/env python3
"""incflat benchmark, in one run: (a) flattening time (incremental vs naive),
(b) candidate quality (safeguarded default vs the paper's literal loop),
(c) scaling, (d) rounding (the paper's greedy rounding alone, and the default
config/cone-round.toml, which relocates cones after it), and for the complete
pipeline (Makefile command lines, config/*.toml; cone-round with cone
relocation): (e) the final parametrization of every clean shared mesh
(distortion, flips, and the independent evaluator's seamless / cone verdict),
(f) ARAP initialization (cross-field vs LSCM start: iterations to 1% of the
final energy), (g) the MI-ARAP comparison (external cone sets vs our cones on
the same mesh), (h) whole-pipeline and arap-global time targets, (i) folded
cones: the default config/arap-global.toml against the opt-in
config/arap-global-unguarded.toml on every (e) mesh, and (j) mollification.

Python 3.11 standard library only (the evaluator, run as a separate process
with this Python, needs numpy and scipy: if they are missing, the script
installs them with pip before any measurement, or stops). Runs every measurement sequentially (the machine is
shared: never two benchmarks at once) and writes BENCHMARKS.md.

    python3 tools/bench/bench.py                 # full run (what `make bench` does)
    python3 tools/bench/bench.py --only fandisk,bunny_1k --out /tmp/B.md   # quick check
    python3 tools/bench/bench.py --sections e,f,g,h --only fandisk,kitten --out /tmp/B.md
                                                 # the pipeline sections only

--only restricts (a)-(f) and (h)-(j) to the named meshes ((f) then runs on every
selected mesh; (i) runs on (e)'s meshes, the selected clean ones, even when (e)
itself is not among --sections); (g) always runs its three small external cone
sets. Large igea_268k is left out of (e) and (i) unless --with-igea is given.

Every stage runs under GNU time (`/usr/bin/time -f "%e %M"`) for peak memory; if
it is missing the script installs it (`apt-get install -y time`, root only) or
falls back to os.wait4's per-child rusage (ru_maxrss). A failing mesh or stage is
recorded as a failure row; the script itself does not stop.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import json
import math
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import common  # noqa: E402
from common import REPO, cell, median, read_text  # noqa: E402

PI = math.pi

# --- what to measure ---------------------------------------------------------
# (a) flattening time, incremental vs naive (naive only up to NAIVE_MAX_FACES).
TIMING_MESHES = ["fandisk", "elephant", "bunny_closed", "kitten"]
NAIVE_MAX_FACES = 55_000
NAIVE_SLOW_S = 30.0  # a naive first run longer than this is not repeated
# (b) candidates: every clean closed mesh >= 10K faces, plus four boundary meshes.
CLOSED_MESHES = ["fandisk", "elephant", "bunny_closed", "hand_smpl_closed", "fertility",
                 "botijo_23k", "eight", "kitten", "rocker_arm", "skull_10k", "joint",
                 "igea_268k"]
BOUNDARY_MESHES = ["camelhead", "face", "lion", "beetle"]
# (c) scaling, ~1K faces to 268K faces.
SCALING_MESHES = ["bunny_1k", "rocker_arm_1250", "torus_4k", "fandisk", "camelhead",
                  "elephant", "bunny_closed", "kitten", "igea_268k"]

# Paper, Table 1 (T_flat in seconds, N_final cones).
PAPER = {
    "fandisk": {"faces": 14454, "t_flat": 6.52, "t_rnd": 6.03, "cones": 28},
    "elephant": {"faces": 49918, "t_flat": 22.4, "t_rnd": 95.7, "cones": 118},
    "bunny_closed": {"faces": 111364, "t_flat": 91.1, "t_rnd": 133.0, "cones": 44, "note": "paper: 111K-face bunny"},
}
# Targets (seconds, incremental flattening).
TIME_TARGETS = {"fandisk": 1.0, "elephant": 3.0, "kitten": 6.0, "bunny_closed": 6.0}
SPEEDUP_TARGET = 10.0  # naive / incremental, on fandisk and larger meshes
SPEEDUP_MIN_FACES = 14454
KAPPA_MAX = 3 * PI / 4
EPS_MAX = PI

STAGE_BINS = ["mesh-io", "discrete-geometry", "cone-flatten", "cone-round", "incflat-inspect"]
# (d) rounding: meshes, and time targets (seconds, incremental).
ROUND_MESHES = ["fandisk", "elephant", "bunny_closed"]
ROUND_TARGETS = {"fandisk": 0.5, "elephant": 3.0, "bunny_closed": 3.0}

# --- (e)-(h): the complete pipeline, command lines as in the Makefile --------
# These binaries are snapshotted too, but a missing one only fails the stages
# that need it (recorded in the tables), it does not stop the run.
PIPE_BINS = ["cross-field", "arap-global"]
# The Makefile's configs, and (i)'s opt-in arap-global config (snapshotted at
# start, like the binaries).
PIPE_CONFIGS = {"cone-flatten": "config/cone-flatten.toml", "cone-round": "config/cone-round.toml",
                "arap-global": "config/arap-global.toml",
                "arap-global-unguarded": "config/arap-global-unguarded.toml"}
# (i) controls: listed in (i)'s table even without folded cones under either config.
FOLD_CONTROLS = ["fandisk", "fertility", "lion", "decimated_knight", "3holes", "hand_smpl_closed"]
# (j) dirty meshes that parametrize only thanks to mollification.
DEGENERATE_EXTRA = ["capsule_degenerate"]
# (e) every clean shared mesh (not dirty/; igea_268k only with --with-igea).
# (common.clean_meshes: not dirty/, large/igea_268k only with --with-igea)
# Paper, Table 1: D_final (our method) and D_MI (MI-ARAP), mean triangle distortion.
PAPER["fandisk"].update({"d_final": 0.0829, "d_mi": 0.161})
PAPER["elephant"].update({"d_final": 0.113, "d_mi": 0.197})
SEAM_TOL = 1e-9  # seamless: evaluator angle and length-ratio deviations (and chain translations)
# (f) initialization: cross-field vs LSCM start, run to a tight tolerance.
INIT_MESHES = ["fandisk", "elephant", "kitten"]
INIT_TOL, INIT_MAX_IT = 1e-8, 2000
INIT_PAPER_RATIO = 3.0  # paper, section 7: ~3x fewer local-global iterations to reach 1%
# (g) external cone sets (/work/shared/external-cones/README.md): label, mesh, cone file.
EXTERNAL_CONES = [("eight", "eight.off", "eight.sings"), ("bumpy", "bumpy.off", "bumpy.sings"),
                  ("aircraft", "aircraft.obj", "aircraft_Th_hat")]
# (h) time targets (seconds): whole pipeline (sum of the stage processes, export
# included), and arap-global alone on kitten with a loose tolerance.
PIPE_TIME_TARGETS = {"fandisk": 3.0, "kitten": 15.0}
ARAP_ALONE = {"mesh": "kitten", "tolerance": 1e-4, "target": 3.0}
ALL_SECTIONS = ["a", "b", "c", "d", "e", "f", "g", "h", "i", "j"]


# --- small helpers -----------------------------------------------------------
def log(msg: str) -> None:
    print(f"[bench {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def fmt(x, nd=2, dash="–"):
    if x is None:
        return dash
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float) and (math.isnan(x) or math.isinf(x)):
        return str(x)
    return f"{x:.{nd}f}"


def fmt_t(x):
    """Seconds with sensible precision."""
    if x is None:
        return "–"
    if x < 0.1:
        return f"{x:.3f}"
    if x < 10:
        return f"{x:.2f}"
    return f"{x:.1f}"


def last_line(text: str, n: int = 160) -> str:
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    s = lines[-1] if lines else ""
    s = s.replace("|", "/")
    return s if len(s) <= n else s[: n - 1] + "…"


def err_line(text: str, n: int = 160) -> str:
    """The telling part of a failing process's stderr: its first `error` line
    (plus the last line when that adds something, e.g. a TOML parser's detail)."""
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    first = next((ln for ln in lines if ln.lower().startswith("error")), None)
    if first is None:
        return last_line(text, n)
    s = first if first == lines[-1] else f"{first} … {lines[-1]}"
    s = s.replace("|", "/")
    return s if len(s) <= n else s[: n - 1] + "…"


def arap_log(stderr: str) -> dict:
    """arap-global's summary line: iterations, converged, iterations to 1% of
    the final energy, energy; a field the line lacks is left out (shown as –)."""
    p = common.parse_arap_summary(stderr) or {}
    return {k: p[k] for k in ("iterations", "converged", "to_1pct", "energy") if p.get(k) is not None}


def toml_value(v) -> str | None:
    """A scalar (or list of scalars) as TOML; None for what this writer does not handle."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else ("-inf" if v == -math.inf else repr(v)))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        xs = [toml_value(x) for x in v]
        return None if any(x is None for x in xs) else "[" + ", ".join(xs) + "]"
    return None


def ratio_txt(a, b):
    """a / b as `1.25×`; `–` when undefined."""
    if a is None or b is None:
        return "–"
    if b == 0:
        return "∞" if a > 0 else "–"
    return f"{a / b:.2f}×"


def sci(x, nd=1):
    if x is None:
        return "–"
    return "0" if x == 0 else f"{x:.{nd}e}"


def g(x) -> str:
    """A tolerance as written by hand: 1e-8, 0.0001 -> 1e-4."""
    return re.sub(r"e([-+])0*(\d)", lambda m: "e" + ("-" if m.group(1) == "-" else "") + m.group(2), f"{x:.0e}") \
        if x and abs(x) < 1e-3 else f"{x:g}"


def ensure_gnu_time() -> str | None:
    """Path of GNU time, installing it if possible; None means: use os.wait4."""
    for cand in ("/usr/bin/time", shutil.which("gtime") or ""):
        if cand and os.path.exists(cand):
            try:
                r = subprocess.run([cand, "-f", "%e %M", "true"], capture_output=True, text=True)
                if r.returncode == 0:
                    return cand
            except OSError:
                pass
    if hasattr(os, "geteuid") and os.geteuid() == 0 and shutil.which("apt-get"):
        log("GNU time missing: apt-get install -y time")
        subprocess.run(["apt-get", "install", "-y", "time"], stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        if os.path.exists("/usr/bin/time"):
            return "/usr/bin/time"
    log("GNU time unavailable: peak memory from os.wait4 rusage (ru_maxrss)")
    return None


class Runner:
    """Runs one command at a time, measuring wall time and peak RSS."""

    def __init__(self, work: Path, gnu_time: str | None):
        self.work = work
        self.gnu_time = gnu_time
        self.n = 0

    def run(self, argv: list[str], timeout_s: int) -> dict:
        self.n += 1
        base = self.work / "logs" / f"{self.n:04d}"
        base.parent.mkdir(parents=True, exist_ok=True)
        out_p, err_p, time_p = (base.with_suffix(s) for s in (".out", ".err", ".time"))
        cmd = ["timeout", "--kill-after=10", str(timeout_s)] + argv
        if self.gnu_time:
            cmd = [self.gnu_time, "-f", "%e %M", "-o", str(time_p)] + cmd
        t0 = time.perf_counter()
        rss_kb = None
        try:
            with open(out_p, "wb") as fo, open(err_p, "wb") as fe:
                p = subprocess.Popen(cmd, stdout=fo, stderr=fe, stdin=subprocess.DEVNULL)
                _, status, ru = os.wait4(p.pid, 0)
                p.returncode = os.waitstatus_to_exitcode(status)
            rc = p.returncode
            if not self.gnu_time:
                rss_kb = int(ru.ru_maxrss)  # KiB on Linux
        except OSError as e:
            err_p.write_text(f"could not start: {e}\n")
            rc = 127
        wall = time.perf_counter() - t0
        if self.gnu_time:
            for ln in reversed(read_text(time_p).splitlines()):
                m = re.fullmatch(r"\s*([0-9.]+)\s+([0-9]+)\s*", ln)
                if m:
                    rss_kb = int(m.group(2))
                    break
        stderr = read_text(err_p)
        return {"rc": rc, "wall": wall, "rss_kb": rss_kb, "stderr": stderr,
                "timeout": rc == 124, "cmd": " ".join(argv), "stdout_path": out_p}


# --- the pipeline ------------------------------------------------------------
class Bench:
    def __init__(self, args):
        self.args = args
        self.meshes_root = Path(args.meshes)
        self.index = common.load_index(self.meshes_root)
        self.work = Path(args.work)
        if self.work.exists():
            shutil.rmtree(self.work)
        (self.work / "bin").mkdir(parents=True)
        # Snapshot the binaries so a rebuild during the run cannot mix versions.
        src = Path(args.bin)
        if not src.is_absolute():
            src = REPO / src
        self.bin = self.work / "bin"
        self.bin_digest = {}
        for b in STAGE_BINS:
            shutil.copy2(src / b, self.bin / b)
            self.bin_digest[b] = hashlib.sha256((self.bin / b).read_bytes()).hexdigest()[:16]
        self.missing_bins = []
        for b in PIPE_BINS:
            if (src / b).exists():
                shutil.copy2(src / b, self.bin / b)
                self.bin_digest[b] = hashlib.sha256((self.bin / b).read_bytes()).hexdigest()[:16]
            else:
                self.missing_bins.append(b)
                log(f"{b} not found in {src}: its pipeline stages will be recorded as failures")
        # Snapshot the Makefile's configs for the pipeline sections (e)-(h).
        (self.work / "config").mkdir()
        self.pipe_cfg, self.pipe_cfg_digest = {}, {}
        for stage, rel in PIPE_CONFIGS.items():
            dst = self.work / "config" / Path(rel).name
            if (REPO / rel).exists():
                shutil.copy2(REPO / rel, dst)
                self.pipe_cfg_digest[rel] = hashlib.sha256(dst.read_bytes()).hexdigest()[:16]
            else:
                log(f"{rel} missing: the {stage} stage will fail")
            self.pipe_cfg[stage] = dst
        self.runner = Runner(self.work, ensure_gnu_time())
        self.config = ["--config", str(Path(args.config).resolve())] if args.config else []
        self.results: dict = {}
        self.pipes: dict = {}   # (e)-(g): chains up to field.art, by key
        self.param: dict = {}   # (e) final parametrizations, by mesh
        self.init: dict = {}    # (f)
        self.ext: dict = {}     # (g), by (label, "imported" | "ours")
        self.timed: dict = {}   # (h) whole-pipeline runs, by mesh
        self.arap_alone: dict = {}  # (h) arap-global alone
        self.folds: dict = {}   # (i) config/arap-global-unguarded.toml, by mesh
        self.degenerate: dict = {}  # (j) mollification, by mesh
        self.sections = set(x.strip() for x in args.sections.split(",") if x.strip())

    # -- per-mesh helpers
    def meta(self, name):
        m = self.index.get(name)
        if m is None:
            return {"name": name, "F": None, "genus": None, "boundary_loops": None, "file": None}
        return m

    def mesh_dir(self, name):
        d = self.work / name
        d.mkdir(exist_ok=True)
        return d

    def inspect(self, art: Path) -> dict | None:
        return self.inspect_err(art)[0]

    def prepare(self, name) -> dict:
        """mesh-io and discrete-geometry, `runs` times each (median time)."""
        rec = self.results.setdefault(name, {})
        if "prep" in rec:
            return rec["prep"]
        m = self.meta(name)
        d = self.mesh_dir(name)
        prep = {"ok": False, "import": [], "geometry": []}
        rec["prep"] = prep
        if m.get("file") is None or not (self.meshes_root / m["file"]).exists():
            prep["error"] = "mesh file not found"
            return prep
        obj = self.meshes_root / m["file"]
        log(f"{name}: mesh-io, discrete-geometry")
        for _ in range(self.args.runs):
            r = self.runner.run([str(self.bin / "mesh-io"), "import", str(obj), "-o",
                                 str(d / "mesh.art")], self.args.timeout)
            prep["import"].append(r)
            if r["rc"] != 0:
                prep["error"] = f"mesh-io rc={r['rc']}: {last_line(r['stderr'])}"
                return prep
        for _ in range(self.args.runs):
            r = self.runner.run([str(self.bin / "discrete-geometry"), "--mesh", str(d / "mesh.art"),
                                 "-o", str(d / "geometry.art")], self.args.timeout)
            prep["geometry"].append(r)
            if r["rc"] != 0:
                prep["error"] = f"discrete-geometry rc={r['rc']}: {last_line(r['stderr'])}"
                return prep
        prep["ok"] = True
        return prep

    def flatten_once(self, name, mode: str, timeout_s: int) -> dict:
        d = self.mesh_dir(name)
        out = d / f"cand-{mode}.art"
        stats = d / f"stats-{mode}.json"
        for p in (out, stats):
            if p.exists():
                p.unlink()
        argv = [str(self.bin / "cone-flatten"), "--mesh", str(d / "mesh.art"), "--geometry",
                str(d / "geometry.art"), "-o", str(out), "--stats", str(stats)] + self.config
        if mode == "naive":
            argv += ["--solver", "naive"]
        elif mode == "literal":
            argv += ["--literal"]
        r = self.runner.run(argv, timeout_s)
        res = {"rc": r["rc"], "wall": r["wall"], "rss_kb": r["rss_kb"], "timeout": r["timeout"],
               "ok": r["rc"] == 0, "error": None}
        if r["rc"] != 0:
            res["error"] = ("timeout" if r["timeout"] else f"rc={r['rc']}") + ": " + last_line(r["stderr"])
            m = re.search(r"threshold reached ([0-9.]+) rad", r["stderr"])
            res["runaway"] = "runaway" in r["stderr"]
            res["runaway_eps"] = float(m.group(1)) if m else None
            return res
        try:
            st = json.loads(stats.read_text())
            res["seconds"] = float(st.get("seconds"))
            res["solves"] = st.get("solves")
            steps = st.get("step_seconds") or []
            res["solve_median_ms"] = 1e3 * statistics.median(steps) if steps else None
        except (OSError, ValueError, TypeError):
            res["seconds"] = None
        j = self.inspect(out)
        if j is None:
            res["ok"] = False
            res["error"] = "incflat-inspect could not read the CAND artifact"
            return res
        s = j.get("summary", {})
        c = s.get("candidates", {})
        comps = s.get("components", [])
        res.update({
            "cand": c.get("count"), "pos": c.get("positive"), "neg": c.get("negative"),
            "max_k": c.get("max_abs_curvature"),
            "eps": max((x.get("final_eps", 0.0) for x in comps), default=None),
            "steps": sum(x.get("steps", 0) for x in comps),
            "solves_total": s.get("solves"),
            "stop": ",".join(sorted({str(x.get("stop")) for x in comps})),
            "components": len(comps),
        })
        if res.get("solves") is None:
            res["solves"] = res["solves_total"]
        return res

    def flatten(self, name, mode: str) -> dict:
        """Repeated runs of one mode; returns the summary with median time."""
        rec = self.results.setdefault(name, {})
        if mode in rec:
            return rec[mode]
        prep = self.prepare(name)
        if not prep["ok"]:
            rec[mode] = {"ok": False, "error": prep.get("error"), "runs": []}
            return rec[mode]
        if mode == "literal":
            nruns, timeout_s = 1, self.args.literal_timeout
        else:
            nruns, timeout_s = self.args.runs, self.args.timeout
        runs = []
        note = ""
        for i in range(nruns):
            log(f"{name}: cone-flatten {mode} run {i + 1}/{nruns}")
            r = self.flatten_once(name, mode, timeout_s)
            runs.append(r)
            if not r["ok"]:
                break
            if mode == "naive" and i == 0 and (r.get("seconds") or 0) > NAIVE_SLOW_S and nruns > 1:
                note = f"1 run (first run > {NAIVE_SLOW_S:.0f} s)"
                break
        first = runs[0]
        summ = dict(first)
        summ["runs"] = runs
        summ["nruns"] = len(runs)
        summ["note"] = note
        if all(r["ok"] for r in runs):
            summ["seconds"] = median([r.get("seconds") for r in runs])
            summ["wall"] = median([r["wall"] for r in runs])
            summ["rss_kb"] = max((r["rss_kb"] for r in runs if r["rss_kb"] is not None), default=None)
            # the results must not change between repeats
            keys = ("cand", "pos", "neg", "steps", "solves")
            if any(tuple(r.get(k) for k in keys) != tuple(first.get(k) for k in keys) for r in runs):
                summ["note"] = (summ["note"] + "; " if summ["note"] else "") + "results differ between runs"
        else:
            bad = next(r for r in runs if not r["ok"])
            summ.update({k: bad.get(k) for k in ("ok", "error", "runaway", "runaway_eps", "timeout", "rc")})
            summ["wall"] = bad["wall"]
        rec[mode] = summ
        return summ

    ROUND_MODES = (("greedy", "the paper's greedy rounding alone"),
                   ("default", "config/cone-round.toml as is (cone relocation on)"),
                   ("naive", "the naive solver, greedy rounding alone"))

    def round_cfg(self, mode: str) -> Path:
        """The cone-round config of one (d) run: `default` is the snapshot of
        config/cone-round.toml as is (what the pipeline runs: greedy rounding, then
        cone relocation); `greedy` is it with `relocate = false` (the paper's
        rounding alone); `naive` also with `solver = "naive"`."""
        if mode == "default":
            return self.pipe_cfg["cone-round"]
        over = {"relocate": False}
        if mode == "naive":
            over = {"solver": "naive", "relocate": False}
        return self.derived_cfg("cone-round", f"round-{mode}.toml", **over)

    @staticmethod
    def parse_relocation(stderr: str) -> dict | None:
        """cone-round's relocation lines (one per component), summed over the
        components: moves, sweeps, energy-form columns, energy before / after."""
        pat = (r"component (\d+): relocation: (\d+) moves? in (\d+) sweeps? \((\d+) columns?[^)]*\), "
               r"energy ([-+0-9.eE]+) -> ([-+0-9.eE]+)")
        comps = [m.groups() for m in re.finditer(pat, stderr)]
        if not comps:
            return None
        return {"components": len(comps), "moves": sum(int(c[1]) for c in comps),
                "sweeps": sum(int(c[2]) for c in comps), "columns": sum(int(c[3]) for c in comps),
                "energy_before": sum(float(c[4]) for c in comps), "energy_after": sum(float(c[5]) for c in comps)}

    def round_cones(self, name) -> dict:
        """cone-round round on the incremental CAND artifact: median of `runs`
        of the paper's greedy rounding (config/cone-round.toml with `relocate =
        false`), median of `runs` of the default (config/cone-round.toml as is:
        greedy rounding, then cone relocation), and one naive run (greedy rounding
        alone) for the naive / incremental ratio."""
        rec = self.results.setdefault(name, {})
        flat = self.flatten(name, "incremental")
        d = self.mesh_dir(name)
        out = {"ok": False, "runs": [], "notes": []}
        rec["round"] = out
        if not flat.get("ok"):
            out["error"] = "flattening failed"
            return out
        reloc = []
        for mode, n in (("greedy", self.args.runs), ("default", self.args.runs), ("naive", 1)):
            for i in range(n):
                log(f"{name}: cone-round {mode} run {i + 1}/{n}")
                art = d / f"cones-{mode}.art"
                argv = [str(self.bin / "cone-round"), "round", "--mesh", str(d / "mesh.art"), "--geometry",
                        str(d / "geometry.art"), "--candidates", str(d / "cand-incremental.art"), "-o", str(art),
                        "--config", str(self.round_cfg(mode))]
                r = self.runner.run(argv, self.args.timeout)
                out["runs"].append({"mode": mode, "wall": r["wall"], "rc": r["rc"]})
                if r["rc"] != 0:
                    out["error"] = f"{mode}: rc={r['rc']}: {last_line(r['stderr'])}"
                    return out
                rl = self.parse_relocation(r["stderr"])
                if mode == "default":
                    reloc.append(rl)
                elif rl is not None:
                    out["notes"].append(f"{mode} run relocated cones")
        walls = lambda mode: median([r["wall"] for r in out["runs"] if r["mode"] == mode])  # noqa: E731
        for mode in ("greedy", "default"):
            s = (self.inspect(d / f"cones-{mode}.art") or {}).get("summary", {})
            c = s.get("cones", {})
            out[mode] = {"cones": c.get("count"), "by_k": c.get("by_k", {}), "wall": walls(mode)}
        out["naive_wall"] = walls("naive")
        out["relocation"] = reloc[0] if reloc else None
        if reloc and reloc[0] is None:
            out["notes"].append("no relocation line in the default run's stderr")
        if any(x != reloc[0] for x in reloc[1:]):
            out["notes"].append("relocation differs between runs")
        g_, d_ = out["greedy"], out["default"]
        if (g_["cones"], g_["by_k"]) != (d_["cones"], d_["by_k"]):
            out["notes"].append(f"default: {d_['cones']} cones ("
                                + ", ".join(f"{k}: {v}" for k, v in sorted(d_["by_k"].items(), key=lambda kv: int(kv[0])))
                                + ")")
        out["ok"] = True
        return out

    def report_rounding(self) -> list[str]:
        L = ["## (d) Rounding (cone-round)", "",
             "`cone-round round` on the safeguarded candidates of (b), whole-process wall time. **Greedy**: the "
             "paper's greedy rounding alone (config/cone-round.toml with `relocate = false`), median of "
             f"{self.args.runs} runs (incremental solver), and the naive solver once (also `relocate = false`); "
             "cones by index k of the greedy rounding; the paper's T_rnd and N_final (Table 1). Targets (on the "
             "greedy rounding): fandisk <= 0.5 s, elephant and bunny_closed <= 3 s, every cone k = +-1, and on "
             "fandisk / elephant a cone count between the paper's and twice it. **Default**: config/cone-round.toml "
             f"as is, as the pipeline runs it, median of {self.args.runs} runs: after the greedy rounding, cone "
             "relocation (crates/cone-round/src/relocate.rs; **not in the paper**) moves cones to neighbouring "
             "vertices while that lowers the rounding energy sum A phi^2; moves and sweeps, and that energy before "
             "-> after relocation, from cone-round's stderr (summed over components); default / greedy = the "
             "time ratio. No target for the default; the effect of relocation on distortion shows in the "
             "pipeline section (e), which runs config/cone-round.toml as is.", "",
             "| mesh | F | greedy cones | greedy by k | greedy wall s | naive wall s | naive / greedy | "
             "paper T_rnd s | paper N_final | target s (greedy) | meets | default wall s | default / greedy | "
             "relocation moves (sweeps) | energy before -> after | notes |",
             "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---|---|"]
        for n in getattr(self, "rounding", []):
            r = self.results.get(n, {}).get("round", {})
            m = self.meta(n)
            p = PAPER.get(n, {})
            if not r.get("ok"):
                L.append(self.fail_row([n, m.get("F")], 16, r.get("error"), 10))
                continue
            gr, de = r["greedy"], r["default"]
            byk = ", ".join(f"{k}: {v}" for k, v in sorted(gr["by_k"].items(), key=lambda kv: int(kv[0])))
            ok = gr["wall"] <= ROUND_TARGETS.get(n, float("inf")) and all(abs(int(k)) == 1 for k in gr["by_k"])
            if "cones" in p:
                ok = ok and p["cones"] <= (gr["cones"] or 0) <= 2 * p["cones"]
            ratio = r["naive_wall"] / gr["wall"] if gr["wall"] else None
            rl = r.get("relocation")
            notes = list(r.get("notes") or [])
            if rl and rl["components"] > 1:
                notes.append(f"relocation summed over {rl['components']} components")
            mv = f"{rl['moves']} ({rl['sweeps']})" if rl else "–"
            en = f"{sci(rl['energy_before'], 3)} -> {sci(rl['energy_after'], 3)}" if rl else "–"
            L.append(f"| {n} | {m.get('F')} | {gr['cones']} | {byk} | {fmt(gr['wall'])} | {fmt(r['naive_wall'])} | "
                     f"{fmt(ratio, 1)}× | {fmt(p.get('t_rnd'))} | {p.get('cones', '–')} | "
                     f"{fmt(ROUND_TARGETS.get(n))} | {'✓' if ok else '✗'} | {fmt(de['wall'])} | "
                     f"{ratio_txt(de['wall'], gr['wall'])} | {mv} | {en} | {cell('; '.join(notes))} |")
        L.append("")
        return L

    # -- the complete pipeline: sections (e)-(h) --------------------------------
    def inspect_err(self, art: Path):
        """incflat-inspect --json: (parsed JSON, None) or (None, the error line)."""
        return common.inspect_json(self.bin / "incflat-inspect", art, timeout=None)

    def mesh_file(self, name) -> Path | None:
        f = self.meta(name).get("file")
        return self.meshes_root / f if f else None

    def run_stage(self, label: str, argv: list[str]) -> dict:
        r = self.runner.run(argv, self.args.timeout)
        res = {"label": label, "rc": r["rc"], "wall": r["wall"], "rss_kb": r["rss_kb"], "ok": r["rc"] == 0,
               "stderr": r["stderr"], "stdout_path": r["stdout_path"], "error": None}
        if r["rc"] != 0:
            res["error"] = f"{label} " + ("timeout" if r["timeout"] else f"rc={r['rc']}") + ": " + err_line(r["stderr"])
        return res

    def arap_argv(self, d: Path, cfg: Path, out: Path) -> list[str]:
        return [str(self.bin / "arap-global"), "--mesh", str(d / "mesh.art"), "--cones", str(d / "cones.art"),
                "--field", str(d / "field.art"), "--config", str(cfg), "--output", str(out)]

    def chain(self, d: Path, src: Path, cones_file: Path | None = None, glb: bool = False) -> list:
        """The Makefile's command lines, as (label, argv) per stage process, in order."""
        b = lambda x: str(self.bin / x)  # noqa: E731
        a = lambda x: str(d / x)  # noqa: E731
        cfg = {k: str(v) for k, v in self.pipe_cfg.items()}
        st = [("mesh-io import", [b("mesh-io"), "import", str(src), "--output", a("mesh.art")]),
              ("discrete-geometry", [b("discrete-geometry"), "--mesh", a("mesh.art"), "--output", a("geometry.art")])]
        if cones_file is None:
            st.append(("cone-flatten", [b("cone-flatten"), "--mesh", a("mesh.art"), "--geometry", a("geometry.art"),
                                        "--config", cfg["cone-flatten"], "--stats", a("candidates.stats.json"),
                                        "--output", a("candidates.art")]))
            st.append(("cone-round round", [b("cone-round"), "round", "--mesh", a("mesh.art"), "--geometry",
                                            a("geometry.art"), "--candidates", a("candidates.art"), "--config",
                                            cfg["cone-round"], "--output", a("cones.art")]))
        else:
            st.append(("cone-round import", [b("cone-round"), "import", "--mesh", a("mesh.art"), "--geometry",
                                             a("geometry.art"), "--cones", str(cones_file), "--config",
                                             cfg["cone-round"], "--output", a("cones.art")]))
        st.append(("cross-field", [b("cross-field"), "--mesh", a("mesh.art"), "--geometry", a("geometry.art"),
                                   "--cones", a("cones.art"), "--output", a("field.art")]))
        st.append(("arap-global", self.arap_argv(d, self.pipe_cfg["arap-global"], d / "param.art")))
        st.append(("export obj", [b("mesh-io"), "export", "--mesh", a("mesh.art"), "--param", a("param.art"),
                                  "--obj", a("param.obj")]))
        if glb:  # the Makefile's `run` target writes the GLB in a second export process
            st.append(("export glb", [b("mesh-io"), "export", "--mesh", a("mesh.art"), "--param", a("param.art"),
                                      "--glb", a("param.glb")]))
        return st

    def pipe(self, key: str, src: Path | None, cones_file: Path | None = None) -> dict:
        """mesh-io import .. cross-field once (Makefile command lines); the
        artifacts feed the arap-global runs of (e), (f) and (g). Cached by key."""
        if key in self.pipes:
            return self.pipes[key]
        d = self.work / "pipe" / key
        d.mkdir(parents=True, exist_ok=True)
        res = {"ok": False, "dir": d, "error": None, "stages": {}, "cones": None}
        self.pipes[key] = res
        if src is None or not Path(src).exists():
            res["error"] = f"mesh file not found: {src}"
            return res
        if cones_file is not None and not Path(cones_file).exists():
            res["error"] = f"cone file not found: {cones_file}"
            return res
        log(f"{key}: pipeline up to cross-field")
        for label, argv in self.chain(d, Path(src), cones_file):
            if label == "arap-global":
                break
            r = self.run_stage(label, argv)
            res["stages"][label] = {k: r[k] for k in ("wall", "rss_kb", "rc")}
            if not r["ok"]:
                res["error"] = r["error"]
                return res
        j = self.inspect(d / "cones.art")
        res["cones"] = ((j or {}).get("summary", {}).get("cones") or {}).get("count")
        res["ok"] = True
        return res

    def arap(self, pipe: dict, cfg: Path, out_name: str, runs: int, label: str) -> dict:
        """arap-global on a pipe's artifacts, `runs` times (median wall, max RSS);
        the PARM summary (incflat-inspect) and the stderr summary line of the first run."""
        res = {"ok": False, "error": None, "walls": [], "rss_kb": None, "note": ""}
        if not pipe["ok"]:
            res["error"] = pipe["error"]
            return res
        d = pipe["dir"]
        out = d / out_name
        res["param"] = out
        first = None
        for i in range(runs):
            log(f"{label}: arap-global run {i + 1}/{runs}")
            if out.exists():
                out.unlink()
            r = self.run_stage("arap-global", self.arap_argv(d, cfg, out))
            if not r["ok"]:
                res["error"] = r["error"]
                return res
            res["walls"].append(r["wall"])
            if r["rss_kb"] is not None:
                res["rss_kb"] = max(res["rss_kb"] or 0, r["rss_kb"])
            j, ierr = self.inspect_err(out)
            if j is None:
                cur = common.parm_summary_from_stderr(r["stderr"])
                if cur is None:
                    res["error"] = f"incflat-inspect could not read the PARM artifact: {ierr}"
                    return res
                res["from_stderr"] = True
                msg = f"PARM summary from arap-global's stderr (rounded): incflat-inspect failed: {ierr}"
                if msg not in res["note"]:
                    res["note"] = (res["note"] + "; " if res["note"] else "") + msg
            else:
                s = j.get("summary", {})
                cur = {"arap": s.get("arap") or {}, "distortion": s.get("distortion") or {},
                       "seams": s.get("seams") or {}, "faces": s.get("faces")}
            cur["log"] = arap_log(r["stderr"])
            if first is None:
                first = cur
            elif (cur["arap"].get("iterations"), cur["arap"].get("energy"), cur["distortion"].get("mean")) != \
                    (first["arap"].get("iterations"), first["arap"].get("energy"), first["distortion"].get("mean")) \
                    and "results differ between runs" not in res["note"]:
                res["note"] = (res["note"] + "; " if res["note"] else "") + "results differ between runs"
        res.update(first)
        res["wall"] = median(res["walls"])
        res["ok"] = True
        return res

    def evaluate(self, obj: Path, input_obj: Path) -> dict:
        """The independent evaluator (evalparam.py --json --input, seam tolerance SEAM_TOL)."""
        ev = Path(self.args.evaluator)
        if not ev.exists():
            return {"ok": False, "error": f"evaluator not found: {ev}"}
        r = self.runner.run([sys.executable, str(ev), str(obj), "--input", str(input_obj), "--json",
                             "--seam-tol", repr(SEAM_TOL)], self.args.timeout)
        try:
            j = json.loads(read_text(r["stdout_path"]))
        except ValueError:
            j = None
        if r["rc"] != 0 or not isinstance(j, dict) or "error" in j:
            msg = j.get("error") if isinstance(j, dict) else None
            txt = last_line(str(msg)) if msg else err_line(r["stderr"])
            return {"ok": False, "error": f"evaluator rc={r['rc']}: {txt}"}
        seams, cones = j.get("seams") or {}, j.get("cones") or {}
        raw = (j.get("distortion") or {}).get("raw") or {}
        iso = raw.get("isometric") or {}
        return {"ok": True, "seamless_flag": seams.get("seamless"), "angle_dev": seams.get("angle_deviation_max"),
                "ratio_dev": seams.get("length_ratio_deviation_max"),
                "translation_dev_rel": (seams.get("chains") or {}).get("translation_deviation_max_rel"),
                "seam_edges": seams.get("seam_edges"), "cones": cones.get("cones"),
                "cone_dev": cones.get("cone_deviation_max"), "mean": iso.get("mean"),
                "area_weighted": iso.get("area_weighted_mean"), "flipped": raw.get("flipped"),
                "degenerate": raw.get("degenerate"), "gb_residual": cones.get("gauss_bonnet_residual"),
                "warnings": len(j.get("warnings") or [])}

    @staticmethod
    def seamless(ev: dict) -> bool:
        """Seamless to SEAM_TOL: the evaluator's verdict at that tolerance, and
        its max angle and length-ratio deviations (none without seam edges)."""
        if not ev or not ev.get("ok"):
            return False
        devs_ok = all(x is None or x <= SEAM_TOL for x in (ev.get("angle_dev"), ev.get("ratio_dev")))
        if (ev.get("seam_edges") or 0) > 0 and (ev.get("angle_dev") is None or ev.get("ratio_dev") is None):
            devs_ok = False
        return bool(ev.get("seamless_flag")) and devs_ok

    def export_eval(self, d: Path, param: Path, input_obj: Path | None, input_err: str | None = None) -> dict:
        obj = param.with_suffix(".obj")
        r = self.run_stage("export obj", [str(self.bin / "mesh-io"), "export", "--mesh", str(d / "mesh.art"),
                                          "--param", str(param), "--obj", str(obj)])
        if not r["ok"]:
            return {"ok": False, "error": r["error"]}
        if input_obj is None:
            return {"ok": False, "error": input_err or "no OBJ input for the evaluator"}
        return self.evaluate(obj, input_obj)

    def final_param(self, name: str) -> dict:
        """(e): the Makefile chain, arap-global `runs` times, export, evaluator."""
        if name in self.param:
            return self.param[name]
        src = self.mesh_file(name)
        pipe = self.pipe(name, src)
        res = self.arap(pipe, self.pipe_cfg["arap-global"], "param.art", self.args.runs, name)
        self.param[name] = res
        if res["ok"]:
            log(f"{name}: export, evaluator")
            res["eval"] = self.export_eval(pipe["dir"], res["param"],
                                           *common.obj_for_evaluator(src, pipe["dir"] / "input.obj"))
        return res

    def derived_cfg(self, stage: str, file_name: str, **over) -> Path:
        """The Makefile's config of `stage` (snapshot) with some fields overridden,
        so that fields added to config/<stage>.toml later carry over."""
        path = self.work / "config" / file_name
        if path.exists():
            return path
        base = {}
        try:
            import tomllib
            base = tomllib.loads(read_text(self.pipe_cfg[stage]))
        except (ImportError, ValueError) as e:
            log(f"could not read {self.pipe_cfg[stage]} ({e}): {file_name} has only the overridden fields")
        base.update(over)
        lines = [f"# {PIPE_CONFIGS[stage]} with {', '.join(over)} overridden (tools/bench/bench.py)"]
        for k, v in base.items():
            t = toml_value(v)
            if t is None:
                log(f"{file_name}: field {k} not copied (not a scalar)")
                continue
            lines.append(f"{k} = {t}")
        path.write_text("\n".join(lines) + "\n")
        return path

    def derived_arap_cfg(self, file_name: str, **over) -> Path:
        """The Makefile's arap-global config (snapshot) with some fields overridden."""
        return self.derived_cfg("arap-global", file_name, **over)

    def init_compare(self, name: str) -> dict:
        """(f): arap-global from the cross-field and from the LSCM start, tight tolerance, one run each."""
        pipe = self.pipe(name, self.mesh_file(name))
        out = {"cones": pipe.get("cones")}
        for init in ("cross-field", "lscm"):
            # The paper's comparison is of local-global iterations.
            cfg = self.derived_arap_cfg(f"arap-{init}-tight.toml", init=init, tolerance=INIT_TOL,
                                        max_iterations=INIT_MAX_IT, method="local-global")
            out[init] = self.arap(pipe, cfg, f"param-{init}-tight.art", 1, f"{name} (init {init})")
        self.init[name] = out
        return out

    def external(self) -> None:
        """(g): each external cone set imported, and our own cones, on the same mesh file."""
        root = Path(self.args.external_cones)
        for label, mesh, cones in EXTERNAL_CONES:
            src = root / mesh
            # the evaluator reads OBJ only: OFF converted, same vertex and face order
            inp, inp_err = common.obj_for_evaluator(src, self.work / "ext" / (src.stem + ".obj"))
            for mode, cf in (("imported", root / cones), ("ours", None)):
                key = f"ext-{label}-{mode}"
                pipe = self.pipe(key, src, cf)
                res = self.arap(pipe, self.pipe_cfg["arap-global"], "param.art", 1, key)
                res["cones"] = pipe.get("cones")
                if res["ok"]:
                    res["eval"] = self.export_eval(pipe["dir"], res["param"], inp, inp_err)
                self.ext[(label, mode)] = res

    def timed_pipeline(self, name: str) -> dict:
        """(h): the whole Makefile chain (both exports), fresh, `runs` times."""
        src = self.mesh_file(name)
        d = self.work / "timed" / name
        res = {"ok": False, "runs": [], "error": None, "dir": d}
        self.timed[name] = res
        if src is None or not src.exists():
            res["error"] = f"mesh file not found: {src}"
            return res
        for i in range(self.args.runs):
            shutil.rmtree(d, ignore_errors=True)
            d.mkdir(parents=True)
            log(f"{name}: whole pipeline run {i + 1}/{self.args.runs}")
            stages = []
            for label, argv in self.chain(d, src, glb=True):
                r = self.run_stage(label, argv)
                stages.append({"label": label, "wall": r["wall"], "rss_kb": r["rss_kb"]})
                if not r["ok"]:
                    res["error"] = (f"run {i + 1}: " if i else "") + r["error"]
                    return res
            res["runs"].append(stages)
            # Machine-speed reference: the flattening's numeric KKT factorizations
            # (faer's supernodal LDL^T of one fixed matrix per mesh, same flops in
            # every run and with every change of ours that keeps the pattern).
            try:
                st = json.loads((d / "candidates.stats.json").read_text())
                res.setdefault("t_factor", []).extend(
                    s["t_factor"] for s in st.get("steps", [])
                    if s.get("refactored") in ("Initial", "BorderCap", "CostModel", "NotSuperset", "Cancellation"))
            except (OSError, ValueError, KeyError, TypeError):
                pass
        totals = [sum(s["wall"] for s in run) for run in res["runs"]]
        res.update({"ok": True, "total": median(totals), "min": min(totals), "max": max(totals),
                    "rss_kb": max((s["rss_kb"] or 0 for run in res["runs"] for s in run), default=None) or None,
                    "stage": {s["label"]: median([run[k]["wall"] for run in res["runs"]])
                              for k, s in enumerate(res["runs"][0])}})
        return res

    def arap_alone_run(self) -> dict:
        """(h): arap-global alone with a loose tolerance, on the artifacts of (h)'s
        last pipeline run (or of a fresh chain up to cross-field)."""
        n = ARAP_ALONE["mesh"]
        t = self.timed.get(n)
        if t and t.get("ok"):
            pipe = {"ok": True, "dir": t["dir"], "error": None}
        else:
            pipe = self.pipe(n, self.mesh_file(n))
        cfg = self.derived_arap_cfg("arap-loose.toml", tolerance=ARAP_ALONE["tolerance"])
        self.arap_alone = self.arap(pipe, cfg, "param-loose.art", self.args.runs,
                                    f"{n} (arap-global alone, tolerance {g(ARAP_ALONE['tolerance'])})")
        return self.arap_alone

    def unguarded(self, name: str) -> dict:
        """(i): arap-global with config/arap-global-unguarded.toml on (e)'s
        artifacts, `runs` times (side by side with (e)'s default runs), export
        and evaluator."""
        pipe = self.pipe(name, self.mesh_file(name))
        res = self.arap(pipe, self.pipe_cfg["arap-global-unguarded"], "param-unguarded.art", self.args.runs,
                        f"{name} (unguarded config)")
        if res["ok"]:
            res["eval"] = self.export_eval(pipe["dir"], res["param"],
                                           *common.obj_for_evaluator(self.mesh_file(name), pipe["dir"] / "input.obj"))
        self.folds[name] = res
        return res

    def mollification(self, name: str) -> dict:
        """(j): what discrete-geometry says about the mollified metric (its
        provenance diagnostics), mesh-io's zero-area faces, and for the meshes
        not in (e) the default parametrization with the evaluator."""
        src = self.mesh_file(name)
        pipe = self.pipe(name, src)
        res = {"ok": pipe["ok"], "error": pipe.get("error"), "diag": None, "zero_area": 0}
        if not pipe["ok"]:
            self.degenerate[name] = res
            return res
        g = self.inspect(pipe["dir"] / "geometry.art") or {}
        for d in (g.get("provenance") or {}).get("diagnostics") or []:
            if str(d).startswith("mollified"):
                res["diag"] = str(d)
        m = self.inspect(pipe["dir"] / "mesh.art") or {}
        for f in (m.get("summary") or {}).get("findings") or []:
            if f.get("code") == "zero-area-faces":
                res["zero_area"] = f.get("count")
        if name not in self.param:
            self.final_param(name)
        res["param"] = self.param.get(name)
        self.degenerate[name] = res
        return res

    def pipeline_dump(self) -> dict:
        strip = lambda r: {k: v for k, v in (r or {}).items() if k not in ("stderr",)}  # noqa: E731
        return {"param": self.param, "init": self.init,
                "external": {f"{a}/{b}": strip(r) for (a, b), r in self.ext.items()},
                "timed": self.timed, "arap_alone": self.arap_alone,
                "folds": {k: strip(v) for k, v in self.folds.items()},
                "degenerate": self.degenerate,
                "pipes": {k: strip(v) for k, v in self.pipes.items()}}

    # -- the whole run
    def run(self):
        only = set(self.args.only.split(",")) if self.args.only else None
        sec = self.sections
        sel = lambda names, x: [n for n in names if x in sec and (only is None or n in only)]  # noqa: E731
        by_f = lambda names: sorted(names, key=lambda n: (self.meta(n).get("F") or 0, n))  # noqa: E731
        self.timing = sel(TIMING_MESHES, "a")
        self.quality = sel(CLOSED_MESHES + BOUNDARY_MESHES, "b")
        self.scaling = by_f(sel(SCALING_MESHES, "c"))
        self.rounding = sel(ROUND_MESHES, "d")
        # (e) every clean shared mesh; (f) three meshes, or the --only selection; (h) two.
        clean = common.clean_meshes(self.index, with_big=self.args.with_igea)
        # (e)'s meshes whether or not (e) runs: (i) runs on them too.
        pipe_meshes = by_f([n for n in clean if only is None or n in only])
        self.param_meshes = list(pipe_meshes) if "e" in sec else []
        if "f" not in sec:
            self.init_meshes = []
        elif only is None:
            self.init_meshes = list(INIT_MESHES)
        else:
            self.init_meshes = by_f([n for n in only if n in self.index])
        self.timed_meshes = sel(list(PIPE_TIME_TARGETS), "h")
        self.arap_alone_on = "h" in sec and (only is None or ARAP_ALONE["mesh"] in only)
        allm = sorted(set(self.timing + self.quality + self.scaling),
                      key=lambda n: (self.meta(n).get("F") or 0, n))
        self.naive_meshes = [n for n in allm if n in set(self.timing + self.scaling)
                             and (self.meta(n).get("F") or 0) <= NAIVE_MAX_FACES and not self.args.no_naive]
        t0 = time.perf_counter()
        self.started = _dt.datetime.now(_dt.timezone.utc)
        self.load_start = os.getloadavg()
        self.git = self.git_state()  # at start: the binaries were built from this tree
        # Sequential: small meshes first, one command at a time.
        for n in allm:
            self.flatten(n, "incremental")
        for n in allm:
            if n in self.naive_meshes:
                self.flatten(n, "naive")
        for n in self.rounding:
            self.round_cones(n)
        for n in allm:
            if n in self.quality and not self.args.no_literal:
                self.flatten(n, "literal")
        # The complete pipeline. (e)'s chains (up to cross-field) feed (f).
        for n in self.param_meshes:
            self.final_param(n)
        for n in self.init_meshes:
            self.init_compare(n)
        if "g" in sec:
            self.external()
        for n in self.timed_meshes:
            self.timed_pipeline(n)
        if self.arap_alone_on:
            self.arap_alone_run()
        # (i): every (e) mesh, with the default config (= (e)'s runs, run here
        # only when (e) is not among --sections) and with the unguarded one.
        self.fold_meshes = list(pipe_meshes) if "i" in sec else []
        for n in self.fold_meshes:
            self.final_param(n)
            self.unguarded(n)
        # (j): every (e) mesh (their geometry.art exists already) and the extras.
        if "j" in sec:
            extra = [n for n in DEGENERATE_EXTRA if n in self.index and (only is None or n in only)]
            for n in list(self.param_meshes) + extra:
                self.mollification(n)
        self.load_end = os.getloadavg()
        self.elapsed = time.perf_counter() - t0
        raw = self.work / "results.json"
        raw.write_text(json.dumps(self.results, indent=1, default=str))
        (self.work / "pipeline.json").write_text(json.dumps(self.pipeline_dump(), indent=1, default=str))
        log(f"raw results: {raw}, {self.work / 'pipeline.json'}")

    @staticmethod
    def git_state():
        g_ = common.git_state(full=True)
        return g_["head"] or "unknown", bool(g_["dirty"])

    # --- report --------------------------------------------------------------
    def machine(self) -> list[str]:
        cpu = "unknown"
        for ln in read_text(Path("/proc/cpuinfo")).splitlines():
            if ln.startswith("model name"):
                cpu = ln.split(":", 1)[1].strip()
                break
        mem = "unknown"
        for ln in read_text(Path("/proc/meminfo")).splitlines():
            if ln.startswith("MemTotal"):
                mem = f"{int(ln.split()[1]) / 1024 / 1024:.1f} GiB"
                break

        def sh(*a):
            try:
                return subprocess.run(a, capture_output=True, text=True, cwd=REPO).stdout.strip()
            except OSError:
                return ""

        commit, dirty = self.git
        rustc = sh("rustc", "--version")
        nproc = sh("nproc") or str(os.cpu_count())
        return [
            f"- Date (UTC): {self.started.strftime('%Y-%m-%d %H:%M')}; whole run {self.elapsed / 60:.1f} min",
            f"- Machine: `nproc` = {nproc}; CPU: {cpu}; memory: {mem}; {platform.system()} {platform.release()}",
            f"- Load average (1/5/15 min) at start {'/'.join(f'{x:.2f}' for x in self.load_start)}, "
            f"at end {'/'.join(f'{x:.2f}' for x in self.load_end)} (shared machine)",
            f"- Git commit at start: `{commit}`" + (" with uncommitted changes in tracked files (binaries built from the working tree)" if dirty else ""),
            f"- {rustc}; release profile; binaries snapshotted at start (sha256 prefix: "
            + ", ".join(f"{b} `{d}`" for b, d in self.bin_digest.items()) + ")",
            f"- Peak memory: {'GNU time `%M` (max RSS, KiB)' if self.runner.gnu_time else 'os.wait4 ru_maxrss'}",
            f"- cone-flatten config: {'`' + self.args.config + '`' if self.args.config else 'built-in defaults (no `--config`)'}"
            " in (a)–(d); cone-round in (d): `config/cone-round.toml` (snapshot) with `relocate = false` "
            "(greedy; the naive run also with `solver = \"naive\"`) and as is (default, cone relocation on)",
            "- Pipeline sections (e)–(j): the Makefile's command lines and configs, and (i)'s opt-in "
            "`config/arap-global-unguarded.toml`, snapshotted at start ("
            + ", ".join(f"`{k}` `{v}`" for k, v in self.pipe_cfg_digest.items()) + "); evaluator "
            f"`{self.args.evaluator}` (`--json --input IN --seam-tol {g(SEAM_TOL)}`)"
            + (f"; missing binaries: {', '.join(self.missing_bins)}" if self.missing_bins else ""),
        ]

    def report(self) -> str:
        L: list[str] = []
        a = L.append
        a("# Benchmarks")
        a("")
        a("Generated by `make bench` (`tools/bench/bench.py`); do not edit by hand. All numbers come from one "
          "run, measured sequentially (one process at a time). Times are medians of "
          f"{self.args.runs} runs unless stated. \"Flatten s\" is the `seconds` field of `cone-flatten --stats` "
          "(the flattening loop only, without artifact I/O); \"wall\" is the whole process. "
          "(a)–(d) time the flattening and rounding stages ((d): the paper's greedy rounding alone, and "
          "`config/cone-round.toml` as is, which relocates cones after the greedy rounding; relocation is not "
          "in the paper); (e)–(h) run the complete pipeline with the "
          "Makefile's command lines and configs (`config/*.toml`; so cone-round rounds greedily, then "
          "relocates cones), from import to `param.obj`: (e) the final "
          "parametrization of every clean shared mesh, checked by the independent evaluator "
          "(`evalparam.py`), (f) the cross-field vs LSCM start of arap-global, (g) external (MI) cone sets "
          "against our cones on the same mesh, (h) whole-pipeline and arap-global time targets, (i) folded "
          "cones with the default arap-global config against the opt-in `config/arap-global-unguarded.toml`, "
          "(j) intrinsic mollification of degenerate geometry.")
        a("")
        a("## Machine")
        a("")
        L.extend(self.machine())
        a("")
        sec = self.sections
        for x, f in (("a", self.report_timing), ("b", self.report_quality), ("c", self.report_scaling),
                     ("d", self.report_rounding), ("e", self.report_param), ("f", self.report_init),
                     ("g", self.report_external), ("h", self.report_times), ("i", self.report_folds),
                     ("j", self.report_degenerate)):
            if x in sec:
                L.extend(f())
        if sec != set(ALL_SECTIONS):
            a(f"Sections run: {', '.join(sorted(sec))} (`--sections`); the others were skipped.")
            a("")
        L.extend(self.report_misses())
        return "\n".join(L) + "\n"

    def r(self, n, mode):
        return self.results.get(n, {}).get(mode)

    def report_timing(self) -> list[str]:
        L = ["## (a) Flattening time: incremental vs naive solver", ""]
        L.append(f"Naive solver only on meshes up to {NAIVE_MAX_FACES // 1000}K faces; a naive run over "
                 f"{NAIVE_SLOW_S:.0f} s is run once. Paper T_flat: Table 1 (Matlab, 2014 hardware); "
                 "bunny_closed (69,666 F) stands in for the paper's 111,364-face Bunny. Both solvers must give the same "
                 "candidates and steps; a difference is flagged in the naive column. Target: incremental "
                 f"≥ {SPEEDUP_TARGET:g}× faster than naive on every mesh of ≥ {SPEEDUP_MIN_FACES} faces.")
        L.append("")
        L.append("| mesh | F | incremental flatten s | wall s | naive flatten s | naive runs | naive / incr. | "
                 "solve median ms (incr. / naive) | paper T_flat s | target s | meets | notes |")
        L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|")
        rows = [n for n in self.timing]
        rows += [n for n in self.naive_meshes if n not in rows]
        rows.sort(key=lambda n: (self.meta(n).get("F") or 0, n))
        for n in rows:
            F = self.meta(n).get("F")
            inc, nai = self.r(n, "incremental"), self.r(n, "naive")
            if inc is None or not inc.get("ok"):
                L.append(f"| {n} | {F} | FAILED: {inc.get('error') if inc else 'not run'} | | | | | | | | ✗ | |")
                continue
            ti = inc.get("seconds")
            tn = nruns = ratio = None
            nai_txt = "not run"
            sm = f"{fmt(inc.get('solve_median_ms'), 1)}"
            if nai is not None:
                if nai.get("ok"):
                    tn = nai.get("seconds")
                    nai_txt = fmt_t(tn)
                    nruns = nai["nruns"]
                    ratio = tn / ti if tn and ti else None
                    sm += f" / {fmt(nai.get('solve_median_ms'), 1)}"
                    if (nai.get("cand"), nai.get("steps")) != (inc.get("cand"), inc.get("steps")):
                        nai_txt += " (different result!)"
                else:
                    nai_txt = f"FAILED: {nai.get('error')}"
            p = PAPER.get(n)
            ptxt = f"{p['t_flat']}" + (" (111K F)" if n == "bunny_closed" else "") if p else "–"
            tgt = TIME_TARGETS.get(n)
            checks = []
            if tgt is not None:
                checks.append(ti is not None and ti <= tgt)
            if ratio is not None and F and F >= SPEEDUP_MIN_FACES:
                checks.append(ratio >= SPEEDUP_TARGET)
            meets = "–" if not checks else ("✓" if all(checks) else "✗")
            notes = "; ".join(x for x in (inc.get("note"), (nai or {}).get("note")) if x)
            tgt_txt = (f"≤ {tgt:g}" if tgt else "–") + (f", ≥{SPEEDUP_TARGET:g}×" if F and F >= SPEEDUP_MIN_FACES and n in self.naive_meshes else "")
            L.append(f"| {n} | {F} | {fmt_t(ti)} | {fmt_t(inc.get('wall'))} | {nai_txt} | "
                     f"{nruns if nruns is not None else '–'} | {fmt(ratio, 1) + '×' if ratio else '–'} | {sm} | "
                     f"{ptxt} | {tgt_txt} | {meets} | {cell(notes)} |")
        L.append("")
        return L

    def report_quality(self) -> list[str]:
        L = ["## (b) Candidates: safeguarded default vs the paper's literal loop", ""]
        L.append("Clean closed meshes of ≥ 10K faces in /work/shared/meshes, then the boundary meshes. "
                 "Default = safeguarded loop, incremental solver (time: median flatten s); literal = "
                 f"`--literal`, one run under `timeout {self.args.literal_timeout}`. Requirements for the default: "
                 "every |curvature| < 3π/4 (2.356), final eps < π, and for fandisk / elephant a candidate count "
                 "between the paper's cone count (Table 1, N_final: 28 / 118) and twice it. "
                 "Literal outcome \"ran away\": the run stopped with the `runaway` error, timed out, or "
                 "finished with the threshold past π (cones merged into a few huge ones).")
        L.append("")
        L.append("| mesh | F | genus | bnd loops | cand (+/−) | max \\|κ\\| rad | final eps | steps | solves | time s | "
                 "meets | literal cand (+/−) | literal max \\|κ\\| | literal eps | literal solves | literal time s | "
                 "literal outcome |")
        L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---|")
        for n in self.quality:
            m = self.meta(n)
            head = f"| {n} | {m.get('F')} | {m.get('genus')} | {m.get('boundary_loops')} |"
            d, l = self.r(n, "incremental"), self.r(n, "literal")
            if d and d.get("ok"):
                ok = self.quality_ok(n, d)
                dtxt = (f" {d['cand']} ({d['pos']}/{d['neg']}) | {fmt(d['max_k'], 3)} | {fmt(d['eps'], 3)} | "
                        f"{d['steps']} | {d['solves']} | {fmt_t(d.get('seconds'))} | {'✓' if not ok else '✗ ' + cell(', '.join(ok))} |")
            else:
                err = d.get("error") if d else "not run"
                dtxt = f" FAILED: {err} | | | | | | ✗ |"
            if l is None:
                ltxt = " – | – | – | – | – | not run |"
            elif l.get("ok"):
                ran = l["eps"] is not None and l["eps"] >= EPS_MAX
                outcome = (f"ran away (finished, eps {fmt(l['eps'], 1)} ≥ π)" if ran else "completed")
                if not ran and l["max_k"] is not None and l["max_k"] >= KAPPA_MAX:
                    outcome += " (cones merged: max |κ| ≥ 3π/4)"
                ltxt = (f" {l['cand']} ({l['pos']}/{l['neg']}) | {fmt(l['max_k'], 3)} | {fmt(l['eps'], 3)} | "
                        f"{l['solves']} | {fmt_t(l.get('seconds'))} | {cell(outcome)} |")
            else:
                if l.get("timeout"):
                    outcome = f"ran away? timeout after {self.args.literal_timeout} s"
                elif l.get("runaway"):
                    outcome = "ran away: `runaway` error" + (f" at eps {l['runaway_eps']:.3f}" if l.get("runaway_eps") else "")
                else:
                    outcome = f"FAILED: {l.get('error')}"
                ltxt = f" – | – | {fmt(l.get('runaway_eps'), 3)} | – | {fmt_t(l.get('wall'))} (wall) | {cell(outcome)} |"
            L.append(head + dtxt + ltxt)
        L.append("")
        return L

    def quality_ok(self, n, d) -> list[str]:
        miss = []
        if d["max_k"] is None or d["max_k"] >= KAPPA_MAX:
            miss.append("|κ| ≥ 3π/4")
        if d["eps"] is None or d["eps"] >= EPS_MAX:
            miss.append("eps ≥ π")
        p = PAPER.get(n)
        if p and n != "bunny_closed":
            if not (p["cones"] <= d["cand"] <= 2 * p["cones"]):
                miss.append(f"count outside [{p['cones']}, {2 * p['cones']}]")
        return miss

    def report_scaling(self) -> list[str]:
        L = ["## (c) Scaling", ""]
        L.append("Per-stage wall time (median), peak resident memory of cone-flatten (max over its runs), "
                 "default configuration and incremental solver.")
        L.append("")
        L.append("| mesh | F | mesh-io s | discrete-geometry s | cone-flatten wall s | flatten s | cone-flatten peak MiB | "
                 "steps | solves | candidates |")
        L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        pts_flat, pts_wall = [], []
        for n in self.scaling:
            F = self.meta(n).get("F")
            prep = self.results.get(n, {}).get("prep", {})
            ti = median([r["wall"] for r in prep.get("import", []) if r["rc"] == 0])
            tg = median([r["wall"] for r in prep.get("geometry", []) if r["rc"] == 0])
            inc = self.r(n, "incremental")
            if inc is None or not inc.get("ok"):
                err = (inc or {}).get("error") or prep.get("error") or "not run"
                L.append(f"| {n} | {F} | {fmt_t(ti)} | {fmt_t(tg)} | FAILED: {err} | | | | | |")
                continue
            rss = inc.get("rss_kb")
            L.append(f"| {n} | {F} | {fmt_t(ti)} | {fmt_t(tg)} | {fmt_t(inc['wall'])} | {fmt_t(inc.get('seconds'))} | "
                     f"{fmt(rss / 1024, 1) if rss else '–'} | {inc['steps']} | {inc['solves']} | {inc['cand']} |")
            if F and inc.get("seconds"):
                pts_flat.append((F, inc["seconds"]))
            if F and inc.get("wall"):
                pts_wall.append((F, inc["wall"]))
        svg = scaling_svg([("cone-flatten (flatten s)", "#3366cc", pts_flat),
                           ("cone-flatten (wall s)", "#dc3912", pts_wall)],
                          "time against faces (log-log), with least-squares fits")
        if svg:
            # Next to the markdown file it is linked from.
            out = Path(self.args.out).resolve().parent / "docs" / "bench-scaling.svg"
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(svg)
            L.append("")
            L.append("![flattening time against face count, log-log](docs/bench-scaling.svg)")
        L.append("")
        L.append("Least-squares fit log(time) = a + k·log(F) for cone-flatten:")
        L.append("")
        for label, pts in (("flatten s, all meshes", pts_flat),
                           ("flatten s, F ≥ 10K", [p for p in pts_flat if p[0] >= 10_000]),
                           ("cone-flatten wall s, all meshes", pts_wall)):
            fit = loglog_fit(pts)
            if fit is None:
                L.append(f"- {label}: not enough points")
            else:
                k, a0, r2 = fit
                L.append(f"- {label} ({len(pts)} points): exponent k = **{k:.2f}** "
                         f"(R² = {r2:.3f}; time ≈ {math.exp(a0):.2e} · F^{k:.2f} s)")
        L.append("")
        return L

    # --- report: the complete pipeline ----------------------------------------
    def arap_cfg_text(self) -> str:
        c = self.cfg_fields("arap-global")  # the snapshot: the values this run used
        if not c:
            return "`config/arap-global.toml`"
        return "`config/arap-global.toml`: " + ", ".join(
            f'`{k} = "{v}"`' if isinstance(v, str) else f"`{k} = {str(v).lower()}`" if isinstance(v, bool)
            else f"`{k} = {g(v) if isinstance(v, (int, float)) else v}`" for k, v in c.items())

    def fail_row(self, head: list, ncols: int, err, meets_col: int | None = None) -> str:
        cells = list(head) + [f"FAILED: {cell(str(err))}"]
        cells += [""] * (ncols - len(cells))
        if meets_col is not None:
            cells[meets_col] = "✗"
        return "| " + " | ".join(str(c) for c in cells) + " |"

    def report_param(self) -> list[str]:
        L = ["## (e) Final parametrization (complete pipeline)", ""]
        L.append("Every clean mesh of /work/shared/meshes (index.json without dirty/; large/igea_268k only with "
                 "`--with-igea`) through the Makefile chain mesh-io import → discrete-geometry → cone-flatten → "
                 "cone-round round → cross-field → arap-global → mesh-io export (OBJ), with the Makefile's configs "
                 f"({self.arap_cfg_text()}; `config/cone-round.toml` as is: the paper's greedy rounding, then "
                 "cone relocation to neighbouring vertices while that lowers sum A phi^2, which is not in the paper, "
                 "see (d)). From the PARM summary (`incflat-inspect --json`): cones, seam edges, "
                 "arap-global iterations (in parentheses: iterations until the energy is within 1% of the final "
                 "one, from its stderr line; * = not converged), and the per-triangle distortion "
                 "d_T = min_R ‖J − R‖_F: mean, area-weighted mean, fraction of triangles with d_T < 0.2, max, "
                 f"flipped triangles. arap-global wall s: median of {self.args.runs} runs; peak MiB: its max RSS. "
                 "Evaluator: `evalparam.py param.obj --input IN.obj --json --seam-tol 1e-9` on the exported OBJ; "
                 "\"seamless\" = its verdict at that tolerance. Paper D_final: Table 1, mean triangle distortion. "
                 "**Targets: seamless to 1e-9** (evaluator max seam angle deviation and max length-ratio "
                 "deviation ≤ 1e-9, and chain translations within 1e-9 of the UV bbox diagonal); "
                 "**zero flipped triangles as the goal** (counts reported); fandisk and elephant: **mean ≤ "
                 "the paper's D_final** (\"meets\"). The evaluator counts cones from signed UV angle sums, so "
                 "next to flipped triangles it sees more cones than were prescribed (notes).")
        L.append("")
        hdr = ["mesh", "F", "genus", "bnd loops", "cones", "seam edges", "arap iter. (to 1%)", "arap-global wall s",
               "peak MiB", "mean d_T", "area-wt. d_T", "< 0.2", "max d_T", "flipped", "seamless (≤ 1e-9)",
               "max seam angle dev.", "max length-ratio dev.", "max cone dev.", "paper D_final", "meets", "notes"]
        L.append("| " + " | ".join(hdr) + " |")
        L.append("|---|" + "---:|" * 13 + "---|" + "---:|" * 4 + "---|---|")
        n_ok = n_seamless = n_noflip = 0
        flips_total = 0
        for n in self.param_meshes:
            m = self.meta(n)
            head = [n, m.get("F"), m.get("genus"), m.get("boundary_loops")]
            r = self.param.get(n)
            p = PAPER.get(n, {})
            if r is None or not r.get("ok"):
                L.append(self.fail_row(head, len(hdr), (r or {}).get("error", "not run"),
                                       hdr.index("meets") if "d_final" in p else None))
                continue
            n_ok += 1
            a_, dist, seams, lg = r["arap"], r["distortion"], r["seams"], r.get("log") or {}
            ev = r.get("eval") or {}
            notes = [r["note"]] if r.get("note") else []
            it = f"{a_.get('iterations')}" + ("*" if a_.get("converged") is False else "") + \
                 (f" ({lg['to_1pct']})" if "to_1pct" in lg else "")
            if a_.get("converged") is False:
                notes.append("arap-global not converged (max_iterations)")
            fl = dist.get("flipped")
            if fl == 0:
                n_noflip += 1
            flips_total += fl or 0
            if ev.get("ok"):
                sl = self.seamless(ev)
                n_seamless += sl
                s_txt = "yes" if sl else "**no**"
                if ev.get("flipped") != fl:
                    notes.append(f"evaluator: {ev.get('flipped')} flipped")
                em, om = ev.get("mean"), dist.get("mean")
                tol = 6e-5 if r.get("from_stderr") else max(1e-6 * abs(om or 0), 1e-9)
                if em is None or om is None or abs(em - om) > tol:
                    notes.append(f"evaluator mean {fmt(em, 4)}")
                if ev.get("cones") != seams.get("cones"):
                    notes.append(f"evaluator: {ev.get('cones')} cones")
                if ev.get("warnings"):
                    notes.append(f"evaluator: {ev['warnings']} warning(s)")
                evc = [s_txt, sci(ev.get("angle_dev")), sci(ev.get("ratio_dev")), sci(ev.get("cone_dev"))]
            else:
                evc = ["eval failed", "–", "–", "–"]
                notes.append(str(ev.get("error", "evaluator not run")))
            d_final = p.get("d_final")
            meets = "–" if d_final is None else ("✓" if (dist.get("mean") or math.inf) <= d_final else "✗")
            rss = r.get("rss_kb")
            row = head + [seams.get("cones"), seams.get("edges"), it, fmt_t(r.get("wall")),
                          fmt(rss / 1024, 1) if rss else "–", fmt(dist.get("mean"), 4),
                          fmt(dist.get("area_weighted"), 4),
                          f"{100 * dist['below_0_2']:.1f}%" if dist.get("below_0_2") is not None else "–",
                          fmt(dist.get("max"), 3), fl if fl is not None else "–"] + evc + \
                [f"{d_final:g}" if d_final else "–", meets, cell("; ".join(notes))]
            L.append("| " + " | ".join(str(c) for c in row) + " |")
        L.append("")
        nm = len(self.param_meshes)
        L.append(f"{n_ok} of {nm} meshes parametrized; seamless to {g(SEAM_TOL)}: {n_seamless} of {n_ok}; "
                 f"without flipped triangles: {n_noflip} of {n_ok} ({flips_total} flipped triangles in all).")
        L.append("")
        return L

    def report_init(self) -> list[str]:
        L = ["## (f) ARAP initialization: cross-field vs LSCM start", ""]
        L.append("arap-global on the cones and cross-field of (e) (the same artifacts for both starts), with "
                 f"the Makefile's config but `method = \"local-global\"`, `init` = `\"cross-field\"` or `\"lscm\"`, `tolerance = {g(INIT_TOL)}`, "
                 f"`max_iterations = {INIT_MAX_IT}`; one run each: iterations until "
                 "the energy is within 1% of that run's final energy (arap-global's stderr line), total "
                 "iterations (* = not converged), final energy (PARM summary, Σ area · d_T²) and the wall time "
                 "of that run. Paper (section 7, Figure 14: a 10K-face head with 15 cones): from the cross-field "
                 f"start about {INIT_PAPER_RATIO:g}× fewer local-global iterations reach 1% of the final energy "
                 "than from LSCM, i.e. a ratio LSCM / cross-field of about 3.")
        L.append("")
        hdr = ["mesh", "F", "cones", "cross-field: to 1%", "total iter.", "final energy", "wall s",
               "LSCM: to 1%", "total iter.", "final energy", "wall s", "LSCM / cross-field (to 1%)",
               "LSCM / cross-field (total)", "paper (to 1%)", "notes"]
        L.append("| " + " | ".join(hdr) + " |")
        L.append("|---|" + "---:|" * 13 + "---|")
        for n in self.init_meshes:
            r = self.init.get(n) or {}
            head = [n, self.meta(n).get("F"), r.get("cones") if r.get("cones") is not None else "–"]
            cf, ls = r.get("cross-field") or {}, r.get("lscm") or {}
            if not cf.get("ok") and not ls.get("ok"):
                L.append(self.fail_row(head, len(hdr), cf.get("error") or ls.get("error") or "not run"))
                continue
            cells, notes, vals = [], [], {}
            for name, x in (("cross-field", cf), ("LSCM", ls)):
                if not x.get("ok"):
                    cells += [f"FAILED: {cell(str(x.get('error')))}", "", "", ""]
                    vals[name] = (None, None, None)
                    continue
                lg, a_ = x.get("log") or {}, x.get("arap") or {}
                it = a_.get("iterations")
                conv = a_.get("converged")
                cells += [lg.get("to_1pct", "–"), f"{it}" + ("*" if conv is False else ""),
                          sci(a_.get("energy"), 6), fmt_t(x.get("wall"))]
                if conv is False:
                    notes.append(f"{name}: not converged in {INIT_MAX_IT}")
                if x.get("note"):
                    notes.append(f"{name}: {x['note']}")
                vals[name] = (lg.get("to_1pct"), it, a_.get("energy"))
            e1, e2 = vals["cross-field"][2], vals["LSCM"][2]
            if e1 is not None and e2 is not None and max(abs(e1), abs(e2)) > 1e-12 \
                    and abs(e1 - e2) > 1e-6 * max(abs(e1), abs(e2)):
                notes.append(f"final energies differ by {abs(e1 - e2) / max(abs(e1), abs(e2)):.1e} (relative)")
            row = head + cells + [ratio_txt(vals["LSCM"][0], vals["cross-field"][0]),
                                  ratio_txt(vals["LSCM"][1], vals["cross-field"][1]),
                                  f"≈ {INIT_PAPER_RATIO:g}×", cell("; ".join(notes))]
            L.append("| " + " | ".join(str(c) for c in row) + " |")
        L.append("")
        return L

    def report_external(self) -> list[str]:
        L = ["## (g) MI-ARAP comparison: external cones vs ours", ""]
        L.append("Paper section 7 (Figure 17; Table 1, D_MI vs D_final): ARAP on the cones of the mixed-integer "
                 "method (MI-ARAP) gives a higher distortion than ARAP on our cones, in every instance. Here the "
                 "external cone sets of /work/shared/external-cones (see its README.md) are imported with "
                 "`cone-round import`, and our own cones are computed (cone-flatten, cone-round round with "
                 "`config/cone-round.toml`: the paper's greedy rounding, then cone relocation, which is not in the "
                 "paper, see (d)) on the same "
                 "mesh file (the imported cones are used as given: `cone-round import` does not relocate them); "
                 "both then go through cross-field, arap-global, export and the evaluator as in (e) "
                 "(OFF meshes are converted to OBJ, same vertex and face order, for the evaluator's `--input`). "
                 "One run each; F, cones, distortion and flips from the PARM summary, \"seamless\" from the "
                 f"evaluator at {g(SEAM_TOL)}. **Target: our mean d_T ≤ the imported cones' mean d_T.**")
        L.append("")
        hdr = ["cone set", "mesh", "F", "imported: cones", "mean d_T", "area-wt. d_T", "flipped", "seamless",
               "ours: cones", "mean d_T", "area-wt. d_T", "flipped", "seamless", "ours ≤ imported", "notes"]
        L.append("| " + " | ".join(hdr) + " |")
        L.append("|---|---|---:|" + "---:|" * 4 + "---|" + "---:|" * 4 + "---|---|---|")
        for label, mesh, cones in EXTERNAL_CONES:
            if (label, "imported") not in self.ext:
                continue
            F = None
            cells, notes, means = [], [], {}
            for mode in ("imported", "ours"):
                x = self.ext.get((label, mode)) or {}
                if not x.get("ok"):
                    cells += [f"FAILED: {cell(str(x.get('error')))}", "", "", "", ""]
                    notes.append(f"{mode}: failed")
                    means[mode] = None
                    continue
                F = F or x.get("faces")
                dist, ev = x.get("distortion") or {}, x.get("eval") or {}
                if x.get("note"):
                    notes.append(f"{mode}: {x['note']}")
                sl = ("yes" if self.seamless(ev) else "**no**") if ev.get("ok") else "eval failed"
                if not ev.get("ok"):
                    notes.append(f"{mode}: {ev.get('error')}")
                elif ev.get("flipped") != dist.get("flipped"):
                    notes.append(f"{mode}: evaluator {ev.get('flipped')} flipped")
                cells += [x.get("cones", "–"), fmt(dist.get("mean"), 4), fmt(dist.get("area_weighted"), 4),
                          dist.get("flipped", "–"), sl]
                means[mode] = dist.get("mean")
            mi, ours = means.get("imported"), means.get("ours")
            meets = "–" if mi is None and ours is None else ("✓" if mi is not None and ours is not None and ours <= mi else "✗")
            row = [f"{cones}", mesh, F if F is not None else "–"] + cells + [meets, cell("; ".join(notes))]
            L.append("| " + " | ".join(str(c) for c in row) + " |")
        L.append("")
        return L

    STAGE_SHORT = {"mesh-io import": "import", "discrete-geometry": "geometry", "cone-flatten": "flatten",
                   "cone-round round": "round", "cross-field": "cross-field", "arap-global": "arap",
                   "export obj": "obj", "export glb": "glb"}

    def report_times(self) -> list[str]:
        L = ["## (h) Time targets: whole pipeline and arap-global", ""]
        L.append("Whole pipeline: every process of the Makefile chain, run fresh into an empty folder (mesh-io "
                 "import, discrete-geometry, cone-flatten, cone-round round, cross-field, arap-global, and the two "
                 "exports of `make run`: `--obj`, then `--glb`); wall time summed over the processes, median of "
                 f"{self.args.runs} runs (min–max over the runs); breakdown: median s per process. arap-global "
                 "alone: on the cones and cross-field of those kitten runs, the Makefile's config with "
                 f"`tolerance = {g(ARAP_ALONE['tolerance'])}`, median of {self.args.runs} runs. Peak MiB: max RSS over the processes. **Targets: whole pipeline fandisk ≤ "
                 f"{PIPE_TIME_TARGETS['fandisk']:g} s, kitten ≤ {PIPE_TIME_TARGETS['kitten']:g} s; arap-global "
                 f"alone on kitten (106K faces, tolerance {g(ARAP_ALONE['tolerance'])}) ≤ {ARAP_ALONE['target']:g} s.**")
        L.append("")
        hdr = ["measurement", "mesh", "F", "runs", "wall s (median)", "min–max s", "peak MiB", "breakdown",
               "target s", "meets"]
        L.append("| " + " | ".join(hdr) + " |")
        L.append("|---|---|---:|---:|---:|---:|---:|---|---:|---|")
        for n in self.timed_meshes:
            t = self.timed.get(n) or {}
            tgt = PIPE_TIME_TARGETS.get(n)
            head = ["whole pipeline", n, self.meta(n).get("F")]
            if not t.get("ok"):
                row = head + [len(t.get("runs", [])), f"FAILED: {cell(str(t.get('error', 'not run')))}", "", "", "",
                              f"≤ {tgt:g}", "✗"]
            else:
                bd = ", ".join(f"{self.STAGE_SHORT.get(k, k)} {fmt_t(v)}" for k, v in t["stage"].items())
                rss = t.get("rss_kb")
                row = head + [len(t["runs"]), f"**{fmt_t(t['total'])}**", f"{fmt_t(t['min'])}–{fmt_t(t['max'])}",
                              fmt(rss / 1024, 1) if rss else "–", bd, f"≤ {tgt:g}",
                              "✓" if t["total"] <= tgt else "✗"]
            L.append("| " + " | ".join(str(c) for c in row) + " |")
        if self.arap_alone_on:
            r = self.arap_alone or {}
            n = ARAP_ALONE["mesh"]
            head = [f"arap-global alone, tolerance {g(ARAP_ALONE['tolerance'])}", n, self.meta(n).get("F")]
            if not r.get("ok"):
                row = head + [len(r.get("walls", [])), f"FAILED: {cell(str(r.get('error', 'not run')))}", "", "", "",
                              f"≤ {ARAP_ALONE['target']:g}", "✗"]
            else:
                a_, lg = r.get("arap") or {}, r.get("log") or {}
                rss = r.get("rss_kb")
                bd = (f"{a_.get('iterations')} iterations ({'converged' if a_.get('converged') else 'not converged'}"
                      + (f", within 1% after {lg['to_1pct']}" if "to_1pct" in lg else "") + "), mean d_T "
                      f"{fmt((r.get('distortion') or {}).get('mean'), 4)}"
                      + (f"; {r['note']}" if r.get("note") else ""))
                row = head + [len(r["walls"]), f"**{fmt_t(r['wall'])}**",
                              f"{fmt_t(min(r['walls']))}–{fmt_t(max(r['walls']))}",
                              fmt(rss / 1024, 1) if rss else "–", bd, f"≤ {ARAP_ALONE['target']:g}",
                              "✓" if r["wall"] <= ARAP_ALONE["target"] else "✗"]
            L.append("| " + " | ".join(str(c) for c in row) + " |")
        L.append("")
        ref = (self.timed.get("kitten") or {}).get("t_factor") or []
        if ref:
            L.append(f"Machine-speed reference (this host varies by up to 2x within a day): the median numeric "
                     f"factorization of kitten's flattening KKT matrix (faer's supernodal LDL^T, dimension 106246, "
                     f"2.43e9 flops in the nested-dissection order; {len(ref)} factorizations over the runs above) "
                     f"took **{fmt_t(median(ref))} s** (min {fmt_t(min(ref))} s). It measures a cheaper matrix "
                     f"than the runs before 2026-12-18 13:00, which used AMD's order (4.56e9 flops): on this host, "
                     f"back to back, the AMD-ordered one took 0.49 s at 12:28 and this one 0.30 s at 12:49.")
            L.append("")
        return L

    def pipeline_misses(self) -> list[str]:
        miss = []
        flipped = []
        for n in self.param_meshes:
            r = self.param.get(n) or {}
            if not r.get("ok"):
                miss.append(f"(e) {n}: pipeline failed ({r.get('error')})")
                continue
            ev, dist = r.get("eval") or {}, r.get("distortion") or {}
            if not ev.get("ok"):
                miss.append(f"(e) {n}: evaluator failed ({ev.get('error')})")
            elif not self.seamless(ev):
                miss.append(f"(e) {n}: not seamless to {g(SEAM_TOL)} (angle {sci(ev.get('angle_dev'))}, "
                            f"length ratio {sci(ev.get('ratio_dev'))}, translation {sci(ev.get('translation_dev_rel'))})")
            d_final = PAPER.get(n, {}).get("d_final")
            if d_final is not None and (dist.get("mean") is None or dist["mean"] > d_final):
                miss.append(f"(e) {n}: mean distortion {fmt(dist.get('mean'), 4)} > paper D_final {d_final:g}")
            if dist.get("flipped"):
                flipped.append(f"{n} {dist['flipped']}")
        if flipped:
            miss.append(f"(e) flipped triangles (goal 0) on {len(flipped)} of {len(self.param_meshes)} meshes: "
                        + ", ".join(flipped))
        for n in self.init_meshes:
            for init in ("cross-field", "lscm"):
                x = (self.init.get(n) or {}).get(init) or {}
                if not x.get("ok"):
                    miss.append(f"(f) {n}, {init} start: failed ({x.get('error')})")
        for label, _, cones in EXTERNAL_CONES:
            xs = {m: self.ext.get((label, m)) for m in ("imported", "ours")}
            if xs["imported"] is None:
                continue
            for m, x in xs.items():
                if not x.get("ok"):
                    miss.append(f"(g) {cones}, {m} cones: failed ({x.get('error')})")
            if all(x.get("ok") for x in xs.values()):
                mi, ours = xs["imported"]["distortion"].get("mean"), xs["ours"]["distortion"].get("mean")
                if mi is not None and ours is not None and ours > mi:
                    miss.append(f"(g) {cones}: our mean distortion {ours:.4f} > imported cones' {mi:.4f}")
        for n in self.timed_meshes:
            t = self.timed.get(n) or {}
            tgt = PIPE_TIME_TARGETS[n]
            if not t.get("ok"):
                miss.append(f"(h) {n}: whole pipeline failed ({t.get('error')})")
            elif t["total"] > tgt:
                miss.append(f"(h) {n}: whole pipeline {fmt_t(t['total'])} s > target {tgt:g} s")
        if self.arap_alone_on:
            r = self.arap_alone or {}
            if not r.get("ok"):
                miss.append(f"(h) arap-global alone on {ARAP_ALONE['mesh']}: failed ({r.get('error')})")
            elif r["wall"] > ARAP_ALONE["target"]:
                miss.append(f"(h) arap-global alone on {ARAP_ALONE['mesh']}: {fmt_t(r['wall'])} s > "
                            f"target {ARAP_ALONE['target']:g} s")
        for n, d, _ in self.fold_pairs():
            if not d.get("ok"):
                if n not in self.param_meshes:  # else listed under (e)
                    miss.append(f"(i) {n}: default pipeline failed ({d.get('error')})")
                continue
            k = (d.get("seams") or {}).get("folded_cones")
            if k:
                miss.append(f"(i) {n}: {k} folded cone{'s' if k != 1 else ''} with the default config")
        return miss

    def cfg_fields(self, stage: str) -> dict:
        """The snapshot of PIPE_CONFIGS[stage] as a dict ({} if unreadable)."""
        try:
            import tomllib
            return tomllib.loads(read_text(self.pipe_cfg[stage]))
        except (ImportError, ValueError, KeyError):
            return {}

    @staticmethod
    def fold_cfg_text(c: dict) -> str:
        """What an arap-global config does about cone fans, from its fields."""
        if not c:
            return "(config not readable)"
        words = {1: "one ring", 2: "two rings", 3: "three rings"}
        w, rings = c.get("cone_weight", 1.0), c.get("cone_rings", 1)
        parts = [f"the start's global step weights the faces within {words.get(rings, f'{rings} rings')} of every "
                 f"cone by {g(w)}" if w != 1 else "no cone-fan weights in the start's global step",
                 "every fold-aware step is cut short of degenerating a positive triangle" if c.get("step_guard")
                 else "no step guard (a fold-aware step may degenerate a positive triangle)",
                 f"flip penalty {g(c['flip_penalty'])}" if "flip_penalty" in c else "default flip penalty"]
        keys = [k for k in ("cone_weight", "cone_rings", "step_guard", "flip_penalty") if k in c]
        vals = ", ".join(f"`{k} = {str(c[k]).lower() if isinstance(c[k], bool) else g(c[k])}`" for k in keys)
        return "; ".join(parts) + (f" ({vals})" if vals else "")

    def fold_pairs(self):
        """(i): (mesh, default run, unguarded run) for every (i) mesh."""
        return [(n, self.param.get(n) or {}, self.folds.get(n) or {}) for n in getattr(self, "fold_meshes", [])]

    def report_folds(self) -> list[str]:
        L = ["## (i) Folded cones: default vs `config/arap-global-unguarded.toml`", ""]
        dc, uc = self.cfg_fields("arap-global"), self.cfg_fields("arap-global-unguarded")
        L.append("A folded cone: its fan closed to the cone angle minus 2 pi (an index -1 cone at pi/2 instead "
                 "of 5 pi/2), with a branch point (a regular vertex wrapped twice) next to it; seams exact, no "
                 "flipped triangle, but the cone angle is off by 2 pi. **Default** (`config/arap-global.toml`, "
                 f"the pipeline's config, as in (e)): {self.fold_cfg_text(dc)}. **Unguarded** "
                 "(`config/arap-global-unguarded.toml`, opt-in, the default before the fan weights and the step "
                 f"guard): {self.fold_cfg_text(uc)}; slightly lower distortion on some meshes, but some cone fans "
                 f"fold. Both on every (e) mesh, the same artifacts, {self.args.runs} run"
                 f"{'s' if self.args.runs != 1 else ''} each (the default's are "
                 "(e)'s); wall = median of the arap-global runs; folded cones, branch points, flips and mean d_T "
                 "from the PARM summary; \"seamless\" = the evaluator's verdict on the unguarded run's export "
                 "(the default's is in (e)). Rows: every mesh with folded cones under either config (or a failed "
                 "run), then controls without. Δ mean = unguarded mean d_T / default mean d_T − 1 (negative: the "
                 "unguarded run has less distortion); time ratio = unguarded wall / default wall. "
                 "**Target: no folded cone with the default config.**")
        L.append("")
        hdr = ["mesh", "F", "default: folded", "branch pts", "flipped", "mean d_T", "wall s", "unguarded: folded",
               "branch pts", "flipped", "mean d_T", "wall s", "Δ mean (unguarded vs default)",
               "time ratio (unguarded / default)", "seamless (unguarded)", "notes"]
        L.append("| " + " | ".join(hdr) + " |")
        L.append("|---|---:|" + "---:|" * 12 + "---|---|")
        pairs = self.fold_pairs()
        fc = lambda r: ((r.get("seams") or {}).get("folded_cones") or 0) if r.get("ok") else 0  # noqa: E731
        listed = [n for n, d, x in pairs if not (d.get("ok") and x.get("ok")) or fc(d) or fc(x)]
        names = {n for n, _, _ in pairs}
        listed += [n for n in FOLD_CONTROLS if n in names and n not in listed]
        bold = lambda v: f"**{v}**" if v else v  # noqa: E731
        byname = {n: (d, x) for n, d, x in pairs}
        for n in listed:
            d, x = byname[n]
            if not (d.get("ok") and x.get("ok")):
                who = "default" if not d.get("ok") else "unguarded"
                err = d.get("error") if not d.get("ok") else x.get("error")
                L.append(self.fail_row([n, self.meta(n).get("F") or "–"], len(hdr), f"{who}: {err}"))
                continue
            dd, xd = d.get("distortion") or {}, x.get("distortion") or {}
            ds, xs = d.get("seams") or {}, x.get("seams") or {}
            ev = x.get("eval") or {}
            notes = [] if ev.get("ok") else [f"evaluator: {ev.get('error')}"]
            for who, r in (("default", d), ("unguarded", x)):
                if r.get("note"):
                    notes.append(f"{who}: {r['note']}")
            dm = (xd["mean"] / dd["mean"] - 1) * 100 if dd.get("mean") and xd.get("mean") is not None else None
            row = [n, x.get("faces") or d.get("faces") or self.meta(n).get("F") or "–",
                   bold(ds.get("folded_cones", "–")), ds.get("branch_points", "–"), dd.get("flipped", "–"),
                   fmt(dd.get("mean"), 4), fmt_t(d.get("wall")),
                   bold(xs.get("folded_cones", "–")), xs.get("branch_points", "–"), xd.get("flipped", "–"),
                   fmt(xd.get("mean"), 4), fmt_t(x.get("wall")), "–" if dm is None else f"{dm:+.1f}%",
                   ratio_txt(x.get("wall"), d.get("wall")),
                   ("yes" if self.seamless(ev) else "**no**") if ev.get("ok") else "eval failed",
                   cell("; ".join(notes))]
            L.append("| " + " | ".join(str(c) for c in row) + " |")
        L.append("")
        L.extend(self.fold_summary(pairs))
        L.append("")
        return L

    def fold_summary(self, pairs) -> list[str]:
        """(i): totals over every (i) mesh where both runs succeeded."""
        both = [(n, d, x) for n, d, x in pairs if d.get("ok") and x.get("ok")]
        if not pairs:
            return ["No (i) meshes."]
        tot = {}
        for who, k in (("default", 1), ("unguarded", 2)):
            rs = [t[k] for t in both]
            sm = lambda f: sum(((r.get("seams") or {}).get(f) or 0) for r in rs)  # noqa: E731
            tot[who] = {"folded": sm("folded_cones"), "branch": sm("branch_points"),
                        "meshes": sum(1 for r in rs if (r.get("seams") or {}).get("folded_cones")),
                        "wall": sum(r.get("wall") or 0 for r in rs)}
        rel = [((x["distortion"]["mean"] / d["distortion"]["mean"] - 1) * 100, n) for n, d, x in both
               if (d.get("distortion") or {}).get("mean") and (x.get("distortion") or {}).get("mean") is not None]
        de, un = tot["default"], tot["unguarded"]
        txt = (f"Over all {len(pairs)} (e) meshes"
               + (f" ({len(pairs) - len(both)} with a failed run left out)" if len(both) < len(pairs) else "")
               + f": folded cones default **{de['folded']}** vs unguarded **{un['folded']}** (branch points "
               f"{de['branch']} vs {un['branch']}), on {de['meshes']} vs {un['meshes']} meshes; ")
        if rel:
            lo, hi = min(rel), max(rel)
            txt += (f"Δ mean (unguarded vs default) per mesh: median {statistics.median(r for r, _ in rel):+.1f}%, "
                    f"max {hi[0]:+.1f}% ({hi[1]}), min {lo[0]:+.1f}% ({lo[1]}); ")
        txt += (f"arap-global wall time summed over the meshes (per-mesh medians): default {fmt_t(de['wall'])} s, "
                f"unguarded {fmt_t(un['wall'])} s ({ratio_txt(un['wall'], de['wall'])}).")
        return [txt]

    def report_degenerate(self) -> list[str]:
        L = ["## (j) Degenerate geometry: intrinsic mollification", ""]
        L.append("Every stage uses the mollified metric (`discrete_geometry::Geometry::mollified`, Sharp & Crane "
                 "2020): `eps = max(0, delta - min triangle-inequality margin)` added to every edge length, "
                 "`delta = 1e-6 x mean edge length`. Listed: every mesh where `eps > 0` (from discrete-geometry's "
                 "provenance diagnostic) or mesh-io reports zero-area faces; on every other (e) mesh the metric is "
                 "the Euclidean one, bit for bit. Distortion and flips from the evaluator (which measures against "
                 "the 3D triangles and skips zero-area ones).")
        L.append("")
        hdr = ["mesh", "F", "zero-area faces", "mollification", "evaluator mean d_T", "max d_T", "flipped",
               "seamless", "notes"]
        L.append("| " + " | ".join(hdr) + " |")
        L.append("|---|---:|---:|---|---:|---:|---:|---|---|")
        shown = 0
        for n, r in self.degenerate.items():
            if not r.get("ok"):
                L.append(f"| {n} | – | – | FAILED: {cell(str(r.get('error')))} | | | | | |")
                continue
            if not r.get("diag") and not r.get("zero_area"):
                continue
            shown += 1
            p = r.get("param") or {}
            ev = p.get("eval") or {}
            row = [n, p.get("faces", "–"), r.get("zero_area") or 0, cell(r.get("diag") or "none"),
                   fmt(ev.get("mean"), 4), fmt((p.get("distortion") or {}).get("max"), 3), ev.get("flipped", "–"),
                   ("yes" if self.seamless(ev) else "**no**") if ev.get("ok") else "eval failed",
                   "" if ev.get("ok") else cell(str(ev.get("error") or p.get("error")))]
            L.append("| " + " | ".join(str(c) for c in row) + " |")
        L.append("")
        L.append(f"{shown} of {len(self.degenerate)} meshes have a mollified metric or zero-area faces.")
        L.append("")
        return L

    def report_misses(self) -> list[str]:
        L = ["## Targets missed", ""]
        miss = []
        for n, tgt in TIME_TARGETS.items():
            inc = self.r(n, "incremental")
            if n not in self.timing:
                continue
            if not inc or not inc.get("ok"):
                miss.append(f"{n}: incremental flattening failed ({(inc or {}).get('error')})")
            elif inc.get("seconds") is None or inc["seconds"] > tgt:
                miss.append(f"{n}: incremental flattening {fmt_t(inc.get('seconds'))} s > target {tgt:g} s")
        for n in self.naive_meshes:
            F = self.meta(n).get("F") or 0
            inc, nai = self.r(n, "incremental"), self.r(n, "naive")
            if F >= SPEEDUP_MIN_FACES and inc and nai and inc.get("ok") and nai.get("ok") \
                    and inc.get("seconds") and nai.get("seconds"):
                ratio = nai["seconds"] / inc["seconds"]
                if ratio < SPEEDUP_TARGET:
                    miss.append(f"{n}: naive/incremental = {ratio:.1f}× < {SPEEDUP_TARGET:g}×")
        for n in self.quality:
            d = self.r(n, "incremental")
            if not d or not d.get("ok"):
                miss.append(f"{n}: default flattening failed ({(d or {}).get('error')})")
                continue
            q = self.quality_ok(n, d)
            if q:
                miss.append(f"{n}: {', '.join(q)} (candidates {d['cand']}, max |κ| {d['max_k']:.3f}, eps {d['eps']:.3f})")
        for n in getattr(self, "rounding", []):
            r = self.results.get(n, {}).get("round", {})
            tgt = ROUND_TARGETS.get(n)
            if not r.get("ok"):
                miss.append(f"(d) {n}: rounding failed ({r.get('error')})")
            elif tgt is not None and (r["greedy"].get("wall") is None or r["greedy"]["wall"] > tgt):
                miss.append(f"(d) {n}: greedy rounding {fmt_t(r['greedy'].get('wall'))} s > target {tgt:g} s")
        for n in sorted(self.results, key=lambda n: (self.meta(n).get("F") or 0, n)):
            for mode in ("incremental", "naive"):
                r = self.results[n].get(mode)
                if r is not None and not r.get("ok") and not (mode == "incremental" and n in self.quality):
                    miss.append(f"{n}: {mode} run failed ({r.get('error')})")
        miss.extend(self.pipeline_misses())
        L.extend(f"- {x}" for x in miss) if miss else L.append("- none")
        L.append("")
        return L


def scaling_svg(series, title: str) -> str:
    """A log-log scatter plot with fitted lines as SVG text (no plotting library:
    the benchmark script uses the standard library only). `series` is a list of
    (label, colour, [(F, seconds)])."""
    W, H, L, R, T, B = 720, 460, 70, 190, 40, 50
    allp = [p for _, _, pts in series for p in pts if p[0] > 0 and p[1] > 0]
    if len(allp) < 2:
        return ""
    lx = [math.log10(f) for f, _ in allp]
    ly = [math.log10(t) for _, t in allp]
    x0, x1 = math.floor(min(lx)), math.ceil(max(lx))
    y0, y1 = math.floor(min(ly)), math.ceil(max(ly))
    if x1 == x0:
        x1 += 1
    if y1 == y0:
        y1 += 1
    sx = lambda v: L + (v - x0) / (x1 - x0) * (W - L - R)
    sy = lambda v: H - B - (v - y0) / (y1 - y0) * (H - T - B)
    o = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
         f'<rect width="{W}" height="{H}" fill="white"/>',
         f'<text x="{W / 2}" y="22" text-anchor="middle" font-size="15">{title}</text>']
    for d in range(x0, x1 + 1):
        o.append(f'<line x1="{sx(d):.1f}" y1="{T}" x2="{sx(d):.1f}" y2="{H - B}" stroke="#ddd"/>')
        o.append(f'<text x="{sx(d):.1f}" y="{H - B + 16}" text-anchor="middle">1e{d}</text>')
    for d in range(y0, y1 + 1):
        o.append(f'<line x1="{L}" y1="{sy(d):.1f}" x2="{W - R}" y2="{sy(d):.1f}" stroke="#ddd"/>')
        o.append(f'<text x="{L - 6}" y="{sy(d) + 4:.1f}" text-anchor="end">1e{d} s</text>')
    o.append(f'<text x="{(L + W - R) / 2}" y="{H - 12}" text-anchor="middle">faces</text>')
    for i, (label, colour, pts) in enumerate(series):
        pts = [p for p in pts if p[0] > 0 and p[1] > 0]
        for f, t in pts:
            o.append(f'<circle cx="{sx(math.log10(f)):.1f}" cy="{sy(math.log10(t)):.1f}" r="3.5" fill="{colour}"/>')
        fit = loglog_fit(pts)
        text = label
        if fit:
            k, a0, _ = fit
            fa, fb = min(p[0] for p in pts), max(p[0] for p in pts)
            ya = (a0 + k * math.log(fa)) / math.log(10)
            yb = (a0 + k * math.log(fb)) / math.log(10)
            o.append(f'<line x1="{sx(math.log10(fa)):.1f}" y1="{sy(ya):.1f}" x2="{sx(math.log10(fb)):.1f}" '
                     f'y2="{sy(yb):.1f}" stroke="{colour}" stroke-width="1.5"/>')
            text += f" (k = {k:.2f})"
        y = T + 20 + 20 * i
        o.append(f'<circle cx="{W - R + 14}" cy="{y - 4}" r="4" fill="{colour}"/>')
        o.append(f'<text x="{W - R + 24}" y="{y}">{text}</text>')
    o.append("</svg>")
    return "\n".join(o) + "\n"


def loglog_fit(pts):
    pts = [(math.log(f), math.log(t)) for f, t in pts if f > 0 and t > 0]
    if len(pts) < 2:
        return None
    n = len(pts)
    mx = sum(x for x, _ in pts) / n
    my = sum(y for _, y in pts) / n
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    if sxx == 0:
        return None
    sxy = sum((x - mx) * (y - my) for x, y in pts)
    k = sxy / sxx
    a0 = my - k * mx
    ss_tot = sum((y - my) ** 2 for _, y in pts)
    ss_res = sum((y - (a0 + k * x)) ** 2 for x, y in pts)
    r2 = 1 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return k, a0, r2


def ensure_evaluator_deps():
    """The evaluator (run with this Python) needs numpy and scipy: install them
    with pip if missing, and stop before any measurement if that fails (else
    every evaluator verdict of the run would be a failure)."""
    try:
        common.ensure_python_packages(sys.executable, ["numpy", "scipy"], log)
    except RuntimeError as e:
        sys.exit(f"bench: numpy and scipy are needed by the evaluator and could not be installed: {e}")


def kept_sections(path: Path) -> str:
    """The sections other tools write into BENCHMARKS.md, each between
    `<!-- section X: ... -->` and `<!-- end of section X -->` (grid_bench.py's
    (k), the stress families' (l)), from the old file, to keep them."""
    try:
        old = path.read_text()
    except OSError:
        return ""
    blocks = [m.group(0) for m in re.finditer(r"<!-- section (\w+):.*?-->.*?<!-- end of section \1 -->", old, re.S)]
    return "".join("\n" + blk + "\n" for blk in blocks)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="target/release", help="directory with the stage binaries")
    ap.add_argument("--meshes", default=str(common.SHARED / "meshes"), help="shared mesh folder (with index.json)")
    ap.add_argument("--out", default=str(REPO / "BENCHMARKS.md"))
    ap.add_argument("--work", default="/tmp/incflat-bench", help="scratch folder (wiped at start)")
    ap.add_argument("--runs", type=int, default=3, help="repeats per timed measurement (median)")
    ap.add_argument("--timeout", type=int, default=1800, help="per-process timeout (s), non-literal runs")
    ap.add_argument("--literal-timeout", type=int, default=300, help="per-process timeout (s), literal runs")
    ap.add_argument("--config", default=None, help="pass this --config to cone-flatten (default: none)")
    ap.add_argument("--only", default=None, help="comma-separated mesh names (quick checks)")
    ap.add_argument("--no-naive", action="store_true")
    ap.add_argument("--no-literal", action="store_true")
    ap.add_argument("--sections", default=",".join(ALL_SECTIONS),
                    help="comma-separated sections to run and report (default: a,b,c,d,e,f,g,h,i,j)")
    ap.add_argument("--with-igea", action="store_true", help="include large/igea_268k in (e)")
    ap.add_argument("--evaluator", default=str(common.SHARED / "eval" / "evalparam.py"), help="independent evaluator")
    ap.add_argument("--external-cones", default=str(common.SHARED / "external-cones"),
                    help="folder with the external cone sets of (g)")
    args = ap.parse_args()
    bad = set(x.strip() for x in args.sections.split(",") if x.strip()) - set(ALL_SECTIONS)
    if bad:
        ap.error(f"--sections: unknown {', '.join(sorted(bad))} (known: {','.join(ALL_SECTIONS)})")
    os.chdir(REPO)
    if {"e", "g", "i", "j"} & set(x.strip() for x in args.sections.split(",")):
        ensure_evaluator_deps()
    b = Bench(args)
    b.run()
    text = b.report() + kept_sections(Path(args.out))
    Path(args.out).write_text(text)
    log(f"wrote {args.out} ({b.elapsed / 60:.1f} min)")


if __name__ == "__main__":
    main()
