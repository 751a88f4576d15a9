//! The physical outcomes that end a plan without a stroke: why a ball cannot be returned,
//! and which paddle limit a plan exceeds. Carried by [`crate::Error`].

use core::fmt;

use nalgebra::Vector3;

/// Why an incoming ball cannot be returned under the impact selection's rules.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum UnreturnableReason {
    /// The ball hits the net (its path ends there).
    NetHit {
        /// When, s.
        time: f64,
        /// The centre there, m.
        position: Vector3<f64>,
    },
    /// It comes down to table height (centre at `z = r`) off the table before bouncing on
    /// our half.
    MissedTable {
        /// When, s.
        time: f64,
        /// The centre there, m.
        position: Vector3<f64>,
    },
    /// It reaches the plane (or, for the workspace, the end of its path) without having
    /// bounced on our half.
    NoBounceOnOurHalf {
        /// When it reaches the plane (or where its path ends), s.
        time: f64,
    },
    /// It bounces a second time on our half before the plane.
    SecondBounceOnOurHalf {
        /// When, s.
        time: f64,
        /// The centre there, m.
        position: Vector3<f64>,
    },
    /// After its bounce on our half it bounces on the opponent's half before the plane.
    BouncedBackOverTheNet {
        /// When, s.
        time: f64,
    },
    /// Its centre is below `z_min` at the plane.
    BelowMinimumHeight {
        /// When it crosses the plane, s.
        time: f64,
        /// Its centre's height there, m.
        z: f64,
        /// The lowest accepted, m.
        z_min: f64,
    },
    /// It stops bouncing (the hop after a bounce is too small to resolve: it rolls) before
    /// it can be struck.
    Rolling {
        /// When, s.
        time: f64,
    },
    /// It does not reach the plane within the prediction horizon.
    NotReached {
        /// The horizon, s.
        horizon: f64,
    },
    /// Its centre is never inside the workspace box between its bounce on our half and its
    /// next bounce (at the scan's grid, and not before the earliest possible impact).
    NotInWorkspace,
    /// It reaches the plane before the earliest possible impact time (the paddle's
    /// trajectory ends ε before the impact and starts at t = 0, or after the track's last
    /// measurement).
    TooEarly {
        /// When it reaches the plane, s.
        time: f64,
        /// The earliest impact time, s.
        earliest: f64,
    },
    /// With an arm: at no candidate impact time in the workspace can the arm strike the
    /// ball within its reach and its joint limits. `reason` is the closest candidate's
    /// ([`crate::arm::miss_rank`]: a limit exceeded before a singular velocity before a pose
    /// out of reach, then the smallest relative excess or distance) — the joint and the
    /// excess of its position, velocity or acceleration limit, singular with the
    /// manipulability, or out of reach with the closest distance.
    ArmCannotStrike {
        /// The closest candidate impact time, s.
        time: f64,
        /// Why the arm cannot strike there.
        reason: arm_kinematics::ArmError,
    },
}

impl UnreturnableReason {
    /// A stable code for the reason (for counting and machine output): `net`,
    /// `missed_table`, `no_bounce_on_our_half`, `second_bounce_on_our_half`,
    /// `bounced_back_over_the_net`, `below_z_min`, `rolling`, `not_reached`,
    /// `not_in_workspace`, `too_early`; with an arm `arm_unreachable`, `arm_singular`,
    /// `arm_joint_limit`, `arm_velocity_limit`, `arm_acceleration_limit` (`arm_other` for
    /// any other arm failure).
    pub fn code(&self) -> &'static str {
        match self {
            Self::NetHit { .. } => "net",
            Self::MissedTable { .. } => "missed_table",
            Self::NoBounceOnOurHalf { .. } => "no_bounce_on_our_half",
            Self::SecondBounceOnOurHalf { .. } => "second_bounce_on_our_half",
            Self::BouncedBackOverTheNet { .. } => "bounced_back_over_the_net",
            Self::BelowMinimumHeight { .. } => "below_z_min",
            Self::Rolling { .. } => "rolling",
            Self::NotReached { .. } => "not_reached",
            Self::NotInWorkspace => "not_in_workspace",
            Self::TooEarly { .. } => "too_early",
            Self::ArmCannotStrike { reason, .. } => arm_failure_code(reason),
        }
    }
}

impl fmt::Display for UnreturnableReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = |v: &Vector3<f64>| format!("({:.3}, {:.3}, {:.3}) m", v.x, v.y, v.z);
        match self {
            Self::NetHit { time, position } => {
                write!(
                    f,
                    "it hits the net at t = {time:.4} s, centre at {}",
                    p(position)
                )
            }
            Self::MissedTable { time, position } => write!(
                f,
                "it misses the table: it comes down to table height off the table at \
                 t = {time:.4} s, centre at {}, before bouncing on our half",
                p(position)
            ),
            Self::NoBounceOnOurHalf { time } => write!(
                f,
                "it has not bounced on our half when it reaches the impact region \
                 (t = {time:.4} s)"
            ),
            Self::SecondBounceOnOurHalf { time, position } => write!(
                f,
                "it bounces a second time on our half at t = {time:.4} s, centre at {}, \
                 before the impact plane",
                p(position)
            ),
            Self::BouncedBackOverTheNet { time } => write!(
                f,
                "after bouncing on our half it bounces on the opponent's half at \
                 t = {time:.4} s"
            ),
            Self::BelowMinimumHeight { time, z, z_min } => write!(
                f,
                "its centre is at z = {z:.4} m at the impact plane (t = {time:.4} s), \
                 {:.4} m below z_min = {z_min} m",
                z_min - z
            ),
            Self::Rolling { time } => write!(
                f,
                "it stops bouncing (rolls on the table) at t = {time:.4} s, before it can \
                 be struck"
            ),
            Self::NotReached { horizon } => write!(
                f,
                "it does not reach the impact plane within the {horizon} s prediction horizon"
            ),
            Self::NotInWorkspace => write!(
                f,
                "its centre is never inside the workspace box between its bounce on our half \
                 and its next bounce"
            ),
            Self::TooEarly { time, earliest } => write!(
                f,
                "it reaches the impact plane at t = {time:.4} s, before the earliest possible \
                 impact at t = {earliest:.4} s"
            ),
            Self::ArmCannotStrike { time, reason } => write!(
                f,
                "the arm cannot strike it at any time in the workspace (closest candidate \
                 t = {time:.4} s: {reason})"
            ),
        }
    }
}

/// A limited quantity of the paddle's motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitedQuantity {
    /// |ṗ|, m/s.
    Speed,
    /// |p̈|, m/s².
    Acceleration,
    /// |ω|, rad/s.
    AngularSpeed,
}

impl LimitedQuantity {
    /// The scenario's key of its limit.
    pub fn key(&self) -> &'static str {
        match self {
            Self::Speed => "max_speed",
            Self::Acceleration => "max_acceleration",
            Self::AngularSpeed => "max_angular_speed",
        }
    }

    /// Its unit.
    pub fn unit(&self) -> &'static str {
        match self {
            Self::Speed => "m/s",
            Self::Acceleration => "m/s²",
            Self::AngularSpeed => "rad/s",
        }
    }
}

impl fmt::Display for LimitedQuantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Speed => "speed",
            Self::Acceleration => "acceleration",
            Self::AngularSpeed => "angular speed",
        })
    }
}

/// A stable code for an arm failure (for counting and machine output): `arm_unreachable`,
/// `arm_singular`, `arm_joint_limit`, `arm_velocity_limit`, `arm_acceleration_limit`, or
/// `arm_other`.
pub fn arm_failure_code(e: &arm_kinematics::ArmError) -> &'static str {
    match e {
        arm_kinematics::ArmError::Unreachable { .. } => "arm_unreachable",
        arm_kinematics::ArmError::Singular { .. } => "arm_singular",
        arm_kinematics::ArmError::JointLimit { .. } => "arm_joint_limit",
        arm_kinematics::ArmError::VelocityLimit { .. } => "arm_velocity_limit",
        arm_kinematics::ArmError::AccelerationLimit { .. } => "arm_acceleration_limit",
        _ => "arm_other",
    }
}
