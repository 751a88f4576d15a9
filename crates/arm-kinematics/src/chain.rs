//! The kinematic chain: moving joints from the base link to the tip link, the base pose in the
//! world frame and the paddle mount; forward kinematics and the geometric Jacobian.

use nalgebra::{Matrix3, Rotation3, SMatrix, Vector3};

use crate::error::{ArmError, Name};

/// The fixed capacity: at most this many moving joints in a chain.
pub const MAX_JOINTS: usize = 12;

/// The geometric Jacobian in fixed storage: 6 rows (linear velocity of the reference point
/// first, then angular velocity, both in world axes), one column per moving joint in chain
/// order; columns past [`Chain::dof`] are zero.
pub type Jacobian = SMatrix<f64, 6, MAX_JOINTS>;

/// A joint-space vector in fixed storage; entries past the chain's dof are zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointVec {
    n: usize,
    v: [f64; MAX_JOINTS],
}

impl JointVec {
    /// `n` zeros (`n` is clamped to [`MAX_JOINTS`]).
    pub fn zeros(n: usize) -> JointVec {
        JointVec {
            n: n.min(MAX_JOINTS),
            v: [0.0; MAX_JOINTS],
        }
    }

    /// A copy of `s`; `None` if it is longer than [`MAX_JOINTS`].
    pub fn from_slice(s: &[f64]) -> Option<JointVec> {
        if s.len() > MAX_JOINTS {
            return None;
        }
        let mut v = [0.0; MAX_JOINTS];
        v[..s.len()].copy_from_slice(s);
        Some(JointVec { n: s.len(), v })
    }

    /// The entries.
    pub fn as_slice(&self) -> &[f64] {
        &self.v[..self.n]
    }

    /// The entries, mutably.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.v[..self.n]
    }

    /// The whole fixed storage (zeros past `len`).
    pub fn raw(&self) -> &[f64; MAX_JOINTS] {
        &self.v
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether there are no entries.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

impl core::ops::Index<usize> for JointVec {
    type Output = f64;
    fn index(&self, i: usize) -> &f64 {
        &self.as_slice()[i]
    }
}

impl core::ops::IndexMut<usize> for JointVec {
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.as_mut_slice()[i]
    }
}

/// Joint positions and velocities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointState {
    /// Positions (rad or m).
    pub q: JointVec,
    /// Velocities (rad/s or m/s).
    pub qd: JointVec,
}

/// A moving joint's kind (fixed joints are folded into the neighbouring transforms at load).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, with position limits.
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis, with position limits.
    Prismatic,
}

/// One moving joint of a chain.
#[derive(Clone, Copy, Debug)]
pub struct Joint {
    pub(crate) name: Name,
    pub(crate) kind: JointKind,
    /// The joint frame before its motion relative to the previous moving joint's frame
    /// after its motion, fixed joints between them folded in — both frames *aligned*: turned
    /// so that their z axis is their joint's axis (see `urdf::align`), so that every joint
    /// moves about or along its local z and forward kinematics multiplies by R_z(q) (12
    /// products) instead of a general axis rotation.
    pub(crate) origin_r: Matrix3<f64>,
    pub(crate) origin_p: Vector3<f64>,
    /// Unit axis in the joint frame.
    pub(crate) axis: Vector3<f64>,
    pub(crate) lower: f64,
    pub(crate) upper: f64,
    pub(crate) velocity: f64,
    pub(crate) line: u32,
}

impl Joint {
    pub(crate) const PLACEHOLDER: Joint = Joint {
        name: Name::EMPTY,
        kind: JointKind::Revolute,
        origin_r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        origin_p: Vector3::new(0.0, 0.0, 0.0),
        axis: Vector3::new(0.0, 0.0, 1.0),
        lower: 0.0,
        upper: 0.0,
        velocity: 0.0,
        line: 0,
    };

    /// The URDF name.
    pub fn name(&self) -> Name {
        self.name
    }
    /// The kind.
    pub fn kind(&self) -> JointKind {
        self.kind
    }
    /// Lower position limit (rad or m; −∞ for a continuous joint).
    pub fn lower(&self) -> f64 {
        self.lower
    }
    /// Upper position limit (rad or m; +∞ for a continuous joint).
    pub fn upper(&self) -> f64 {
        self.upper
    }
    /// Velocity limit (rad/s or m/s), from the URDF's `<limit velocity>`.
    pub fn velocity_limit(&self) -> f64 {
        self.velocity
    }
    /// Unit axis in the joint's frame.
    pub fn axis(&self) -> Vector3<f64> {
        self.axis
    }
    /// Line of the joint element in the URDF.
    pub fn line(&self) -> u32 {
        self.line
    }
    /// Whether the joint translates.
    pub fn is_prismatic(&self) -> bool {
        self.kind == JointKind::Prismatic
    }
}

/// A rigid transform as a rotation matrix and a translation (`x ↦ r x + p`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Rotation (columns: the frame's axes in the parent's).
    pub r: Matrix3<f64>,
    /// Origin in the parent frame.
    pub p: Vector3<f64>,
}

impl Frame {
    /// The identity.
    pub const IDENTITY: Frame = Frame {
        r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        p: Vector3::new(0.0, 0.0, 0.0),
    };

    /// `self ∘ other`.
    pub fn then(&self, other: &Frame) -> Frame {
        Frame {
            r: self.r * other.r,
            p: self.p + self.r * other.p,
        }
    }
}

/// Where the Jacobian's linear rows are taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JacobianPoint {
    /// The tip link's origin.
    Tip,
    /// The paddle centre.
    Paddle,
}

/// Forward kinematics at one configuration, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The tip link's frame in the world.
    pub tip: Frame,
    /// The paddle centre (m).
    pub paddle_position: Vector3<f64>,
    /// The paddle's unit face normal.
    pub paddle_normal: Vector3<f64>,
}

/// A serial chain loaded from a URDF (see [`Chain::from_urdf`]). Everything after loading is
/// allocation-free, cloning included (fixed storage, names in [`Name`]s).
#[derive(Clone, Debug)]
pub struct Chain {
    pub(crate) n: usize,
    pub(crate) joints: [Joint; MAX_JOINTS],
    /// World pose of the base link.
    pub(crate) base: Frame,
    /// Tip link relative to the last moving joint's frame after its motion (fixed joints
    /// folded in); relative to the base link when there is no moving joint.
    pub(crate) tip_fixed: Frame,
    /// Paddle centre in the tip frame.
    pub(crate) paddle_centre: Vector3<f64>,
    /// Unit paddle normal in the tip frame.
    pub(crate) paddle_normal: Vector3<f64>,
    pub(crate) base_link: Name,
    pub(crate) tip_link: Name,
}

/// Rotation by `angle` about the unit `axis` (Rodrigues).
#[inline]
pub(crate) fn axis_rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// World joint axes and joint origins (after the joint's origin transform) along a chain.
pub(crate) struct Axes {
    pub(crate) axis: [Vector3<f64>; MAX_JOINTS],
    pub(crate) origin: [Vector3<f64>; MAX_JOINTS],
}

impl Chain {
    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// The moving joints in chain order (base to tip).
    pub fn joints(&self) -> &[Joint] {
        &self.joints[..self.n]
    }

    /// The base link's name.
    pub fn base_link(&self) -> &str {
        self.base_link.as_str()
    }

    /// The tip link's name.
    pub fn tip_link(&self) -> &str {
        self.tip_link.as_str()
    }

    /// The base link's pose in the world frame.
    pub fn base_pose(&self) -> Frame {
        self.base
    }

    /// The paddle centre (m) and unit normal in the tip frame.
    pub fn paddle_mount(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.paddle_centre, self.paddle_normal)
    }

    /// Checks a joint-position vector: length, finite, within the position limits.
    pub fn check_positions(&self, q: &[f64]) -> Result<JointVec, ArmError> {
        let v = self.check_len("q", q)?;
        for (j, &x) in self.joints().iter().zip(q) {
            if x < j.lower {
                return Err(ArmError::JointLimit {
                    joint: j.name,
                    excess: j.lower - x,
                });
            }
            if x > j.upper {
                return Err(ArmError::JointLimit {
                    joint: j.name,
                    excess: x - j.upper,
                });
            }
        }
        Ok(v)
    }

    /// Checks a joint-velocity vector: length, finite, within the velocity limits.
    pub fn check_velocities(&self, qd: &[f64]) -> Result<JointVec, ArmError> {
        let v = self.check_len("qd", qd)?;
        for (j, &x) in self.joints().iter().zip(qd) {
            if x.abs() > j.velocity {
                return Err(ArmError::VelocityLimit {
                    joint: j.name,
                    excess: x.abs() - j.velocity,
                });
            }
        }
        Ok(v)
    }

    /// Checks length and finiteness only.
    pub(crate) fn check_len(&self, field: &'static str, x: &[f64]) -> Result<JointVec, ArmError> {
        if x.len() != self.n {
            return Err(ArmError::bad(
                field,
                "length is not the number of moving joints",
                x.len() as f64,
            ));
        }
        if let Some(&bad) = x.iter().find(|v| !v.is_finite()) {
            return Err(ArmError::bad(field, "entry is not finite", bad));
        }
        // The length is checked against n ≤ MAX_JOINTS just above.
        JointVec::from_slice(x).ok_or(ArmError::bad(field, "too long", x.len() as f64))
    }

    /// The tip frame and the world axes and origins of the moving joints; `q` is trusted.
    pub(crate) fn forward(&self, q: &[f64; MAX_JOINTS], axes: &mut Axes) -> Frame {
        let mut f = self.base;
        for (i, j) in self.joints().iter().enumerate() {
            // The joint frame before its motion.
            // The joint frame before its motion (aligned: its z is the joint axis).
            let p = f.p + f.r * j.origin_p;
            let r = f.r * j.origin_r;
            let a: Vector3<f64> = r.column(2).into();
            axes.axis[i] = a;
            axes.origin[i] = p;
            match j.kind {
                JointKind::Revolute | JointKind::Continuous => {
                    // r · R_z(q): columns (c x + s y, −s x + c y, z).
                    let (sn, cs) = q[i].sin_cos();
                    let x: Vector3<f64> = r.column(0).into();
                    let y: Vector3<f64> = r.column(1).into();
                    f = Frame {
                        r: Matrix3::from_columns(&[x * cs + y * sn, y * cs - x * sn, a]),
                        p,
                    };
                }
                JointKind::Prismatic => {
                    f = Frame { r, p: p + a * q[i] };
                }
            }
        }
        f.then(&self.tip_fixed)
    }

    /// Forward kinematics without validation, for trusted inner loops.
    pub(crate) fn pose_raw(&self, q: &[f64; MAX_JOINTS], axes: &mut Axes) -> Pose {
        let tip = self.forward(q, axes);
        Pose {
            tip,
            paddle_position: tip.p + tip.r * self.paddle_centre,
            paddle_normal: tip.r * self.paddle_normal,
        }
    }

    /// The Jacobian whose linear rows are the velocity of `point` (world frame).
    pub(crate) fn jacobian_raw(&self, axes: &Axes, point: &Vector3<f64>) -> Jacobian {
        let mut jac = Jacobian::zeros();
        for (i, j) in self.joints().iter().enumerate() {
            let a = axes.axis[i];
            let (lin, ang) = match j.kind {
                JointKind::Prismatic => (a, Vector3::zeros()),
                _ => (a.cross(&(point - axes.origin[i])), a),
            };
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
        }
        jac
    }

    pub(crate) fn new_axes() -> Axes {
        Axes {
            axis: [Vector3::zeros(); MAX_JOINTS],
            origin: [Vector3::zeros(); MAX_JOINTS],
        }
    }

    /// Forward kinematics: the tip frame, the paddle centre and normal in the world frame.
    /// `q` must have [`Chain::dof`] finite entries (limits are not checked here: use
    /// [`Chain::check_positions`]).
    pub fn fk(&self, q: &[f64]) -> Result<Pose, ArmError> {
        let q = self.check_len("q", q)?;
        let mut axes = Self::new_axes();
        Ok(self.pose_raw(q.raw(), &mut axes))
    }

    /// The world-aligned geometric Jacobian at `q`: row 0-2 the linear velocity of `point`
    /// (the tip origin or the paddle centre), rows 3-5 the angular velocity, world axes
    /// (Pinocchio's `LOCAL_WORLD_ALIGNED`).
    pub fn jacobian(&self, q: &[f64], point: JacobianPoint) -> Result<Jacobian, ArmError> {
        let q = self.check_len("q", q)?;
        let mut axes = Self::new_axes();
        let pose = self.pose_raw(q.raw(), &mut axes);
        let at = match point {
            JacobianPoint::Tip => pose.tip.p,
            JacobianPoint::Paddle => pose.paddle_position,
        };
        Ok(self.jacobian_raw(&axes, &at))
    }

    /// The paddle centre's velocity and the world angular velocity at `(q, q̇)`.
    pub fn paddle_twist(
        &self,
        q: &[f64],
        qd: &[f64],
    ) -> Result<(Vector3<f64>, Vector3<f64>), ArmError> {
        let jac = self.jacobian(q, JacobianPoint::Paddle)?;
        let qd = self.check_len("qd", qd)?;
        let t = jac * nalgebra::SVector::<f64, MAX_JOINTS>::from_column_slice(qd.raw());
        Ok((t.fixed_rows::<3>(0).into(), t.fixed_rows::<3>(3).into()))
    }

    /// The manipulability √det(J_v J_vᵀ) of the paddle centre's linear Jacobian.
    pub fn manipulability(&self, q: &[f64]) -> Result<f64, ArmError> {
        let jac = self.jacobian(q, JacobianPoint::Paddle)?;
        Ok(linear_manipulability(&jac))
    }

    /// Mid-range of every joint (0 for continuous joints).
    pub fn mid_range(&self) -> JointVec {
        let mut m = JointVec::zeros(self.n);
        for (i, j) in self.joints().iter().enumerate() {
            m[i] = if j.kind == JointKind::Continuous {
                0.0
            } else {
                0.5 * (j.lower + j.upper)
            };
        }
        m
    }
}

/// √det(J_v J_vᵀ) of the linear rows.
pub(crate) fn linear_manipulability(jac: &Jacobian) -> f64 {
    let jv = jac.fixed_rows::<3>(0);
    let m: Matrix3<f64> = jv * jv.transpose();
    m.determinant().max(0.0).sqrt()
}

/// Checks a rotation matrix within `1e-6` and returns it re-orthonormalised.
pub(crate) fn checked_rotation(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    if m.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let e = (m.transpose() * m - Matrix3::identity()).norm();
    if e > 1e-6 || m.determinant() <= 0.0 {
        return None;
    }
    Some(*Rotation3::from_matrix_eps(m, 1e-15, 100, Rotation3::identity()).matrix())
}
