"""Helpers shared by the Python tools under tools/ (standard library only).

Import with `sys.path.insert(0, <repo>/tools)` then `import common`.

What is here, and which tools use it:

* paths: `REPO`, `SHARED`, `shared_dir()`, `rel()`;
* processes: `child_env()` (without the parent make's flags), `start()` (own
  process group, no stdin), `wait_or_kill()` / `kill_group()` (timeouts),
  `prebuilt_make_args()` (make with prebuilt binaries, no cargo);
* the stages' output: `inspect_json()` (`incflat-inspect --json`),
  `read_json()`, `read_text()`, and arap-global's stderr summary line
  (`arap_summary_line()`, `parse_arap_summary()`, `parm_summary_from_stderr()`);
* meshes: `load_index()` / `clean_meshes()` (the shared index.json),
  `off_to_obj()` / `ply_to_obj()` / `obj_for_evaluator()` (the evaluator reads OBJ only);
* `git_state()`, `ensure_python_packages()` (numpy/scipy for the evaluator);
* markdown formatting: `fmt()`, `cell()`, `median()`.
"""
from __future__ import annotations

import json
import math
import os
import re
import shutil
import signal
import statistics
import struct
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
# The shared folder (meshes with index.json, eval/, external-cones/): $INCFLAT_SHARED or ../shared beside the repo.
SHARED = Path(os.environ.get("INCFLAT_SHARED", REPO.parent / "shared")).resolve()


def shared_dir() -> Path | None:
    """The shared folder (meshes, eval, external cones): $INCFLAT_SHARED or ../shared beside the repo."""
    return SHARED if (SHARED / "meshes").is_dir() else None


def rel(p) -> str:
    """p relative to the repository when it is inside it, else as given."""
    try:
        return str(Path(p).resolve().relative_to(REPO))
    except ValueError:
        return str(p)


def read_text(path: Path) -> str:
    """The file's text ("" when it cannot be read)."""
    try:
        return Path(path).read_text(errors="replace")
    except OSError:
        return ""


def read_json(path: Path):
    """The parsed JSON file, or None when it is missing or not JSON."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


# Fields of cone-flatten's stats that are timings: they differ between any two runs.
TIMING_KEYS = frozenset({"seconds", "step_seconds", "t_factor", "t_solve", "t_update"})


def without_timings(x):
    """A parsed JSON value without its TIMING_KEYS fields (recursively)."""
    if isinstance(x, dict):
        return {k: without_timings(v) for k, v in x.items() if k not in TIMING_KEYS}
    if isinstance(x, list):
        return [without_timings(v) for v in x]
    return x


# --- processes ------------------------------------------------------------------------------------------------
# What a parent make passes down to a nested make: `make compare MESH=x` must not
# leak MESH=x (or -s, -n, -j) into the tool's own `make run MESH=...`.
MAKE_ENV = ("MAKEFLAGS", "MFLAGS", "MAKELEVEL", "MAKEOVERRIDES", "MAKE_TERMOUT", "MAKE_TERMERR")


def child_env(**extra: str) -> dict:
    """The environment for child processes: os.environ without the parent make's flags, plus `extra`."""
    env = {k: v for k, v in os.environ.items() if k not in MAKE_ENV}
    env.update(extra)
    return env


def prebuilt_make_args(bin_dir) -> list[str]:
    """make arguments that run the pipeline with the prebuilt stage binaries in
    bin_dir and skip the `build` target (no cargo): `-o build BIN=<bin_dir>`.
    Empty for None (make builds target/<profile> as usual)."""
    if bin_dir is None or str(bin_dir) == "":
        return []
    return ["-o", "build", f"BIN={bin_dir}"]


def start(argv: list[str], *, cwd=REPO, stdout=None, stderr=None, env: dict | None = None,
          preexec_fn=None) -> subprocess.Popen:
    """Popen in its own process group (so a timeout can kill make and its
    stages together), stdin from /dev/null, env = child_env() by default.
    Raises OSError when argv[0] cannot be started."""
    return subprocess.Popen([str(a) for a in argv], cwd=cwd, stdout=stdout, stderr=stderr,
                            stdin=subprocess.DEVNULL, env=child_env() if env is None else env,
                            start_new_session=True, preexec_fn=preexec_fn)


def kill_group(proc: subprocess.Popen, grace: float = 10.0) -> None:
    """SIGTERM proc's process group (make then deletes the target it was
    building), SIGKILL after `grace` seconds. Only the group of a child that
    start() made; stray processes that left it are not hunted."""
    try:
        os.killpg(proc.pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    try:
        proc.wait(timeout=grace)
    except subprocess.TimeoutExpired:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()


def wait_or_kill(proc: subprocess.Popen, timeout: float | None) -> bool:
    """Waits for proc; on timeout kills its process group. True when it timed out."""
    try:
        proc.wait(timeout=timeout)
        return False
    except subprocess.TimeoutExpired:
        kill_group(proc)
        return True


def first_error(text: str) -> str:
    """The first line of a stage's stderr that starts with `error` (any case), else its last non-empty line."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return next((ln for ln in lines if ln.lower().startswith("error")), lines[-1] if lines else "")


def inspect_json(inspect_bin, art, timeout: float | None = 300):
    """`incflat-inspect --json art`: (the parsed document, None), or (None, a one-line error)."""
    try:
        r = subprocess.run([str(inspect_bin), "--json", str(art)], capture_output=True, text=True,
                           timeout=timeout, stdin=subprocess.DEVNULL)
    except OSError as e:
        return None, f"cannot run incflat-inspect: {e}"
    except subprocess.TimeoutExpired:
        return None, f"incflat-inspect timed out after {timeout:.0f} s"
    if r.returncode != 0:
        return None, f"incflat-inspect exit {r.returncode}: {first_error(r.stderr) or '(no message)'}"
    try:
        return json.loads(r.stdout), None
    except json.JSONDecodeError as e:
        return None, f"incflat-inspect printed invalid JSON: {e}"


def git_state(full: bool = False) -> dict:
    """HEAD (short unless full) and the number of modified tracked files, by
    read-only git commands: {"head", "modified_files", "dirty", "git"}; head and
    modified_files are None where git cannot tell (no git, not a checkout)."""
    out = {"head": None, "modified_files": None, "dirty": None, "git": shutil.which("git") is not None}
    try:
        r = subprocess.run(["git", "rev-parse", *([] if full else ["--short"]), "HEAD"], cwd=REPO,
                           capture_output=True, text=True, timeout=30)
        if r.returncode == 0:
            out["head"] = r.stdout.strip() or None
        r = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO,
                           capture_output=True, text=True, timeout=30)
        if r.returncode == 0:
            out["modified_files"] = len(r.stdout.strip().splitlines()) if r.stdout.strip() else 0
            out["dirty"] = out["modified_files"] > 0
    except (OSError, subprocess.SubprocessError):
        out["git"] = False
    return out


def ensure_python_packages(python, packages: list[str], log=None) -> dict:
    """{package: version} for `python`, after `python -m pip install` of the
    missing ones. Raises RuntimeError when they cannot be installed (the
    evaluator, numpy and scipy, cannot run then)."""
    probe = ("import json, importlib, importlib.metadata as m; ps = %r; [importlib.import_module(p) for p in ps]; "
             "print(json.dumps({p: m.version(p) for p in ps}))" % list(packages))

    def versions():
        try:
            r = subprocess.run([str(python), "-c", probe], capture_output=True, text=True, env=child_env())
        except OSError:
            return None
        try:
            return json.loads(r.stdout) if r.returncode == 0 else None
        except ValueError:
            return None

    v = versions()
    if v is not None:
        return v
    if log:
        log(f"pip install {' '.join(packages)} for {python}")
    r = subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", *packages],
                       capture_output=True, text=True, env=child_env())
    if r.returncode != 0:
        raise RuntimeError(f"pip install {' '.join(packages)} failed: {(r.stderr or r.stdout).strip()[-800:]}")
    v = versions()
    if v is None:
        raise RuntimeError(f"{python} still cannot import {', '.join(packages)} after pip install")
    return v


# --- the shared meshes -----------------------------------------------------------------------------------------
DIRTY_FOLDERS = {"dirty"}       # not clean: the corpus's deliberately broken inputs
BIG_MESHES = {"igea_268k"}      # left out of the default sets unless asked for


def venv_python(venv: Path, log=None) -> Path:
    """The python of the virtual environment `venv`, created with `python3 -m
    venv` when missing. Raises RuntimeError when it cannot be created."""
    py = Path(venv) / "bin" / "python"
    if not py.exists():
        if log:
            log(f"creating virtual environment {rel(venv)}")
        r = subprocess.run([sys.executable, "-m", "venv", str(venv)], capture_output=True, text=True, env=child_env())
        if r.returncode != 0:
            raise RuntimeError(f"python3 -m venv {venv} failed: {r.stderr.strip()[-500:]}")
    return py


def ensure_libigl(python, log=None) -> bool:
    """Whether `python` can import igl (libigl's Python package, which the
    quad evaluator needs for its fidelity and orientation checks), after a
    `pip install libigl` when it cannot."""
    probe = [str(python), "-c", "import igl"]
    if subprocess.run(probe, capture_output=True).returncode == 0:
        return True
    if log:
        log(f"pip install libigl for {python}")
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "libigl"],
                   capture_output=True, text=True, env=child_env())
    return subprocess.run(probe, capture_output=True).returncode == 0


def load_index(meshes_dir: Path) -> dict:
    """index.json of the shared meshes: {name: entry} in the file's order."""
    idx = json.loads((Path(meshes_dir) / "index.json").read_text())
    return {m["name"]: m for m in idx["meshes"]}


def clean_meshes(index: dict, with_big: bool = False) -> list[str]:
    """The names of the clean meshes (not dirty/; the big ones only with with_big), in index order."""
    return [n for n, m in index.items() if m.get("folder") not in DIRTY_FOLDERS and (with_big or n not in BIG_MESHES)]


# --- OFF / PLY -> OBJ, for the evaluator's --input (it reads OBJ only) ---------------------------------------------
class MeshFormatError(ValueError):
    """An OFF or PLY file the converters cannot read (the message names the file and the line)."""


def _write_obj(dst: Path, src_name: str, positions: list, polygons: list, n_lines: list) -> None:
    """v lines as given (strings), then the polygons fan-triangulated from their first corner."""
    nv = len(positions)
    out = [f"# {src_name} converted to OBJ by tools/common.py (same vertex order; polygons "
           "fan-triangulated from their first corner, as mesh-io does)"]
    out += ["v " + " ".join(p) for p in positions]
    for k, poly in enumerate(polygons):
        for i in poly:
            if i < 0 or i >= nv:
                raise MeshFormatError(f"{src_name}: {n_lines[k]}: vertex index {i} out of range ({nv} vertices)")
        for j in range(1, len(poly) - 1):
            out.append(f"f {poly[0] + 1} {poly[j] + 1} {poly[j + 1] + 1}")
    dst = Path(dst)
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.write_text("\n".join(out) + "\n")


def _float_token(tok: bytes, where: str) -> str:
    s = tok.decode("ascii", "replace")
    try:
        float(s)
    except ValueError:
        raise MeshFormatError(f"{where}: invalid number `{s}`") from None
    return s


def _int_token(tok: bytes, where: str) -> int:
    try:
        return int(tok)
    except ValueError:
        raise MeshFormatError(f"{where}: invalid integer `{tok.decode('ascii', 'replace')}`") from None


def read_off(data: bytes, name: str = "OFF"):
    """ASCII OFF as mesh-io reads it: (positions as the strings written, polygons
    as 0-based index lists, polygon line labels). Line based; `#` starts a
    comment anywhere; blank lines are skipped; the header keyword is optional
    (`OFF` with the prefixes `ST`, `C`, `N`: `COFF`, `NOFF`, `STOFF`, ...;
    `4OFF`, `nOFF` and `OFF BINARY` are refused); the counts `nv nf [ne]` stand
    on the header line or the next one; what follows x y z on a vertex line
    (normals, colours) and the indices on a face line (colours) is ignored."""
    lines = ((no, raw.split(b"#", 1)[0].split()) for no, raw in enumerate(data.split(b"\n"), 1))
    lines = ((no, t) for no, t in lines if t)
    first = next(lines, None)
    if first is None:
        raise MeshFormatError(f"{name}: empty OFF file")
    no, toks = first
    if toks[0].isdigit():
        counts = toks  # header keyword omitted
    else:
        head = toks[0].decode("ascii", "replace")
        if not head.endswith("OFF"):
            raise MeshFormatError(f"{name}: line {no}: expected an `OFF` header, found `{head}`")
        prefix = head[:-3]
        for p in ("ST", "C", "N"):
            prefix = prefix[len(p):] if prefix.startswith(p) else prefix
        if prefix:
            kind = "homogeneous or n-dimensional coordinates" if "4" in prefix or "n" in prefix else "unknown"
            raise MeshFormatError(f"{name}: line {no}: OFF variant `{head}` not supported ({kind})")
        if len(toks) > 1 and toks[1].upper() == b"BINARY":
            raise MeshFormatError(f"{name}: binary OFF not supported")
        counts = toks[1:]
    if not counts:
        nxt = next(lines, None)
        if nxt is None:
            raise MeshFormatError(f"{name}: line {no}: file ends before the counts line `nv nf ne`")
        no, counts = nxt
    if len(counts) < 2 or not all(c.isdigit() for c in counts[:3]):
        raise MeshFormatError(f"{name}: line {no}: expected the counts `nv nf [ne]`")
    nv, nf = int(counts[0]), int(counts[1])
    positions, polygons, where = [], [], []
    for k in range(nv):
        line = next(lines, None)
        if line is None:
            raise MeshFormatError(f"{name}: file ends after {k} of {nv} vertices")
        no, t = line
        if len(t) < 3:
            raise MeshFormatError(f"{name}: line {no}: vertex {k} has {len(t)} coordinates, expected 3")
        positions.append([_float_token(x, f"{name}: line {no}") for x in t[:3]])
    for k in range(nf):
        line = next(lines, None)
        if line is None:
            raise MeshFormatError(f"{name}: file ends after {k} of {nf} faces")
        no, t = line
        n = _int_token(t[0], f"{name}: line {no}")
        if n < 3:
            raise MeshFormatError(f"{name}: line {no}: face has {n} vertices, at least 3 are needed")
        if len(t) - 1 < n:
            raise MeshFormatError(f"{name}: line {no}: face has {n} vertices but only {len(t) - 1} indices")
        polygons.append([_int_token(x, f"{name}: line {no}") for x in t[1:n + 1]])
        where.append(f"line {no}")
    return positions, polygons, where


def off_to_obj(src: Path, dst: Path) -> None:
    """ASCII OFF -> OBJ `v`/`f` lines in the file's vertex and face order, the
    coordinates copied as written, polygons fan-triangulated from their first
    corner (what mesh-io's import does, so the evaluator's --input check
    compares like with like). Edge cases, as mesh-io's reader (read_off):
    comments (`#` anywhere), blank lines, counts on the header line or the
    next, no header keyword, `COFF`/`NOFF`/`STOFF`/... headers, colours or
    normals after the numbers of a line, polygon faces; refused with
    MeshFormatError: `4OFF`/`nOFF`/binary OFF, a truncated file, a face of
    fewer than 3 corners or with too few indices, a bad number, an index out
    of range."""
    src = Path(src)
    positions, polygons, where = read_off(src.read_bytes(), src.name)
    _write_obj(dst, src.name, positions, polygons, where)


_PLY_TYPES = {"char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h", "int16": "h", "ushort": "H",
              "uint16": "H", "int": "i", "int32": "i", "uint": "I", "uint32": "I", "float": "f", "float32": "f",
              "double": "d", "float64": "d"}


def read_ply(data: bytes, name: str = "PLY"):
    """PLY (ascii, binary_little_endian, binary_big_endian; version 1.0) as
    mesh-io reads it: (positions as strings, polygons as 0-based index lists,
    polygon labels). The header is read line by line (`comment` and
    `obj_info` lines skipped, `\\r\\n` endings allowed) and the data starts right
    after the `end_header` line's newline; any elements and properties may be
    declared: x, y, z of `vertex` (any numeric type) and the list
    `vertex_indices` (or `vertex_index`) of `face` are taken, every other
    element and property is skipped, an element without properties holds no
    data. ASCII data is a stream of tokens (line breaks anywhere); ASCII
    coordinates are copied as written, binary ones written as the shortest
    repr of their value."""
    pos, line_no, fmt, elements = 0, 0, None, []  # elements: [name, count, [(name, type | (count, item))]]
    while True:
        if pos >= len(data):
            raise MeshFormatError(f"{name}: PLY header has no `end_header` line")
        nl = data.find(b"\n", pos)
        raw, pos = (data[pos:], len(data)) if nl < 0 else (data[pos:nl], nl + 1)
        line_no += 1
        t = raw.rstrip(b"\r").decode("ascii", "replace").split()
        where = f"{name}: line {line_no}"
        if line_no == 1:
            if t != ["ply"]:
                raise MeshFormatError(f"{name}: not a PLY file (no `ply` magic line)")
            continue
        if not t or t[0] in ("comment", "obj_info"):
            continue
        if t[0] == "end_header":
            break
        if t[0] == "format":
            if len(t) < 3 or t[1] not in ("ascii", "binary_little_endian", "binary_big_endian"):
                raise MeshFormatError(f"{where}: unknown PLY format `{' '.join(t[1:])}`")
            try:
                version_ok = float(t[2]) == 1.0
            except ValueError:
                version_ok = False
            if not version_ok:
                raise MeshFormatError(f"{where}: PLY version `{t[2]}` not supported (only 1.0)")
            fmt = t[1]
        elif t[0] == "element":
            if len(t) < 3 or not t[2].isdigit():
                raise MeshFormatError(f"{where}: bad element line")
            elements.append([t[1], int(t[2]), []])
        elif t[0] == "property":
            if not elements:
                raise MeshFormatError(f"{where}: property before any element")
            if len(t) >= 5 and t[1] == "list" and t[2] in _PLY_TYPES and t[3] in _PLY_TYPES:
                if t[2] in ("float", "float32", "double", "float64"):
                    raise MeshFormatError(f"{where}: list count type `{t[2]}` is not an integer type")
                elements[-1][2].append((t[4], (t[2], t[3])))
            elif len(t) >= 3 and t[1] in _PLY_TYPES:
                elements[-1][2].append((t[2], t[1]))
            else:
                raise MeshFormatError(f"{where}: bad property line `{' '.join(t)}`")
        else:
            raise MeshFormatError(f"{where}: unknown PLY header keyword `{t[0]}`")
    if fmt is None:
        raise MeshFormatError(f"{name}: PLY header has no `format` line")
    for role in ("vertex", "face"):
        if sum(1 for e in elements if e[0] == role) != 1:
            raise MeshFormatError(f"{name}: PLY header must declare exactly one `{role}` element")
    vprops = {p: ty for p, ty in next(e for e in elements if e[0] == "vertex")[2]}
    fprops = [p for p, _ in next(e for e in elements if e[0] == "face")[2]]
    for c in ("x", "y", "z"):
        if not isinstance(vprops.get(c), str):
            raise MeshFormatError(f"{name}: PLY vertex element has no scalar `{c}` property")
    flist = next((p for p in fprops if p in ("vertex_indices", "vertex_index")), None)
    if flist is None or isinstance(dict(next(e for e in elements if e[0] == "face")[2])[flist], str):
        raise MeshFormatError(f"{name}: PLY face element has no `vertex_indices` (or `vertex_index`) list")

    if fmt == "ascii":
        toks, ti = data[pos:].split(), 0

        def read(ty, what):
            nonlocal ti
            if ti >= len(toks):
                raise MeshFormatError(f"{name}: {what}: file ends early")
            tok, ti = toks[ti], ti + 1
            if _PLY_TYPES[ty] in "fd":
                return _float_token(tok, f"{name}: {what}")
            return _int_token(tok, f"{name}: {what}")
    else:
        bo = "<" if fmt == "binary_little_endian" else ">"

        def read(ty, what):
            nonlocal pos
            c = _PLY_TYPES[ty]
            try:
                v = struct.unpack_from(bo + c, data, pos)[0]
            except struct.error:
                raise MeshFormatError(f"{name}: {what}: file ends early") from None
            pos += struct.calcsize(c)
            return repr(float(v)) if c in "fd" else v

    def index(v, what):
        f = float(v)
        if not (math.isfinite(f) and f == int(f)):
            raise MeshFormatError(f"{name}: {what}: invalid vertex index {v}")
        return int(f)

    positions, polygons, where = [], [], []
    for ename, count, props in elements:
        if not props:
            continue  # no data at all, whatever the count
        for k in range(count):
            what = f"{ename} {k}"
            row = {}
            for pname, ty in props:
                if isinstance(ty, str):
                    row[pname] = read(ty, what)
                else:
                    n = read(ty[0], what)
                    if n < 0:
                        raise MeshFormatError(f"{name}: {what}: invalid list length {n}")
                    row[pname] = [read(ty[1], what) for _ in range(n)]
            if ename == "vertex":
                positions.append([str(row[c]) for c in ("x", "y", "z")])
            elif ename == "face":
                poly = [index(v, what) for v in row[flist]]
                if len(poly) < 3:
                    raise MeshFormatError(f"{name}: {what}: face has {len(poly)} vertices, at least 3 are needed")
                polygons.append(poly)
                where.append(what)
    return positions, polygons, where


def ply_to_obj(src: Path, dst: Path) -> None:
    """PLY -> OBJ like off_to_obj (same vertex order, polygons fan-triangulated
    from their first corner, indices checked); see read_ply for the formats
    and header variants it takes."""
    src = Path(src)
    positions, polygons, where = read_ply(src.read_bytes(), src.name)
    _write_obj(dst, src.name, positions, polygons, where)


def obj_for_evaluator(src: Path, dst: Path) -> tuple[Path | None, str | None]:
    """The evaluator's --input (it reads OBJ only): (src, None) for an OBJ,
    (dst, None) after converting an OFF or PLY file to dst, (None, why) when
    there is no converter (glTF) or the conversion failed."""
    src = Path(src)
    suf = src.suffix.lower()
    if suf == ".obj":
        return src, None
    conv = {".off": off_to_obj, ".ply": ply_to_obj}.get(suf)
    if conv is None:
        return None, f"the evaluator needs an OBJ input; no converter for {suf or 'files without a suffix'}"
    try:
        conv(src, dst)
        return Path(dst), None
    except (OSError, ValueError) as e:
        return None, f"{suf[1:].upper()} -> OBJ for the evaluator failed: {e}"


# --- arap-global's summary line (stderr) ---------------------------------------------------------------------
# crates/arap-global/src/main.rs prints, on one line:
#   arap-global: 85 iterations (converged, within 1% of the final energy after 1), energy 2.564017e-2;
#   distortion mean 0.1263, area-weighted 0.1263, max 1.415, 90.9% below 0.2, 0 flipped, 2 cones folded,
#   2 branch points, min det J 4.48e-2; 20 cones, 513 seam edges, seam residual 1.8e-16
_NUM = r"([-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|NaN|nan|inf))"
ARAP_FIELDS = {  # field: (regex on the line, type)
    "iterations": (r"^arap-global: (\d+) iterations\b", int),
    "converged": (r"\((not converged|converged)\b", "converged"),
    "to_1pct": (r"within 1% of the final energy after (\d+)\b", int),
    "energy": (rf"\), energy {_NUM}", float),
    "mean": (rf"distortion mean {_NUM}", float),
    "area_weighted": (rf"area-weighted {_NUM}", float),
    "max": (rf"\bmax {_NUM}", float),
    "below_0_2": (rf"{_NUM}% below 0\.2\b", "percent"),
    "flipped": (r"\b(\d+) flipped\b", int),
    "folded_cones": (r"\b(\d+) cones? folded\b", int),
    "branch_points": (r"\b(\d+) branch points?\b", int),
    "min_det": (rf"min det J {_NUM}", float),
    "cones": (r"\b(\d+) cones,", int),
    "seam_edges": (r"\b(\d+) seam edges\b", int),
    "seam_residual": (rf"seam residual {_NUM}", float),
}


def arap_summary_line(text: str) -> str | None:
    """The last `arap-global: ...` line of a stage log (stderr, or make's output), or None."""
    m = [ln.strip() for ln in text.splitlines() if ln.startswith("arap-global:")]
    return m[-1] if m else None


def parse_arap_summary(text: str) -> dict | None:
    """arap-global's summary line, from a log that contains it: {"line": the
    line, and every field of ARAP_FIELDS}. None when there is no such line. A
    field the line does not have (the format changed) is None, never 0: the
    callers report it as unknown, and tools/tests/test_common.py fails on the
    real output when a field goes missing."""
    line = arap_summary_line(text)
    if line is None:
        return None
    out = {"line": line}
    for k, (rx, ty) in ARAP_FIELDS.items():
        m = re.search(rx, line)
        if m is None:
            out[k] = None
        elif ty == "converged":
            out[k] = m.group(1) == "converged"
        elif ty == "percent":
            out[k] = float(m.group(1)) / 100
        else:
            out[k] = ty(m.group(1))
    return out


def missing_arap_fields(parsed: dict | None) -> list[str]:
    """The ARAP_FIELDS a parse_arap_summary result lacks (all of them for None)."""
    return list(ARAP_FIELDS) if parsed is None else [k for k in ARAP_FIELDS if parsed.get(k) is None]


def parm_summary_from_stderr(text: str) -> dict | None:
    """Fallback for when incflat-inspect cannot read a PARM artifact: the PARM
    summary fields (as `incflat-inspect --json` names them) that arap-global's
    summary line prints (rounded there); fields the line lacks are None. None
    when there is no summary line or it lacks the iterations, convergence,
    energy or mean distortion."""
    p = parse_arap_summary(text)
    if p is None or any(p[k] is None for k in ("iterations", "converged", "energy", "mean")):
        return None
    return {"arap": {k: p[k] for k in ("iterations", "converged", "energy")},
            "distortion": {k: p[k] for k in ("mean", "area_weighted", "max", "below_0_2", "flipped", "min_det")},
            "seams": {"cones": p["cones"], "edges": p["seam_edges"], "max_residual": p["seam_residual"],
                      "folded_cones": p["folded_cones"], "branch_points": p["branch_points"]},
            "faces": None}


# --- markdown -----------------------------------------------------------------------------------------------------
def fmt(x, nd: int = 4, *, nonfinite: str | None = None, sci_outside: tuple | None = None) -> str:
    """A value for a table: – for None, yes/no for a bool, ints as is, floats
    to nd significant digits; a non-finite float as str(x) or `nonfinite`;
    with sci_outside=(lo, hi), a nonzero float outside lo <= |x| < hi in
    scientific notation with nd - 3 (at least 1) decimals."""
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if not isinstance(x, float):
        return str(x)
    if not math.isfinite(x):
        return str(x) if nonfinite is None else nonfinite
    if sci_outside and x != 0 and not sci_outside[0] <= abs(x) < sci_outside[1]:
        return f"{x:.{max(nd - 3, 1)}e}"
    return f"{x:.{nd}g}"


def cell(s, width: int | None = None) -> str:
    """Text safe inside a markdown table cell: one line, at most `width`
    characters (cut with …), `|` escaped; "" for None."""
    s = "" if s is None else str(s).replace("\r", " ").replace("\n", " ")
    if width and len(s) > width:
        s = s[:width - 1] + "…"
    return s.replace("|", "\\|")


def median(xs):
    """The median of the values that are not None, or None when there are none."""
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None

