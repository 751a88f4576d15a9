//! Typed errors: loading a chain ([`LoadError`], allocates) and using it ([`ArmError`], `Copy`,
//! never allocates, names joints by their URDF name).

use core::fmt;

/// The longest joint or link name a chain keeps (bytes). Longer names are a load error, so
/// that a name can live inside a `Copy` error without allocation.
pub const MAX_NAME_LEN: usize = 63;

/// A joint's URDF name in fixed storage (at most [`MAX_NAME_LEN`] bytes).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Name {
    len: u8,
    bytes: [u8; MAX_NAME_LEN],
}

impl Name {
    /// The empty name.
    pub const EMPTY: Name = Name {
        len: 0,
        bytes: [0; MAX_NAME_LEN],
    };

    /// `None` if `s` is longer than [`MAX_NAME_LEN`] bytes.
    pub fn new(s: &str) -> Option<Name> {
        if s.len() > MAX_NAME_LEN {
            return None;
        }
        let mut bytes = [0; MAX_NAME_LEN];
        bytes[..s.len()].copy_from_slice(s.as_bytes());
        Some(Name {
            len: s.len() as u8,
            bytes,
        })
    }

    /// The name as text.
    pub fn as_str(&self) -> &str {
        // The bytes were copied from a whole `&str`, so they are valid UTF-8.
        core::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or("?")
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl fmt::Debug for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

/// Why a URDF could not be turned into a chain. Lines are 1-based lines of the URDF text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The text is not well-formed XML.
    #[error("URDF: not well-formed XML at line {line}, column {column}: {message}")]
    Xml {
        /// Line of the error.
        line: u32,
        /// Column of the error.
        column: u32,
        /// The XML parser's message.
        message: String,
    },
    /// The text is longer than the cap.
    #[error("URDF: {len} bytes is more than the {max}-byte cap")]
    TooLarge {
        /// Length of the text (bytes).
        len: usize,
        /// The cap (bytes).
        max: usize,
    },
    /// The root element is not `<robot>`.
    #[error("URDF: the root element is <{found}>, not <robot>")]
    NotARobot {
        /// The root element's name.
        found: String,
    },
    /// A required attribute or child element is missing.
    #[error("URDF: {element} {name:?} at line {line} has no {missing}")]
    Missing {
        /// `joint` or `link`.
        element: &'static str,
        /// Its name (empty if the name itself is missing).
        name: String,
        /// What is missing (`name`, `type`, `parent`, `child`, `limit`, `velocity`, ...).
        missing: &'static str,
        /// Line of the element.
        line: u32,
    },
    /// An attribute is not a number or a vector of three numbers, or is not finite.
    #[error(
        "URDF: joint {joint:?} at line {line}: attribute {attribute} = {value:?} is not {expected}"
    )]
    BadNumber {
        /// The joint.
        joint: String,
        /// The attribute (`origin xyz`, `limit lower`, ...).
        attribute: &'static str,
        /// Its text.
        value: String,
        /// What was expected.
        expected: &'static str,
        /// Line of the element that holds it.
        line: u32,
    },
    /// A joint type this crate does not model (`floating`, `planar`, or unknown), or a
    /// `<mimic>` joint (its motion is tied to another joint's).
    #[error(
        "URDF: joint {joint:?} at line {line} has unsupported type {kind:?} (revolute, continuous, prismatic and fixed are supported)"
    )]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type, or `mimic`.
        kind: String,
        /// Line of the joint.
        line: u32,
    },
    /// A joint's limits are inconsistent (lower > upper, velocity ≤ 0) or its axis is zero.
    #[error("URDF: joint {joint:?} at line {line}: {what}")]
    BadJoint {
        /// The joint.
        joint: String,
        /// What is wrong.
        what: &'static str,
        /// Line of the joint.
        line: u32,
    },
    /// Two links or two joints share a name, or a link has two parent joints.
    #[error("URDF: {what} {name:?} at line {line}")]
    Duplicate {
        /// `link defined twice`, `joint defined twice`, `link with two parent joints`.
        what: &'static str,
        /// The name.
        name: String,
        /// Line of the second definition.
        line: u32,
    },
    /// A link named in the chain specification or by a joint is not defined.
    #[error("URDF: no link named {link:?}")]
    NoSuchLink {
        /// The link.
        link: String,
    },
    /// The base link is not an ancestor of the tip link.
    #[error("URDF: link {base:?} is not an ancestor of link {tip:?}")]
    NotAChain {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// More moving joints between base and tip than the fixed capacity.
    #[error("URDF: {count} moving joints between base and tip, more than the {max} supported")]
    TooManyJoints {
        /// Moving joints in the chain.
        count: usize,
        /// [`crate::MAX_JOINTS`].
        max: usize,
    },
    /// A name is longer than [`MAX_NAME_LEN`] bytes.
    #[error("URDF: name {name:?} is longer than {max} bytes")]
    NameTooLong {
        /// The name.
        name: String,
        /// [`MAX_NAME_LEN`].
        max: usize,
    },
    /// The base pose or the paddle mount given with the URDF is invalid.
    #[error("chain: {field} {what}")]
    BadSpec {
        /// The field (`base_pose.orientation`, `paddle_mount.normal`, ...).
        field: &'static str,
        /// What is wrong.
        what: &'static str,
    },
}

/// Why a kinematic computation on a loaded chain failed. `Copy`: creating one never
/// allocates. Excesses are in the joint's unit (rad, rad/s, rad/s² for revolute joints; m,
/// m/s, m/s² for prismatic ones), distances in m, angles in rad.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ArmError {
    /// An input is malformed: wrong length, not finite, out of its range.
    #[error("{field}: {what} (got {value})")]
    BadInput {
        /// The input.
        field: &'static str,
        /// What is wrong.
        what: &'static str,
        /// The offending value (a length, or the number).
        value: f64,
    },
    /// No configuration within the joint limits puts the paddle at the target: the closest
    /// any start came.
    #[error(
        "unreachable: the paddle comes no closer than {distance:.6} m to the impact position (normal off by {normal_angle:.6} rad)"
    )]
    Unreachable {
        /// Closest distance from the paddle centre to the target (m).
        distance: f64,
        /// Angle between the paddle normal and the target normal there (rad).
        normal_angle: f64,
    },
    /// The pose is reached but the contact-point velocity is not in the range of the
    /// arm's Jacobian there.
    #[error(
        "singular: the arm cannot produce the impact velocity there (manipulability {manipulability:.3e}, velocity residual {velocity_residual:.3e} m/s)"
    )]
    Singular {
        /// √det(J_v J_vᵀ) of the contact point's linear Jacobian (m³/rad³ for an all-revolute arm).
        manipulability: f64,
        /// Smallest |J_v q̇ − v| (m/s).
        velocity_residual: f64,
    },
    /// A joint position limit is exceeded (by `excess`).
    #[error("joint {joint}: position limit exceeded by {excess:.6}")]
    JointLimit {
        /// The joint's URDF name.
        joint: Name,
        /// By how much (rad or m).
        excess: f64,
    },
    /// A joint velocity limit is exceeded.
    #[error("joint {joint}: velocity limit exceeded by {excess:.6}")]
    VelocityLimit {
        /// The joint's URDF name.
        joint: Name,
        /// By how much (rad/s or m/s).
        excess: f64,
    },
    /// A joint acceleration limit is exceeded.
    #[error("joint {joint}: acceleration limit exceeded by {excess:.6}")]
    AccelerationLimit {
        /// The joint's URDF name.
        joint: Name,
        /// By how much (rad/s² or m/s²).
        excess: f64,
    },
}

impl ArmError {
    pub(crate) fn bad(field: &'static str, what: &'static str, value: f64) -> ArmError {
        ArmError::BadInput { field, what, value }
    }
}
