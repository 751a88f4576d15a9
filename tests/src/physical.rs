//! Random *physical* scenarios: an incoming ball near the net or over the
//! opponent's half moving towards us at 2-8 m/s with up to 150 rad/s of spin, an impact
//! time of 0.2-0.6 s, a target on the opponent's court reached after 0.4-1.0 s with a
//! wanted spin of up to ±100 rad/s per component, and the paper's paddle start or a
//! random one near the origin. Built from [`UNIFORMS`] numbers in [0, 1), so a property
//! test can draw (and shrink) them; `batting-planner`'s `worst_case` bench draws the same
//! ranges.

use batting_format::Scenario;
use batting_format::scenario::{BallInput, ImpactSpec, PaddleInput, SpinYz, TargetSpec};
use nalgebra::{Rotation3, Unit, Vector3};

/// How many uniform numbers [`physical_scenario`] reads.
pub const UNIFORMS: usize = 32;

/// Ranges of the scenario's quantities (SI units).
pub mod ranges {
    /// Ball centre x at t = 0, m (from just on our side of the net, x = 1.37, over the
    /// opponent's half).
    pub const BALL_X: (f64, f64) = (1.2, 2.6);
    /// Ball centre y, m (the table is 1.525 m wide).
    pub const BALL_Y: (f64, f64) = (0.2, 1.3);
    /// Ball centre z, m (above the table top at z = 0).
    pub const BALL_Z: (f64, f64) = (0.2, 0.9);
    /// Ball speed, m/s (realistic speeds, 2-8 m/s).
    pub const SPEED: (f64, f64) = (2.0, 8.0);
    /// Azimuth of the velocity about −x, rad.
    pub const AZIMUTH: (f64, f64) = (-0.25, 0.25);
    /// Elevation of the velocity, rad.
    pub const ELEVATION: (f64, f64) = (-0.35, 0.5);
    /// Largest spin magnitude, rad/s.
    pub const MAX_SPIN: f64 = 150.0;
    /// Impact time, s.
    pub const IMPACT_TIME: (f64, f64) = (0.2, 0.6);
    /// Target x on the opponent's court (net 1.37 m, end 2.74 m), m.
    pub const TARGET_X: (f64, f64) = (1.6, 2.6);
    /// Target y, m.
    pub const TARGET_Y: (f64, f64) = (0.1, 1.425);
    /// Target z: a ball resting on the table (its radius), m.
    pub const TARGET_Z: f64 = 0.02;
    /// Flight time to the target, s.
    pub const FLIGHT_TIME: (f64, f64) = (0.4, 1.0);
    /// Largest magnitude of each wanted spin component, rad/s.
    pub const MAX_TARGET_SPIN: f64 = 100.0;
    /// Largest offset of a random paddle start from the origin, per component, m.
    pub const PADDLE_OFFSET: f64 = 0.15;
    /// Largest tilt of a random paddle start from the paper's R_Y(π/2), rad.
    pub const PADDLE_TILT: f64 = 0.5;
    /// Largest paddle start velocity per component, m/s.
    pub const PADDLE_SPEED: f64 = 0.5;
    /// Largest paddle start angular velocity per component, rad/s.
    pub const PADDLE_ANGULAR_SPEED: f64 = 1.0;
}

fn lerp((a, b): (f64, f64), u: f64) -> f64 {
    a + (b - a) * u
}

/// A unit vector from two uniforms (uniform on the sphere).
fn direction(u: f64, v: f64) -> Vector3<f64> {
    let z = 2.0 * u - 1.0;
    let phi = core::f64::consts::TAU * v;
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(s * phi.cos(), s * phi.sin(), z)
}

/// The scenario of the uniforms `u` (each in [0, 1)).
pub fn physical_scenario(u: &[f64; UNIFORMS]) -> Scenario {
    use ranges::*;
    let position = [lerp(BALL_X, u[0]), lerp(BALL_Y, u[1]), lerp(BALL_Z, u[2])];
    let (s, az, el) = (
        lerp(SPEED, u[3]),
        lerp(AZIMUTH, u[4]),
        lerp(ELEVATION, u[5]),
    );
    let velocity = [
        -s * el.cos() * az.cos(),
        s * el.cos() * az.sin(),
        s * el.sin(),
    ];
    let spin = direction(u[7], u[8]) * (MAX_SPIN * u[6]);
    let paddle = (u[15] >= 0.5).then(|| {
        let off = |x: f64| 2.0 * x - 1.0;
        let tilt = Rotation3::from_axis_angle(
            &Unit::new_normalize(direction(u[19], u[20])),
            PADDLE_TILT * u[21],
        );
        let r = Rotation3::from_axis_angle(&Vector3::y_axis(), core::f64::consts::FRAC_PI_2) * tilt;
        let m = r.matrix();
        PaddleInput {
            position: [
                PADDLE_OFFSET * off(u[16]),
                PADDLE_OFFSET * off(u[17]),
                PADDLE_OFFSET * off(u[18]),
            ],
            orientation: [
                [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
                [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
                [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
            ],
            velocity: [
                PADDLE_SPEED * off(u[22]),
                PADDLE_SPEED * off(u[23]),
                PADDLE_SPEED * off(u[24]),
            ],
            angular_velocity: [
                PADDLE_ANGULAR_SPEED * off(u[25]),
                PADDLE_ANGULAR_SPEED * off(u[26]),
                PADDLE_ANGULAR_SPEED * off(u[27]),
            ],
        }
    });
    Scenario {
        ball: BallInput {
            position: Some(position),
            velocity: Some(velocity),
            spin: [spin.x, spin.y, spin.z].into(),
            spin_prior: None,
            track: None,
            position_sigma: None,
            velocity_sigma: None,
        },
        impact: ImpactSpec::at_time(lerp(IMPACT_TIME, u[9])),
        target: TargetSpec {
            position: [lerp(TARGET_X, u[10]), lerp(TARGET_Y, u[11]), TARGET_Z],
            flight_time: lerp(FLIGHT_TIME, u[12]),
            spin: SpinYz {
                y: MAX_TARGET_SPIN * (2.0 * u[13] - 1.0),
                z: MAX_TARGET_SPIN * (2.0 * u[14] - 1.0),
            },
        },
        paddle,
        contact: None,
        method: None,
        parameters: None,
        paddle_limits: None,
        robot: None,
    }
}

/// Words that name a quantity or a field of the scenario; every planner error about a
/// physical scenario should contain one (checked by the property tests).
pub const QUANTITY_WORDS: &[&str] = &[
    "impact",
    "target",
    "spin",
    "velocity",
    "position",
    "paddle",
    "flight",
    "net",
    "table",
    "contact",
    "orientation",
    "trajectory",
    "speed",
    "acceleration",
    "time",
    "landing",
    "bounce",
    "ball",
    "rebound",
    "normal",
    "step",
    "residual",
];

/// Whether an error names what is at fault, and an amount where it has one: for a field
/// error, the message starts with the field's path and says what is wrong; for a physical
/// outcome, it names the outcome with the time or value it happened at; for a layer's
/// error, it names the layer and a quantity of that layer ([`QUANTITY_WORDS`]).
pub fn names_the_fault(e: &batting_planner::Error) -> bool {
    use batting_planner::Error;
    let m = e.to_string();
    let has_number = m.chars().any(|c| c.is_ascii_digit());
    let quantity = QUANTITY_WORDS.iter().any(|w| m.contains(w));
    match e {
        Error::InvalidField { field, reason } => {
            !field.is_empty() && m.starts_with(&format!("{field}: ")) && !reason.trim().is_empty()
        }
        Error::NoPlan { field, reason } => {
            !field.is_empty() && m.starts_with(&format!("{field}: ")) && !reason.trim().is_empty()
        }
        Error::Discontinuous { .. } => m.starts_with("replan continuity: ") && has_number,
        Error::Internal { what } => {
            !what.is_empty() && m.contains("this is a bug, please report it")
        }
        Error::EarlyContact { .. } => m.starts_with("early contact") && m.contains("t = "),
        Error::Unreturnable { .. } => m.starts_with("unreturnable ball") && has_number,
        Error::Infeasible { quantity, .. } => {
            m.contains(&quantity.to_string()) && m.contains(quantity.key()) && has_number
        }
        Error::Capacity { what, capacity } => m.contains(what) && m.contains(&capacity.to_string()),
        Error::Ball(_) => m.starts_with("ball flight: ") && quantity,
        Error::Aero(_) => m.starts_with("aerodynamic solution: ") && quantity,
        Error::Reset(_) => m.starts_with("reset map: ") && quantity,
        Error::Trajectory(_) => m.starts_with("paddle trajectory: ") && quantity,
        Error::Integration(_) => m.starts_with("integration: ") && (quantity || has_number),
        _ => quantity,
    }
}
