//! Flight benchmarks: the full model over the Sec. 6.1 flight at the planning tolerances,
//! `fly` to touchdown, the hybrid path of a serve through its table bounces, Liu's closed
//! form, and `rk45` on a generic system. The allocation
//! profiler shows that none of them touches the heap.
//!
//! `cargo bench -p ball-dynamics --bench flight`

use std::hint::black_box;

use ball_dynamics::hybrid::HybridPath;
use ball_dynamics::liu::LiuModel;
use ball_dynamics::{BallState, FlightOptions, Parameters, Stops, fly, propagate};
use divan::Bencher;
use nalgebra::{Vector2, Vector3};

#[global_allocator]
static ALLOC: divan::AllocProfiler = divan::AllocProfiler::system();

/// The seed paper's Sec. 6.1 incoming ball (`../shared/reference/paper-6-1.json`).
fn sec_6_1() -> BallState {
    BallState::new(
        Vector3::new(1.2, 0.7, 0.9),
        Vector3::new(-3.0, 0.2, 1.5),
        Vector3::new(0.0, 150.0, 0.0),
    )
}

fn touchdown() -> Stops {
    Stops {
        touchdown_z: Some(Parameters::serra2016().r),
        plane_x: None,
    }
}

fn main() {
    // Work per flight, for docs/PERFORMANCE.md (the step counts do not vary run to run).
    let (p, s, o) = (
        Parameters::serra2016(),
        sec_6_1(),
        FlightOptions::planning(),
    );
    let (_, st) = propagate(&p, &s, 0.5, &o).unwrap();
    eprintln!("propagate 0.5 s at rtol 1e-10: {st:?}");
    let end = fly(&p, &s, 2.0, &touchdown(), &o).unwrap();
    eprintln!("fly to touchdown (t = {:.4} s): {:?}", end.t, end.stats);
    let sol = rk45::integrate(
        &oscillator,
        0.0,
        Vector2::new(1.0, 0.0),
        std::f64::consts::TAU,
        &rk45::Options::with_tolerances(1e-10, 1e-12),
    )
    .unwrap();
    eprintln!("oscillator, one period at rtol 1e-10: {:?}", sol.stats);
    let path = HybridPath::new(&p, 0.0, &serve(), 1.5, &o).unwrap();
    eprintln!(
        "hybrid path of the serve over 1.5 s: {} bounces, {} segments, {:?}",
        path.bounces().len(),
        path.segment_count(),
        path.stats()
    );
    divan::main();
}

/// One 0.5 s flight of the full model (eqs. 1-3) at `FlightOptions::planning()`.
#[divan::bench]
fn propagate_sec_6_1(b: Bencher) {
    let (p, s, o) = (
        Parameters::serra2016(),
        sec_6_1(),
        FlightOptions::planning(),
    );
    b.bench(|| propagate(black_box(&p), black_box(&s), black_box(0.5), &o).unwrap());
}

/// The same ball flown to touchdown on the table plane z = r (event location included).
#[divan::bench]
fn fly_to_touchdown(b: Bencher) {
    let (p, s, o) = (
        Parameters::serra2016(),
        sec_6_1(),
        FlightOptions::planning(),
    );
    let stops = touchdown();
    b.bench(|| fly(black_box(&p), black_box(&s), black_box(2.0), &stops, &o).unwrap());
}

/// Liu's closed form (6) over the same 0.5 s, for scale.
#[divan::bench]
fn liu_closed_form(b: Bencher) {
    let m = LiuModel::from_parameters(&Parameters::serra2016()).unwrap();
    let s = sec_6_1();
    b.bench(|| {
        m.flight(
            black_box(&s.position),
            black_box(&s.velocity),
            black_box(0.5),
        )
        .unwrap()
    });
}

/// One evaluation of eq. (1b), the integrator's unit of work (six per step).
#[divan::bench]
fn acceleration_eval(b: Bencher) {
    let (p, s) = (Parameters::serra2016(), sec_6_1());
    b.bench(|| ball_dynamics::acceleration(black_box(&p), black_box(&s.velocity), &s.spin));
}

fn oscillator(_t: f64, y: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(y[1], -y[0])
}

/// `rk45` on a generic system: the harmonic oscillator over one period at rtol 1e-10.
#[divan::bench]
fn rk45_oscillator_one_period(b: Bencher) {
    let f = oscillator;
    let opts = rk45::Options::with_tolerances(1e-10, 1e-12);
    let t_end = std::f64::consts::TAU;
    b.bench(|| rk45::integrate(&f, 0.0, black_box(Vector2::new(1.0, 0.0)), t_end, &opts).unwrap());
}

/// A serve (the `serve` ball of tests/it/hybrid.rs): bounces on the opponent's half, then on
/// ours, then drops past our end.
fn serve() -> BallState {
    BallState::new(
        Vector3::new(2.5, 0.7, 0.3),
        Vector3::new(-5.0, 0.2, -1.0),
        Vector3::new(0.0, -30.0, 10.0),
    )
}

/// The hybrid prediction (flight, two table bounces, the off-table touchdown) of a serve
/// over 1.5 s at `FlightOptions::planning()`.
#[divan::bench]
fn hybrid_path_serve_1_5_s(b: Bencher) {
    let (p, s, o) = (Parameters::serra2016(), serve(), FlightOptions::planning());
    b.bench(|| HybridPath::new(black_box(&p), 0.0, black_box(&s), black_box(1.5), &o).unwrap());
}

/// The same prediction rebuilt into an existing path (no initialisation or move of its
/// fixed-capacity storage): the replanning loop's call.
#[divan::bench]
fn hybrid_path_serve_1_5_s_rebuild(b: Bencher) {
    let (p, s, o) = (Parameters::serra2016(), serve(), FlightOptions::planning());
    let mut path = HybridPath::new(&p, 0.0, &s, 1.5, &o).unwrap();
    b.bench_local(|| {
        path.rebuild(black_box(&p), 0.0, black_box(&s), black_box(1.5), &o)
            .unwrap();
        black_box(path.t_end())
    });
}
