//! Shared fixtures of the arm-kinematics tests: the three hand-written URDFs, their chain
//! specifications, a seeded stream, and central differences.
#![allow(dead_code)]

use arm_kinematics::{Chain, ChainSpec, JacobianPoint, JointVec};
use nalgebra::{Matrix3, Rotation3, Vector3};

pub const PLANAR3: &str = include_str!("../urdf/planar3.urdf");
pub const GANTRY: &str = include_str!("../urdf/gantry_wrist.urdf");
pub const PANDA: &str = include_str!("../urdf/panda_dh.urdf");

/// Link lengths of the planar arm (planar3.urdf) and its paddle offset.
pub const L: [f64; 3] = [0.4, 0.3, 0.2];
pub const PLANAR_PADDLE: f64 = 0.05;
/// Gantry: rail_z origin height, wrist offset along x, paddle offset along the flange x.
pub const GANTRY_Z0: f64 = 0.3;
pub const GANTRY_X: f64 = 0.1;
pub const GANTRY_PADDLE: f64 = 0.15;

pub fn planar() -> Chain {
    let mut s = ChainSpec::new("base", "tip");
    s.paddle_centre = Vector3::new(PLANAR_PADDLE, 0.0, 0.0);
    s.paddle_normal = Vector3::x();
    Chain::from_urdf(PLANAR3, &s).expect("planar3 loads")
}

/// The gantry stands at x = −0.3 m with its frame rotated 0.2 rad about z.
pub fn gantry_base() -> (Matrix3<f64>, Vector3<f64>) {
    (
        *Rotation3::from_axis_angle(&Vector3::z_axis(), 0.2).matrix(),
        Vector3::new(-0.3, 0.1, 0.0),
    )
}

pub fn gantry() -> Chain {
    let mut s = ChainSpec::new("frame", "flange");
    let (r, p) = gantry_base();
    s.base_orientation = r;
    s.base_position = p;
    s.paddle_centre = Vector3::new(GANTRY_PADDLE, 0.0, 0.0);
    s.paddle_normal = Vector3::z();
    Chain::from_urdf(GANTRY, &s).expect("gantry loads")
}

/// The Panda stands at the world origin rotated by rpy (0.1, -0.2, 0.3); the paddle sits
/// 0.15 m out along the flange z with its normal along the flange x.
pub fn panda_base() -> (Matrix3<f64>, Vector3<f64>) {
    (
        arm_kinematics::rpy_matrix(&Vector3::new(0.1, -0.2, 0.3)),
        Vector3::new(0.2, -0.1, 0.05),
    )
}

pub const PANDA_PADDLE: [f64; 3] = [0.0, 0.0, 0.15];

pub fn panda() -> Chain {
    let mut s = ChainSpec::new("panda_link0", "panda_link8");
    let (r, p) = panda_base();
    s.base_orientation = r;
    s.base_position = p;
    s.paddle_centre = Vector3::from(PANDA_PADDLE);
    s.paddle_normal = Vector3::x();
    Chain::from_urdf(PANDA, &s).expect("panda loads")
}

/// Published acceleration limits of the Panda (rad/s², Franka Control Interface
/// documentation, "Robot and interface specifications").
pub const PANDA_ACC: [f64; 7] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];

/// The workspace's one seeded stream (SplitMix64, Steele, Lea and Flood 2014).
pub struct Rng(pub seeded_rng::SplitMix64);

impl Rng {
    /// A stream whose state is `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seeded_rng::SplitMix64::new(seed))
    }
    pub fn next_f64(&mut self) -> f64 {
        self.0.uniform()
    }
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next_f64()
    }
    /// A configuration inside the limits, `margin` of each range away from its ends.
    pub fn config(&mut self, chain: &Chain, margin: f64) -> JointVec {
        let mut q = JointVec::zeros(chain.dof());
        for (i, j) in chain.joints().iter().enumerate() {
            let (lo, hi) = if j.lower().is_finite() {
                (j.lower(), j.upper())
            } else {
                (-3.0, 3.0)
            };
            let m = margin * (hi - lo);
            q[i] = self.uniform(lo + m, hi - m);
        }
        q
    }
    pub fn velocity(&mut self, chain: &Chain, fraction: f64) -> JointVec {
        let mut v = JointVec::zeros(chain.dof());
        for (i, j) in chain.joints().iter().enumerate() {
            v[i] = fraction * j.velocity_limit() * self.uniform(-1.0, 1.0);
        }
        v
    }
}

/// The rotation vector of a rotation by a small angle θ: vee((R − Rᵀ)/2) = sin θ k, within
/// θ³/6 of θ k (the acos of the trace would lose ε/θ).
pub fn small_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
}

/// Central-difference Jacobian (step h): linear rows of the point, angular rows from the
/// rotation difference log(R(q+h) R(q−h)ᵀ)/(2h).
pub fn fd_jacobian(chain: &Chain, q: &[f64], point: JacobianPoint, h: f64) -> Vec<[f64; 6]> {
    let mut cols = Vec::new();
    for i in 0..q.len() {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[i] += h;
        qm[i] -= h;
        let (a, b) = (chain.fk(&qp).unwrap(), chain.fk(&qm).unwrap());
        let (pa, pb) = match point {
            JacobianPoint::Tip => (a.tip.p, b.tip.p),
            JacobianPoint::Paddle => (a.paddle_position, b.paddle_position),
        };
        let lin = (pa - pb) / (2.0 * h);
        let ang = small_rotation(&(a.tip.r * b.tip.r.transpose())) / (2.0 * h);
        cols.push([lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
    }
    cols
}
