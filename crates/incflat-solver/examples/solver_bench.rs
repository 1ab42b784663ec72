//! Benchmark of the constrained solver on a flattening-like growth sequence.
//!
//! `cargo run --release -p incflat-solver --example solver_bench -- mesh.obj [steps] [--no-naive]`
//!
//! Constrains interior vertices in order of increasing |K| with `d = -K`, in
//! `steps` solves (default 100) whose sizes decay geometrically (each step
//! adds 20% of what remains, at least one vertex), leaving the 1% largest |K|
//! (and one vertex per component) free. Prints, per path, the total time,
//! refactorization count, median per-solve time and max relative residual,
//! plus the factorization times of `L` (LLT of `L + D`) and of the KKT matrix.
//!
//! `... -- mesh.obj --columns` instead times the energy form's columns of 256
//! spread interior vertices, batched against single forward substitutions on
//! one factorization (medians of 5 alternating repetitions), and checks that
//! they agree bit for bit.

use std::time::Instant;

use discrete_geometry::{cotan_laplacian, Geometry};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Par, Side};
use incflat_mesh::{ManifoldMesh, VertexData, VertexId};
use incflat_solver::{ConstrainedSolver, SolveStats, SolverKind, SolverOptions};

type ObjMesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

fn read_obj(path: &str) -> Result<ObjMesh, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut v = Vec::new();
    let mut f = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let p: Vec<f64> = it.take(3).filter_map(|s| s.parse().ok()).collect();
                if p.len() != 3 {
                    return Err(format!("bad vertex line: {line}"));
                }
                v.push([p[0], p[1], p[2]]);
            }
            Some("f") => {
                let mut idx = Vec::new();
                for s in it {
                    let first = s.split('/').next().unwrap_or("");
                    let k: i64 = first.parse().map_err(|_| format!("bad face line: {line}"))?;
                    let k = if k < 0 { v.len() as i64 + k } else { k - 1 };
                    idx.push(k as u32);
                }
                for i in 1..idx.len().saturating_sub(1) {
                    f.push([idx[0], idx[i], idx[i + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok((v, f))
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        0.0
    } else {
        v[v.len() / 2]
    }
}

struct RunResult {
    total: f64,
    refactors: usize,
    median: f64,
    max_rel_residual: f64,
    stats: Vec<SolveStats>,
    phis: Vec<Vec<f64>>,
}

fn run(
    lap: &SparseColMat<usize, f64>,
    areas: &[f64],
    interior: &[bool],
    seq: &[Vec<bool>],
    d: &[f64],
    opts: SolverOptions,
    keep_phi: bool,
) -> Result<(RunResult, f64), String> {
    let t0 = Instant::now();
    let mut solver = ConstrainedSolver::new(lap, areas, interior, opts).map_err(|e| e.to_string())?;
    let t_new = t0.elapsed().as_secs_f64();
    let scale = d.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let mut times = Vec::new();
    let mut res = RunResult {
        total: 0.0,
        refactors: 0,
        median: 0.0,
        max_rel_residual: 0.0,
        stats: Vec::new(),
        phis: Vec::new(),
    };
    let start = Instant::now();
    for c in seq {
        let t = Instant::now();
        let sol = solver.solve(c, d).map_err(|e| e.to_string())?;
        times.push(t.elapsed().as_secs_f64());
        if sol.stats.refactored.is_some() {
            res.refactors += 1;
        }
        res.max_rel_residual = res.max_rel_residual.max(sol.residual / scale);
        res.stats.push(sol.stats);
        if keep_phi {
            res.phis.push(sol.phi);
        }
    }
    res.total = start.elapsed().as_secs_f64() + t_new;
    res.median = median(&mut times);
    Ok((res, t_new))
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .ok_or("usage: solver_bench mesh.obj [steps] [--no-naive] | solver_bench mesh.obj --columns")?;
    let steps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100);
    let with_naive = !args.iter().any(|a| a == "--no-naive");
    let (pos, faces) = read_obj(path)?;
    let mesh = ManifoldMesh::new(pos.len(), &faces).map_err(|e| format!("{e:?}"))?;
    let positions = VertexData::from_vec(pos);
    let geom = Geometry::new(&mesh, &positions).map_err(|e| e.to_string())?;
    let w = geom.cotan_weights().map_err(|e| e.to_string())?;
    let lap = cotan_laplacian(&mesh, w);
    let areas = geom.vertex_areas_barycentric().as_slice().to_vec();
    let k = geom.vertex_curvatures().as_slice().to_vec();
    let n = areas.len();
    let interior: Vec<bool> = (0..n).map(|i| !mesh.is_boundary_vertex(VertexId(i as u32))).collect();
    println!(
        "mesh {path}: {n} vertices, {} faces, {} interior",
        faces.len(),
        interior.iter().filter(|&&b| b).count()
    );

    if args.iter().any(|a| a == "--columns") {
        return columns_bench(&lap, &areas, &interior);
    }
    // Components (union-find on faces): keep the largest-|K| vertex of each free.
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for f in &faces {
        for e in 0..3 {
            let (a, b) = (
                find(&mut parent, f[e] as usize),
                find(&mut parent, f[(e + 1) % 3] as usize),
            );
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut comp_max: std::collections::BTreeMap<usize, usize> = Default::default();
    for i in 0..n {
        let r = find(&mut parent, i);
        let e = comp_max.entry(r).or_insert(i);
        if k[i].abs() > k[*e].abs() {
            *e = i;
        }
    }
    let mut order: Vec<usize> = (0..n).filter(|&i| interior[i]).collect();
    order.sort_by(|&a, &b| k[a].abs().total_cmp(&k[b].abs()).then(a.cmp(&b)));
    let target = order.len() - order.len() / 100 - 1;
    let keep_free: std::collections::BTreeSet<usize> = comp_max.values().copied().collect();
    let order: Vec<usize> = order
        .into_iter()
        .filter(|i| !keep_free.contains(i))
        .take(target)
        .collect();
    let mut seq = Vec::new();
    let mut c = vec![false; n];
    let mut done = 0usize;
    let mut sizes = Vec::new();
    for _ in 0..steps {
        if done >= order.len() {
            break;
        }
        let add = (((order.len() - done) as f64 * 0.1) as usize).max(1);
        for &v in &order[done..done + add] {
            c[v] = true;
        }
        done += add;
        sizes.push(add);
        seq.push(c.clone());
    }
    let d: Vec<f64> = k.iter().map(|x| -x).collect();
    println!(
        "sequence: {} solves, {} constrained at the end; step sizes {:?} ... {:?}",
        seq.len(),
        done,
        &sizes[..sizes.len().min(6)],
        &sizes[sizes.len().saturating_sub(3)..]
    );

    // LLT of L + D (L itself is singular), same pattern as L.
    {
        let mut trip = Vec::new();
        let l = lap.as_ref();
        for j in 0..n {
            for (i, &v) in l.row_idx_of_col(j).zip(l.val_of_col(j)) {
                trip.push(Triplet::new(i, j, v));
            }
            trip.push(Triplet::new(j, j, areas[j]));
        }
        let a = SparseColMat::try_new_from_triplets(n, n, &trip).map_err(|e| format!("{e:?}"))?;
        let t = Instant::now();
        let sym = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| format!("{e:?}"))?;
        let t_sym = t.elapsed().as_secs_f64();
        let mut vals = vec![0.0; sym.len_val()];
        let mut mem = MemBuffer::new(sym.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t = Instant::now();
            sym.factorize_numeric_llt(
                &mut vals,
                a.as_ref(),
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| format!("{e:?}"))?;
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "LLT of L+D: symbolic {:.1} ms, numeric {:.1} ms, {} factor values",
            t_sym * 1e3,
            best * 1e3,
            sym.len_val()
        );
    }

    let inc_opts = SolverOptions::default();
    let (inc, t_new) = run(&lap, &areas, &interior, &seq, &d, inc_opts.clone(), true)?;
    {
        let s = ConstrainedSolver::new(&lap, &areas, &interior, inc_opts).map_err(|e| e.to_string())?;
        if let Some((dim, len, ns, flops)) = s.kkt_factor_info() {
            let mut fac: Vec<f64> = inc
                .stats
                .iter()
                .filter(|s| s.refactored.is_some())
                .map(|s| s.t_factor)
                .collect();
            println!(
                "KKT: dim {dim}, {len} factor values, {ns} supernodes, {:.2e} flops; construction (AMD + symbolic) {:.1} ms, numeric LDLT median {:.1} ms",
                flops,
                t_new * 1e3,
                median(&mut fac) * 1e3
            );
        }
    }
    let report = |name: &str, r: &RunResult| {
        let steps: usize = r.stats.iter().map(|s| s.refinement_steps).sum();
        let maxb = r.stats.iter().map(|s| s.bordered).max().unwrap_or(0);
        let tf: f64 = r.stats.iter().map(|s| s.t_factor).sum();
        let tu: f64 = r.stats.iter().map(|s| s.t_update).sum();
        let ts: f64 = r.stats.iter().map(|s| s.t_solve).sum();
        let susp: usize = r.stats.iter().map(|s| s.suspicious_pivots).max().unwrap_or(0);
        println!(
            "{name:<22} total {:8.3} s  refactors {:3}  median/solve {:8.2} ms  max rel residual {:.1e}  refinement steps {steps}  max border {maxb}  [factor {tf:.3} s, update {tu:.3} s, solve {ts:.3} s]  suspicious pivots {susp}",
            r.total,
            r.refactors,
            r.median * 1e3,
            r.max_rel_residual
        );
    };
    report("incremental (default)", &inc);
    if std::env::var_os("SOLVER_BENCH_VERBOSE").is_some() {
        for (i, s) in inc.stats.iter().enumerate() {
            println!(
                "  step {i:3} +{:5} refactor {:?} border {:4} refine {} t_factor {:.2} ms t_update {:.2} ms ({:.2e} flops) t_solve {:.2} ms",
                sizes[i],
                s.refactored,
                s.bordered,
                s.refinement_steps,
                s.t_factor * 1e3,
                s.t_update * 1e3,
                s.update_flops,
                s.t_solve * 1e3
            );
        }
    }
    let (eager, _) = run(
        &lap,
        &areas,
        &interior,
        &seq,
        &d,
        SolverOptions {
            max_bordered: 0,
            ..Default::default()
        },
        true,
    )?;
    report("refactor every step", &eager);
    let diff = inc
        .phis
        .iter()
        .zip(&eager.phis)
        .map(|(a, b)| a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())))
        .fold(0.0f64, f64::max);
    println!("max |phi_incremental - phi_refactor| = {diff:.2e}");
    if with_naive {
        let (naive, _) = run(
            &lap,
            &areas,
            &interior,
            &seq,
            &d,
            SolverOptions {
                kind: SolverKind::Naive,
                ..Default::default()
            },
            true,
        )?;
        report("naive (fresh LU)", &naive);
        let diff = inc
            .phis
            .iter()
            .zip(&naive.phis)
            .map(|(a, b)| a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())))
            .fold(0.0f64, f64::max);
        let phimax = naive.phis.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        println!("max |phi_incremental - phi_naive| = {diff:.2e} (max |phi| {phimax:.2e})");
    }
    Ok(())
}

/// `--columns`: energy-form columns of 256 spread interior vertices, batched
/// against single sparse forward substitutions (same factorization), median
/// of 5 alternating repetitions.
fn columns_bench(lap: &SparseColMat<usize, f64>, areas: &[f64], interior: &[bool]) -> Result<(), String> {
    use incflat_solver::EnergyForm;
    let n = areas.len();
    let mut constrained = interior.to_vec();
    if let Some(last) = (0..n).rev().find(|&i| constrained[i]) {
        if interior.iter().all(|&b| b) {
            constrained[last] = false;
        }
    }
    let t = Instant::now();
    let mut form = EnergyForm::new(lap, areas, &constrained).map_err(|e| e.to_string())?;
    println!(
        "energy form (KKT construction + factorization): {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    let vs: Vec<usize> = (0..n)
        .filter(|&i| constrained[i])
        .step_by((n / 256).max(1))
        .take(256)
        .collect();
    let (mut tb, mut ts) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        let t = Instant::now();
        let batch = form.columns(&vs);
        tb.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let single: Vec<_> = vs.iter().map(|&v| form.column(v)).collect();
        ts.push(t.elapsed().as_secs_f64());
        let same = batch
            .iter()
            .zip(&single)
            .all(|(a, b)| form.norm2(a).to_bits() == form.norm2(b).to_bits());
        if !same {
            return Err("batched columns differ from single ones".into());
        }
    }
    println!(
        "{} columns: batched median {:.1} ms, single median {:.1} ms (ratio {:.2})",
        vs.len(),
        median(&mut tb) * 1e3,
        median(&mut ts) * 1e3,
        median(&mut ts) / median(&mut tb)
    );
    Ok(())
}
