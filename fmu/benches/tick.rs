//! Cost of one 1 ms controller tick (humerus angles by FK, girdle prediction, causal filter, one
//! warm-started CTPPG-IK solve) along the synthetic ADL trajectory, with the model the FMU ships
//! (`engine::default_resources`), in-process (no FMI overhead), and of its parts, in one run:
//!
//! - the whole tick (the FMU's path: certified Chebyshev surrogate inside its box);
//! - the prediction alone on the tick's own humerus angles: exact kernel sum over every support
//!   vector, the certified surrogate, and the two alternatives issue 14 lists: a reduced set of
//!   support vectors (every k-th, refitted to the exact model's predictions) and a faster kernel
//!   (the Gaussian as a degree-4 Taylor polynomial, valid because p·‖x − xᵢ‖² ≤ 2e-3 on this
//!   model's domain), each with its largest error against the exact prediction;
//! - the CTPPG-IK solve alone, on the tick's own targets and warm starts.
//!
//! Per-call percentiles (median, p99, p99.9, max) over [`TICKS`] = 100 000 ticks after
//! [`WARM_UP`] = 200 untimed ones: the 10 s ADL trajectory played forwards, then backwards, and
//! so on ([`row_of`]: continuous targets; the same drive as the C-ABI bench
//! `scripts/fmu_cycle.py`, so the two are comparable). They use the wall clock (`Instant`,
//! ~20 ns per read; the thread CPU clock costs a system call per read), so they include
//! preemption by other processes: the p99.9 and the max are the machine's as much as the
//! code's. The criterion figures that follow use the thread CPU clock (`core/benches/support`).
//! Run: `cargo bench -p freexo-fmu --bench tick -- --warm-up-time 1 --measurement-time 3`.
//!
//! Instruction counts (independent of the machine's load): with `FREEXO_TICK_PROFILE=n` set,
//! the bench only builds the controller, runs 200 warm-up ticks and then `n` ticks, prints the
//! iteration total and exits. Two runs under `valgrind --tool=callgrind` with different `n` give
//! the instructions of one tick as the difference of the totals over the difference of `n`
//! (`scripts/tick_instructions.sh` does it).

use std::hint::black_box;
use std::time::Instant;

use criterion::Criterion;
use freexo_core::MlsSvr;
use freexo_core::mlssvr::MlsSvrModel;
use freexo_fmu::engine::{self, Controller, TickInput};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

#[path = "../../core/benches/support/mod.rs"]
mod support;
use support::ThreadCpu;

/// Timed ticks of the percentile run.
const TICKS: usize = 100_000;
/// Untimed ticks before them (the first tick starts from the home pose).
const WARM_UP: usize = 200;

/// Row of tick `k` when `n` rows are played forwards, then backwards, and so on (0, 1, …, n − 1,
/// n − 2, …, 1, 0, 1, …): `row_of` in `tests/c_importer/fmu_cycle.c`.
fn row_of(k: usize, n: usize) -> usize {
    let period = 2 * (n - 1);
    let j = k % period;
    if j < n { j } else { period - j }
}

fn controller() -> Controller {
    engine::default_controller().expect("default resources load")
}

fn targets(duration_s: f64) -> Vec<TickInput> {
    engine::adl_trajectory_rows(duration_s)
        .iter()
        .map(|r| TickInput {
            target: Isometry3::from_parts(
                Translation3::new(r[0], r[1], r[2]),
                UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[4], r[5], r[6])),
            ),
            warm_start_rad: None,
            humerus_rad: None,
        })
        .collect()
}

/// Median, p99, p99.9 and max (µs) of per-call wall times (ns): the value at rank
/// round((n − 1)·q) of the sorted times (as `report_times` in `tests/c_importer/fmu_cycle.c`).
#[derive(Debug, Clone, Copy)]
struct Summary {
    median: f64,
    p99: f64,
    p999: f64,
    max: f64,
}

fn summary(mut ns: Vec<f64>) -> Summary {
    ns.sort_by(f64::total_cmp);
    let q = |p: f64| ns[((ns.len() - 1) as f64 * p).round() as usize] / 1000.0;
    Summary {
        median: q(0.5),
        p99: q(0.99),
        p999: q(0.999),
        max: q(1.0),
    }
}

fn time_each<T>(items: &[T], mut f: impl FnMut(&T)) -> Summary {
    let ns = items
        .iter()
        .map(|it| {
            let t0 = Instant::now();
            f(it);
            t0.elapsed().as_nanos() as f64
        })
        .collect();
    summary(ns)
}

/// One recorded tick: its input, warm start, humerus angles and girdle target.
struct Recorded {
    input: TickInput,
    q_start: freexo_core::Joints,
    humerus_rad: [f64; 2],
    girdle_target_rad: [f64; 2],
}

/// Folded weights `w_it = Σ_s α_is + (m/λ)·α_it` (the toolbox's prediction), row i.
fn folded_weights(m: &MlsSvrModel) -> Vec<[f64; 2]> {
    let (a, lambda) = (m.alpha(), m.params().lambda);
    (0..a.nrows())
        .map(|i| {
            let s = a[(i, 0)] + a[(i, 1)];
            [s + 2.0 / lambda * a[(i, 0)], s + 2.0 / lambda * a[(i, 1)]]
        })
        .collect()
}

/// The "faster kernel" alternative: exp(−z) as its degree-4 Taylor polynomial (no exponential;
/// the loop vectorises), support vectors structure-of-arrays.
struct TaylorKernel {
    p: f64,
    x0: Vec<f64>,
    x1: Vec<f64>,
    w0: Vec<f64>,
    w1: Vec<f64>,
    b: [f64; 2],
}

impl TaylorKernel {
    fn new(m: &MlsSvrModel) -> Self {
        assert!(m.normalisation().is_none(), "bench assumes raw inputs");
        let sv = m.support_vectors();
        let w = folded_weights(m);
        Self {
            p: m.params().p,
            x0: sv.column(0).iter().copied().collect(),
            x1: sv.column(1).iter().copied().collect(),
            w0: w.iter().map(|v| v[0]).collect(),
            w1: w.iter().map(|v| v[1]).collect(),
            b: [m.bias()[0], m.bias()[1]],
        }
    }

    #[inline(never)]
    fn predict(&self, x: [f64; 2]) -> [f64; 2] {
        const L: usize = 8;
        let mut a0 = [0.0; L];
        let mut a1 = [0.0; L];
        let n = self.x0.len() / L * L;
        let kern = |i: usize| {
            let (d0, d1) = (x[0] - self.x0[i], x[1] - self.x1[i]);
            let z = self.p * (d0 * d0 + d1 * d1);
            1.0 - z * (1.0 - z * (0.5 - z * (1.0 / 6.0 - z * (1.0 / 24.0))))
        };
        for c in (0..n).step_by(L) {
            for l in 0..L {
                let k = kern(c + l);
                a0[l] += k * self.w0[c + l];
                a1[l] += k * self.w1[c + l];
            }
        }
        let mut out = [
            a0.iter().sum::<f64>() + self.b[0],
            a1.iter().sum::<f64>() + self.b[1],
        ];
        for i in n..self.x0.len() {
            let k = kern(i);
            out[0] += k * self.w0[i];
            out[1] += k * self.w1[i];
        }
        out
    }
}

/// The "fewer support vectors" alternative: every `stride`-th support vector, refitted with the
/// same (γ, λ, p) to the exact model's predictions at those support vectors.
fn reduced(m: &MlsSvrModel, stride: usize) -> MlsSvrModel {
    let sv = m.support_vectors();
    let x: Vec<[f64; 2]> = (0..sv.nrows())
        .step_by(stride)
        .map(|i| [sv[(i, 0)], sv[(i, 1)]])
        .collect();
    let y: Vec<[f64; 2]> = x
        .iter()
        .map(|xi| {
            let mut o = [0.0; 2];
            m.predict_into(xi, &mut o).unwrap();
            o
        })
        .collect();
    let h = m.params();
    MlsSvr::params()
        .gamma(h.gamma)
        .lambda(h.lambda)
        .p(h.p)
        .fit(&x, &y)
        .expect("reduced fit")
}

/// Points of a `g × g` grid over the box [lo, hi], offset from the certificate's grid.
fn dense_grid(lo: [f64; 2], hi: [f64; 2], g: usize) -> Vec<[f64; 2]> {
    let mut v = Vec::with_capacity(g * g);
    for i in 0..g {
        for j in 0..g {
            let (u, w) = ((i as f64 + 0.37) / g as f64, (j as f64 + 0.61) / g as f64);
            v.push([lo[0] + u * (hi[0] - lo[0]), lo[1] + w * (hi[1] - lo[1])]);
        }
    }
    v
}

fn max_err(points: &[[f64; 2]], exact: &MlsSvrModel, f: impl Fn([f64; 2]) -> [f64; 2]) -> f64 {
    points
        .iter()
        .map(|x| {
            let mut e = [0.0; 2];
            exact.predict_into(x, &mut e).unwrap();
            let y = f(*x);
            (y[0] - e[0]).abs().max((y[1] - e[1]).abs())
        })
        .fold(0.0, f64::max)
}

fn percentiles() {
    let rows = targets(10.0);
    let inputs: Vec<TickInput> = (0..WARM_UP + TICKS)
        .map(|k| rows[row_of(k, rows.len())])
        .collect();
    let t_load = Instant::now();
    let mut c = controller();
    let load_ms = t_load.elapsed().as_secs_f64() * 1e3;
    let n_sv = c.predictor().n_support_vectors();
    let cert = *c
        .predictor()
        .girdle_surrogate()
        .expect("the shipped model has a certified surrogate")
        .certificate();
    println!(
        "load (JSON + surrogate build and certificate): {load_ms:.1} ms wall; certificate: box \
         phi_po [{:.4}, {:.4}] rad x phi_az [{:.4}, {:.4}] rad, {} x {} cells of 8 x 8 Chebyshev \
         nodes, grid {} x {}, max error [{:.2e}, {:.2e}] rad <= {:.0e}, {} exact evaluations",
        cert.lo[0],
        cert.hi[0],
        cert.lo[1],
        cert.hi[1],
        cert.cells,
        cert.cells,
        cert.grid_points,
        cert.grid_points,
        cert.max_error[0],
        cert.max_error[1],
        cert.tolerance,
        cert.exact_evaluations
    );
    // Warm up the caches and the solution (the first tick starts from the home pose).
    for t in inputs.iter().take(WARM_UP) {
        c.tick(t).unwrap();
    }
    let mut ns: Vec<f64> = Vec::with_capacity(TICKS);
    let mut iters: Vec<u32> = Vec::with_capacity(TICKS);
    let mut rec = Vec::with_capacity(TICKS);
    for t in &inputs[WARM_UP..] {
        let q_start = c.theta_rad();
        let t0 = Instant::now();
        let o = black_box(c.tick(black_box(t))).unwrap();
        ns.push(t0.elapsed().as_nanos() as f64);
        iters.push(o.solution.iterations);
        rec.push(Recorded {
            input: *t,
            q_start,
            humerus_rad: o.humerus_rad,
            girdle_target_rad: o.girdle_target_rad,
        });
    }
    iters.sort_unstable();
    let tick = summary(ns);
    let inside = rec
        .iter()
        .filter(|r| {
            c.predictor()
                .girdle_surrogate()
                .unwrap()
                .contains(r.humerus_rad)
        })
        .count();
    println!(
        "tick (FK + girdle prediction + causal filter + CTPPG-IK, warm, ADL forwards and \
         backwards; FMU path): median {:.2} us, p99 {:.2} us, p99.9 {:.2} us, max {:.2} us over \
         {} ticks after {WARM_UP}; iterations median {}, p99 {}, p99.9 {}, max {}; {inside} of \
         {} humerus inputs inside the certified box; real-time factor at the median {:.0}x",
        tick.median,
        tick.p99,
        tick.p999,
        tick.max,
        rec.len(),
        iters[iters.len() / 2],
        iters[(iters.len() - 1) * 99 / 100],
        iters[(iters.len() - 1) * 999 / 1000],
        iters[iters.len() - 1],
        rec.len(),
        1000.0 / tick.median
    );

    let model = c.predictor().clone();
    let h: Vec<[f64; 2]> = rec.iter().map(|r| r.humerus_rad).collect();
    let grid = dense_grid(cert.lo, cert.hi, 101);
    let print = |name: &str, t: Summary, err: Option<(f64, f64)>| {
        let e = err.map_or(String::new(), |(a, g)| {
            format!(
                "; max |error| vs exact {a:.2e} rad on the ADL inputs, {g:.2e} on a 101x101 grid"
            )
        });
        println!(
            "  {name}: median {:.3} us, p99 {:.3} us, p99.9 {:.3} us, max {:.2} us{e}",
            t.median, t.p99, t.p999, t.max
        );
    };
    println!("prediction alone on the tick's {} humerus inputs:", h.len());
    print(
        &format!("exact MLS-SVR, {n_sv} SVs (predict_into)"),
        time_each(&h, |x| {
            let mut o = [0.0; 2];
            model.predict_into(black_box(x), &mut o).unwrap();
            black_box(o);
        }),
        None,
    );
    let certified = |x: [f64; 2]| model.predict_girdle_certified(x).unwrap();
    print(
        "certified Chebyshev surrogate (predict_girdle_certified)",
        time_each(&h, |x| {
            black_box(certified(black_box(*x)));
        }),
        Some((
            max_err(&h, &model, certified),
            max_err(&grid, &model, certified),
        )),
    );
    let tk = TaylorKernel::new(&model);
    let taylor = |x: [f64; 2]| tk.predict(x);
    print(
        &format!("faster kernel: degree-4 Taylor Gaussian, {n_sv} SVs"),
        time_each(&h, |x| {
            black_box(taylor(black_box(*x)));
        }),
        Some((max_err(&h, &model, taylor), max_err(&grid, &model, taylor))),
    );
    for stride in [4usize, 9, 18] {
        let r = reduced(&model, stride);
        let f = |x: [f64; 2]| {
            let mut o = [0.0; 2];
            r.predict_into(&x, &mut o).unwrap();
            o
        };
        print(
            &format!(
                "reduced set: every {stride}th SV refitted, {} SVs",
                r.n_support_vectors()
            ),
            time_each(&h, |x| {
                black_box(f(black_box(*x)));
            }),
            Some((max_err(&h, &model, f), max_err(&grid, &model, f))),
        );
    }

    let solver = *c.solver();
    let kin = c.model().clone();
    let mut data = freexo_core::Data::new(&kin);
    let ik = time_each(&rec, |r| {
        black_box(
            solver
                .solve(
                    &kin,
                    &mut data,
                    &r.input.target,
                    r.girdle_target_rad,
                    &r.q_start,
                )
                .unwrap(),
        );
    });
    print(
        "CTPPG-IK solve alone (same targets, girdle targets, warm starts)",
        ik,
        None,
    );
}

fn bench(cr: &mut Criterion<ThreadCpu>) {
    let inputs = targets(10.0);
    let mut c = controller();
    for t in inputs.iter().take(200) {
        c.tick(t).unwrap();
    }
    let h: Vec<[f64; 2]> = inputs[200..]
        .iter()
        .map(|t| c.tick(t).unwrap().humerus_rad)
        .collect();
    c.reset();
    for t in inputs.iter().take(200) {
        c.tick(t).unwrap();
    }
    let mut i = 200;
    cr.bench_function("controller_tick_adl_warm", |b| {
        b.iter(|| {
            let o = c.tick(black_box(&inputs[i]));
            i += 1;
            if i == inputs.len() {
                i = 200;
            }
            black_box(o)
        })
    });
    let model = c.predictor().clone();
    let mut j = 0;
    cr.bench_function("predict_exact_adl", |b| {
        b.iter(|| {
            let mut o = [0.0; 2];
            model.predict_into(black_box(&h[j]), &mut o).unwrap();
            j = (j + 1) % h.len();
            black_box(o)
        })
    });
    cr.bench_function("predict_certified_adl", |b| {
        b.iter(|| {
            let o = model.predict_girdle_certified(black_box(h[j])).unwrap();
            j = (j + 1) % h.len();
            black_box(o)
        })
    });
}

/// The `FREEXO_TICK_PROFILE=n` mode (see the module docs): 200 warm-up ticks, then `n` ticks
/// along the ADL trajectory (wrapping around), nothing else.
fn profile_ticks(n: usize) {
    let inputs = targets(10.0);
    let mut c = controller();
    for t in inputs.iter().take(200) {
        c.tick(t).unwrap();
    }
    let mut iterations = 0u64;
    for k in 0..n {
        let t = &inputs[200 + k % (inputs.len() - 200)];
        iterations += u64::from(black_box(c.tick(black_box(t))).unwrap().solution.iterations);
    }
    println!("profile: {n} ticks after 200 warm-up ticks, {iterations} IK iterations in all");
}

fn main() {
    if let Ok(n) = std::env::var("FREEXO_TICK_PROFILE") {
        profile_ticks(n.parse().expect("FREEXO_TICK_PROFILE is a tick count"));
        return;
    }
    percentiles();
    let mut cr = Criterion::default()
        .with_measurement(ThreadCpu)
        .configure_from_args();
    bench(&mut cr);
    cr.final_summary();
}
