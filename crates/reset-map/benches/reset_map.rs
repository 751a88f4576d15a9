//! Timing and allocation counts of the reset map and its inverse.
//!
//! Run with `cargo bench -p reset-map`. The inputs are the seed paper's Sec. 6.1 case;
//! divan prints `alloc` rows only for non-zero counts, so the reset-map benchmarks show none,
//! while `control_one_allocation` shows one allocation per iteration.

use divan::{AllocProfiler, Bencher, black_box};
use nalgebra::Vector3;
use reset_map::{
    BallTwist, InverseRequest, PaddleParameters, PaddleState, forward, inverse,
    post_impact_spin_x_gradient,
};

#[global_allocator]
static ALLOC: AllocProfiler = AllocProfiler::system();

fn main() {
    divan::main();
}

fn request() -> InverseRequest {
    // Seed paper, Sec. 6.1.
    InverseRequest {
        velocity_before: Vector3::new(-2.4156, 0.1570, -2.9788),
        spin_before: Vector3::new(0.0, 150.0, 0.0),
        velocity_after: Vector3::new(4.0516, 0.0214, 2.0984),
        spin_after_y: -100.0,
        spin_after_z: 0.0,
    }
}

#[divan::bench]
fn inverse_sec_6_1(bencher: Bencher) {
    let params = PaddleParameters::serra2016();
    let req = request();
    bencher.bench(|| inverse(black_box(&params), black_box(&req)));
}

#[divan::bench]
fn forward_sec_6_1(bencher: Bencher) {
    let params = PaddleParameters::serra2016();
    let req = request();
    let sol = inverse(&params, &req).expect("Sec. 6.1 is reachable");
    let before = BallTwist {
        velocity: req.velocity_before,
        spin: req.spin_before,
    };
    let paddle = PaddleState {
        orientation: sol.orientation,
        velocity: sol.velocity,
    };
    bencher.bench(|| forward(black_box(&params), black_box(&before), black_box(&paddle)));
}

#[divan::bench]
fn post_impact_spin_x_with_gradient(bencher: Bencher) {
    let req = request();
    bencher.bench(|| {
        post_impact_spin_x_gradient(
            black_box(&req.velocity_before),
            black_box(&req.spin_before),
            black_box(&req.velocity_after),
            black_box(req.spin_after_y),
            black_box(req.spin_after_z),
        )
    });
}

/// Control: one heap allocation per iteration, so that the profiler's `alloc` rows are seen
/// to appear when there is something to count (divan omits all-zero rows, which is how the
/// benchmarks above show that they allocate nothing).
#[divan::bench]
fn control_one_allocation() -> Vec<u8> {
    Vec::with_capacity(black_box(8))
}
