//! Benchmarks of `plan`: the closed form, shooting with non-zero boundary rates (both
//! integrators) and collocation. Run with `cargo bench -p se3-geodesic`; the allocation
//! columns come from `divan::AllocProfiler`.

use std::hint::black_box;

use nalgebra::{Rotation3, Vector3};
use se3_geodesic::{BoundaryState, Options, ShootingIntegrator, Solver, plan};

#[global_allocator]
static ALLOC: divan::AllocProfiler = divan::AllocProfiler::system();

fn main() {
    divan::main();
}

fn yx(theta: f64, phi: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), theta)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), phi)
}

/// Start of the paper's Sec. 6.3 strokes: at rest at `R_Y(π/2) R_X(0)`.
fn start() -> BoundaryState {
    BoundaryState::at_rest(Vector3::zeros(), yx(std::f64::consts::FRAC_PI_2, 0.0))
}

/// A Table 3-5 style end state (representative `(θ, φ) = (1.0, 0.1)`, `[0, 0.08]` s).
fn end_at_rest() -> BoundaryState {
    BoundaryState {
        position: Vector3::new(-0.15, 0.7, 0.25),
        velocity: Vector3::new(1.4, 0.0, -0.1),
        orientation: yx(1.0, 0.1),
        angular_velocity: Vector3::zeros(),
    }
}

/// The same with non-zero boundary rates (a replanning request mid-stroke).
fn moving() -> (BoundaryState, BoundaryState) {
    let mut a = start();
    a.angular_velocity = Vector3::new(2.0, -3.0, 1.5);
    let mut b = end_at_rest();
    b.angular_velocity = Vector3::new(-1.0, 0.5, 4.0);
    (a, b)
}

#[divan::bench]
fn closed_form(bencher: divan::Bencher) {
    let (a, b) = (start(), end_at_rest());
    let opts = Options::default();
    bencher.bench(|| plan(black_box(&a), black_box(&b), 0.0, 0.08, &opts).unwrap());
}

#[divan::bench(args = [ShootingIntegrator::LieGroup, ShootingIntegrator::Quaternion])]
fn shooting_nonzero_rates(bencher: divan::Bencher, integrator: ShootingIntegrator) {
    let (a, b) = moving();
    let opts = Options {
        solver: Solver::Shooting,
        integrator,
        ..Options::default()
    };
    bencher.bench(|| plan(black_box(&a), black_box(&b), 0.0, 0.08, &opts).unwrap());
}

#[divan::bench]
fn collocation_nonzero_rates(bencher: divan::Bencher) {
    let (a, b) = moving();
    let opts = Options {
        solver: Solver::Collocation,
        ..Options::default()
    };
    bencher.bench(|| plan(black_box(&a), black_box(&b), 0.0, 0.08, &opts).unwrap());
}

#[divan::bench]
fn eval(bencher: divan::Bencher) {
    let (a, b) = moving();
    let opts = Options {
        solver: Solver::Shooting,
        ..Options::default()
    };
    let traj = plan(&a, &b, 0.0, 0.08, &opts).unwrap();
    let mut t = 0.0;
    bencher.bench_local(|| {
        t = (t + 0.0123) % 0.08;
        traj.eval(black_box(t)).unwrap()
    });
}

/// A replan of the moving case at t = 0.03 s from the state the first solution commands
/// there, to an end state refined by 0.2 mrad (what consecutive impact estimates change
/// the paddle's orientation by), warm-started from the first solution's unknowns
/// (`Trajectory::shooting_guess_at`) and cold.
fn replan_case() -> (BoundaryState, BoundaryState, se3_geodesic::ShootingGuess) {
    let (a, mut b) = moving();
    let opts = Options {
        solver: Solver::Shooting,
        ..Options::default()
    };
    let first = plan(&a, &b, 0.0, 0.08, &opts).unwrap();
    let s = first.eval(0.03).unwrap();
    let start = BoundaryState {
        position: s.position,
        velocity: s.velocity,
        orientation: s.orientation,
        angular_velocity: s.angular_velocity,
    };
    b.orientation =
        Rotation3::from_scaled_axis(Vector3::new(1e-4, -1.5e-4, 0.5e-4)) * b.orientation;
    (start, b, first.shooting_guess_at(0.03).unwrap())
}

#[divan::bench(args = [true, false])]
fn shooting_replan(bencher: divan::Bencher, warm: bool) {
    let (a, b, guess) = replan_case();
    let opts = Options {
        solver: Solver::Shooting,
        warm_start: warm.then_some(guess),
        ..Options::default()
    };
    bencher.bench(|| plan(black_box(&a), black_box(&b), 0.03, 0.08, &opts).unwrap());
}
