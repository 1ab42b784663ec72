#!/usr/bin/env python3
"""incflat benchmark: flattening time (incremental vs naive), candidate quality
(safeguarded default vs the paper's literal loop) and scaling, in one run.

Python 3.11 standard library only. Runs every measurement sequentially (the
machine is shared: never two benchmarks at once) and writes BENCHMARKS.md.

    python3 tools/bench/bench.py                 # full run (what `make bench` does)
    python3 tools/bench/bench.py --only fandisk,bunny_1k --out /tmp/B.md   # quick check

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

REPO = Path(__file__).resolve().parents[2]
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


# --- small helpers -----------------------------------------------------------
def log(msg: str) -> None:
    print(f"[bench {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def read_text(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except OSError:
        return ""


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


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


def cell(s: str) -> str:
    """Text safe inside a markdown table cell."""
    return s.replace("|", "\\|")


def last_line(text: str, n: int = 160) -> str:
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    s = lines[-1] if lines else ""
    s = s.replace("|", "/")
    return s if len(s) <= n else s[: n - 1] + "…"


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
                "timeout": rc == 124, "cmd": " ".join(argv)}


# --- the pipeline ------------------------------------------------------------
class Bench:
    def __init__(self, args):
        self.args = args
        self.meshes_root = Path(args.meshes)
        idx = json.loads((self.meshes_root / "index.json").read_text())
        self.index = {m["name"]: m for m in idx["meshes"]}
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
        self.runner = Runner(self.work, ensure_gnu_time())
        self.config = ["--config", str(Path(args.config).resolve())] if args.config else []
        self.results: dict = {}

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
        r = subprocess.run([str(self.bin / "incflat-inspect"), "--json", str(art)],
                           capture_output=True, text=True)
        if r.returncode != 0:
            return None
        try:
            return json.loads(r.stdout)
        except json.JSONDecodeError:
            return None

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

    def round_cones(self, name) -> dict:
        """cone-round round on the incremental CAND artifact: median of `runs`
        (incremental), one naive run for the ratio."""
        rec = self.results.setdefault(name, {})
        flat = self.flatten(name, "incremental")
        d = self.mesh_dir(name)
        out = {"ok": False, "runs": []}
        rec["round"] = out
        if not flat.get("ok"):
            out["error"] = "flattening failed"
            return out
        for solver, n in (("incremental", self.args.runs), ("naive", 1)):
            for i in range(n):
                log(f"{name}: cone-round {solver} run {i + 1}/{n}")
                art = d / f"cones-{solver}.art"
                argv = [str(self.bin / "cone-round"), "round", "--mesh", str(d / "mesh.art"), "--geometry",
                        str(d / "geometry.art"), "--candidates", str(d / "cand-incremental.art"), "-o", str(art)]
                if solver == "naive":
                    cfg = d / "round-naive.toml"
                    cfg.write_text('solver = "naive"\n')
                    argv += ["--config", str(cfg)]
                r = self.runner.run(argv, self.args.timeout)
                out["runs"].append({"solver": solver, "wall": r["wall"], "rc": r["rc"]})
                if r["rc"] != 0:
                    out["error"] = f"{solver}: rc={r['rc']}: {last_line(r['stderr'])}"
                    return out
        j = self.inspect(d / "cones-incremental.art")
        s = (j or {}).get("summary", {})
        out["cones"] = s.get("cones", {}).get("count")
        out["by_k"] = s.get("cones", {}).get("by_k", {})
        out["wall"] = median([r["wall"] for r in out["runs"] if r["solver"] == "incremental"])
        out["naive_wall"] = median([r["wall"] for r in out["runs"] if r["solver"] == "naive"])
        out["ok"] = True
        return out

    def report_rounding(self) -> list[str]:
        L = ["## (d) Rounding (cone-round)", "",
             "`cone-round round` on the safeguarded candidates of (b): whole-process wall time, median of "
             f"{self.args.runs} runs (incremental solver), the naive solver once; cones by index k; the paper's "
             "T_rnd and N_final (Table 1). Targets: fandisk <= 0.5 s, elephant and bunny_closed <= 3 s, every "
             "cone k = +-1, and on fandisk / elephant a cone count between the paper's and twice it.", "",
             "| mesh | F | cones | by k | wall s | naive wall s | naive / incr. | paper T_rnd s | paper N_final | target s | meets |",
             "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---|"]
        for n in getattr(self, "rounding", []):
            r = self.results.get(n, {}).get("round", {})
            m = self.meta(n)
            p = PAPER.get(n, {})
            if not r.get("ok"):
                L.append(f"| {n} | {m.get('F')} | failed: {cell(str(r.get('error')))} | | | | | | | | ✗ |")
                continue
            byk = ", ".join(f"{k}: {v}" for k, v in sorted(r["by_k"].items(), key=lambda kv: int(kv[0])))
            ok = r["wall"] <= ROUND_TARGETS.get(n, float("inf")) and all(abs(int(k)) == 1 for k in r["by_k"])
            if "cones" in p:
                ok = ok and p["cones"] <= (r["cones"] or 0) <= 2 * p["cones"]
            ratio = r["naive_wall"] / r["wall"] if r["wall"] else None
            L.append(f"| {n} | {m.get('F')} | {r['cones']} | {byk} | {fmt(r['wall'])} | {fmt(r['naive_wall'])} | "
                     f"{fmt(ratio, 1)}× | {fmt(p.get('t_rnd'))} | {p.get('cones', '–')} | "
                     f"{fmt(ROUND_TARGETS.get(n))} | {'✓' if ok else '✗'} |")
        L.append("")
        return L

    # -- the whole run
    def run(self):
        only = set(self.args.only.split(",")) if self.args.only else None
        sel = lambda names: [n for n in names if only is None or n in only]  # noqa: E731
        self.timing = sel(TIMING_MESHES)
        self.quality = sel(CLOSED_MESHES + BOUNDARY_MESHES)
        self.scaling = sorted(sel(SCALING_MESHES), key=lambda n: (self.meta(n).get("F") or 0, n))
        self.rounding = sel(ROUND_MESHES)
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
        self.load_end = os.getloadavg()
        self.elapsed = time.perf_counter() - t0
        raw = self.work / "results.json"
        raw.write_text(json.dumps(self.results, indent=1, default=str))
        log(f"raw results: {raw}")

    @staticmethod
    def git_state():
        def sh(*a):
            try:
                return subprocess.run(a, capture_output=True, text=True, cwd=REPO).stdout.strip()
            except OSError:
                return ""
        return (sh("git", "rev-parse", "HEAD") or "unknown",
                bool(sh("git", "status", "--porcelain", "--untracked-files=no")))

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
            f"- cone-flatten config: {'`' + self.args.config + '`' if self.args.config else 'built-in defaults (no `--config`)'}",
        ]

    def report(self) -> str:
        L: list[str] = []
        a = L.append
        a("# Benchmarks")
        a("")
        a("Generated by `make bench` (`tools/bench/bench.py`); do not edit by hand. All numbers come from one "
          "run, measured sequentially (one process at a time). Times are medians of "
          f"{self.args.runs} runs unless stated. \"Flatten s\" is the `seconds` field of `cone-flatten --stats` "
          "(the flattening loop only, without artifact I/O); \"wall\" is the whole process.")
        a("")
        a("## Machine")
        a("")
        L.extend(self.machine())
        a("")
        L.extend(self.report_timing())
        L.extend(self.report_quality())
        L.extend(self.report_scaling())
        L.extend(self.report_rounding())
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
        for n in sorted(self.results, key=lambda n: (self.meta(n).get("F") or 0, n)):
            for mode in ("incremental", "naive"):
                r = self.results[n].get(mode)
                if r is not None and not r.get("ok") and not (mode == "incremental" and n in self.quality):
                    miss.append(f"{n}: {mode} run failed ({r.get('error')})")
        L.extend(f"- {x}" for x in miss) if miss else L.append("- none")
        L.append("")
        return L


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


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="target/release", help="directory with the stage binaries")
    ap.add_argument("--meshes", default="/work/shared/meshes", help="shared mesh folder (with index.json)")
    ap.add_argument("--out", default=str(REPO / "BENCHMARKS.md"))
    ap.add_argument("--work", default="/tmp/incflat-bench", help="scratch folder (wiped at start)")
    ap.add_argument("--runs", type=int, default=3, help="repeats per timed measurement (median)")
    ap.add_argument("--timeout", type=int, default=1800, help="per-process timeout (s), non-literal runs")
    ap.add_argument("--literal-timeout", type=int, default=300, help="per-process timeout (s), literal runs")
    ap.add_argument("--config", default=None, help="pass this --config to cone-flatten (default: none)")
    ap.add_argument("--only", default=None, help="comma-separated mesh names (quick checks)")
    ap.add_argument("--no-naive", action="store_true")
    ap.add_argument("--no-literal", action="store_true")
    args = ap.parse_args()
    os.chdir(REPO)
    b = Bench(args)
    b.run()
    text = b.report()
    Path(args.out).write_text(text)
    log(f"wrote {args.out} ({b.elapsed / 60:.1f} min)")


if __name__ == "__main__":
    main()
