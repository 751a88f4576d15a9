//! Loading a [`Chain`] from URDF text (roxmltree). Only the kinematic part is read: links'
//! names, joints' type, parent, child, `<origin xyz rpy>`, `<axis xyz>` and `<limit lower upper
//! velocity>`; visuals, collisions, inertias and transmissions are ignored.

use std::collections::HashMap;

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::chain::{Chain, Frame, Joint, JointKind, MAX_JOINTS, axis_rotation, checked_rotation};
use crate::error::{LoadError, MAX_NAME_LEN, Name};

/// The largest URDF text accepted (bytes).
pub const MAX_URDF_BYTES: usize = 16 << 20;

/// Which part of a URDF makes the chain, and where it stands.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainSpec {
    /// The link the chain starts from (fixed in the world at `base_pose`).
    pub base_link: String,
    /// The link that carries the paddle.
    pub tip_link: String,
    /// Rotation of the base link in the world frame (columns: its axes); orthonormal within
    /// 1e-6, re-orthonormalised.
    pub base_orientation: Matrix3<f64>,
    /// Origin of the base link in the world frame (m).
    pub base_position: Vector3<f64>,
    /// The paddle centre in the tip link's frame (m).
    pub paddle_centre: Vector3<f64>,
    /// The paddle's face normal in the tip link's frame (normalised; must not be zero).
    pub paddle_normal: Vector3<f64>,
}

impl ChainSpec {
    /// Base at the world origin, paddle at the tip origin with normal +z.
    pub fn new(base_link: &str, tip_link: &str) -> ChainSpec {
        ChainSpec {
            base_link: base_link.to_string(),
            tip_link: tip_link.to_string(),
            base_orientation: Matrix3::identity(),
            base_position: Vector3::zeros(),
            paddle_centre: Vector3::zeros(),
            paddle_normal: Vector3::z(),
        }
    }
}

fn line_of(doc: &roxmltree::Document, node: roxmltree::Node) -> u32 {
    doc.text_pos_at(node.range().start).row
}

struct RawJoint<'a> {
    name: &'a str,
    kind: &'a str,
    parent: &'a str,
    child: &'a str,
    origin: Frame,
    axis: Vector3<f64>,
    lower: Option<f64>,
    upper: Option<f64>,
    velocity: Option<f64>,
    line: u32,
    /// A joint type this chain cannot hold (`floating`, `planar`, or `mimic` for a joint
    /// tied to another): an error only if the joint lies between the base and the tip, so
    /// that a URDF whose gripper fingers mimic each other still loads its arm.
    unsupported: Option<&'a str>,
}

fn parse_f64(s: &str) -> Option<f64> {
    let v: f64 = s.trim().parse().ok()?;
    v.is_finite().then_some(v)
}

fn parse_vec3(s: &str) -> Option<Vector3<f64>> {
    let mut it = s.split_whitespace();
    let v = Vector3::new(
        parse_f64(it.next()?)?,
        parse_f64(it.next()?)?,
        parse_f64(it.next()?)?,
    );
    it.next().is_none().then_some(v)
}

/// URDF's roll-pitch-yaw: R = R_z(yaw) R_y(pitch) R_x(roll) (fixed axes x, y, z).
pub fn rpy_matrix(rpy: &Vector3<f64>) -> Matrix3<f64> {
    axis_rotation(&Vector3::z(), rpy.z)
        * axis_rotation(&Vector3::y(), rpy.y)
        * axis_rotation(&Vector3::x(), rpy.x)
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

impl Chain {
    /// Loads the chain from `spec.base_link` to `spec.tip_link` of a URDF. Fixed joints are
    /// folded into the transforms; revolute and prismatic joints need `<limit lower upper
    /// velocity>`, continuous ones `<limit velocity>`. Allocates (the only step that does).
    pub fn from_urdf(text: &str, spec: &ChainSpec) -> Result<Chain, LoadError> {
        if text.len() > MAX_URDF_BYTES {
            return Err(LoadError::TooLarge {
                len: text.len(),
                max: MAX_URDF_BYTES,
            });
        }
        let base_r = checked_rotation(&spec.base_orientation).ok_or(LoadError::BadSpec {
            field: "base_pose.orientation",
            what: "is not a rotation matrix (orthonormal within 1e-6, determinant +1)",
        })?;
        if spec.base_position.iter().any(|v| !v.is_finite()) {
            return Err(LoadError::BadSpec {
                field: "base_pose.position",
                what: "is not finite",
            });
        }
        if spec.paddle_centre.iter().any(|v| !v.is_finite()) {
            return Err(LoadError::BadSpec {
                field: "paddle_mount.position",
                what: "is not finite",
            });
        }
        let nn = spec.paddle_normal.norm();
        if !nn.is_finite() || nn < 1e-9 {
            return Err(LoadError::BadSpec {
                field: "paddle_mount.normal",
                what: "is zero or not finite",
            });
        }
        let doc = roxmltree::Document::parse(text).map_err(|e| {
            let p = e.pos();
            LoadError::Xml {
                line: p.row,
                column: p.col,
                message: e.to_string(),
            }
        })?;
        let root = doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(LoadError::NotARobot {
                found: root.tag_name().name().to_string(),
            });
        }
        let mut links: HashMap<&str, u32> = HashMap::new();
        let mut joints: Vec<RawJoint> = Vec::new();
        let mut parent_of: HashMap<&str, usize> = HashMap::new();
        for node in root.children().filter(|c| c.is_element()) {
            let line = line_of(&doc, node);
            match node.tag_name().name() {
                "link" => {
                    let name = node.attribute("name").ok_or(LoadError::Missing {
                        element: "link",
                        name: String::new(),
                        missing: "name",
                        line,
                    })?;
                    if links.insert(name, line).is_some() {
                        return Err(LoadError::Duplicate {
                            what: "link defined twice",
                            name: name.to_string(),
                            line,
                        });
                    }
                }
                "joint" => {
                    let j = parse_joint(&doc, node, line)?;
                    if joints.iter().any(|o| o.name == j.name) {
                        return Err(LoadError::Duplicate {
                            what: "joint defined twice",
                            name: j.name.to_string(),
                            line,
                        });
                    }
                    if parent_of.insert(j.child, joints.len()).is_some() {
                        return Err(LoadError::Duplicate {
                            what: "link with two parent joints",
                            name: j.child.to_string(),
                            line,
                        });
                    }
                    joints.push(j);
                }
                _ => {}
            }
        }
        for l in [spec.base_link.as_str(), spec.tip_link.as_str()] {
            if !links.contains_key(l) {
                return Err(LoadError::NoSuchLink {
                    link: l.to_string(),
                });
            }
        }
        // Walk up from the tip to the base.
        let mut path: Vec<usize> = Vec::new();
        let mut link = spec.tip_link.as_str();
        while link != spec.base_link {
            let Some(&ji) = parent_of.get(link) else {
                return Err(LoadError::NotAChain {
                    base: spec.base_link.clone(),
                    tip: spec.tip_link.clone(),
                });
            };
            if path.len() > joints.len() {
                // A cycle of joints (malformed tree).
                return Err(LoadError::NotAChain {
                    base: spec.base_link.clone(),
                    tip: spec.tip_link.clone(),
                });
            }
            path.push(ji);
            link = joints[ji].parent;
        }
        path.reverse();
        let moving = path.iter().filter(|&&i| joints[i].kind != "fixed").count();
        if moving > MAX_JOINTS {
            return Err(LoadError::TooManyJoints {
                count: moving,
                max: MAX_JOINTS,
            });
        }
        let mut out = [Joint::PLACEHOLDER; MAX_JOINTS];
        let mut n = 0;
        // The fixed transform accumulated since the last moving joint.
        let mut acc = Frame::IDENTITY;
        for &ji in &path {
            let j = &joints[ji];
            if let Some(kind) = j.unsupported {
                return Err(LoadError::UnsupportedJoint {
                    joint: j.name.to_string(),
                    kind: kind.to_string(),
                    line: j.line,
                });
            }
            let origin = acc.then(&j.origin);
            if j.kind == "fixed" {
                acc = origin;
                continue;
            }
            acc = Frame::IDENTITY;
            let name = name_of(j.name)?;
            let bad = |what| LoadError::BadJoint {
                joint: j.name.to_string(),
                what,
                line: j.line,
            };
            let missing = |missing| LoadError::Missing {
                element: "joint",
                name: j.name.to_string(),
                missing,
                line: j.line,
            };
            let norm = j.axis.norm();
            if norm < 1e-9 {
                return Err(bad("axis is zero"));
            }
            let velocity = j.velocity.ok_or(missing("limit velocity"))?;
            if velocity <= 0.0 {
                return Err(bad("velocity limit is not positive"));
            }
            let (kind, lower, upper) = match j.kind {
                "continuous" => (JointKind::Continuous, f64::NEG_INFINITY, f64::INFINITY),
                k => {
                    let lower = j.lower.ok_or(missing("limit lower"))?;
                    let upper = j.upper.ok_or(missing("limit upper"))?;
                    if lower > upper {
                        return Err(bad("lower limit above upper limit"));
                    }
                    let kind = if k == "revolute" {
                        JointKind::Revolute
                    } else {
                        JointKind::Prismatic
                    };
                    (kind, lower, upper)
                }
            };
            out[n] = Joint {
                name,
                kind,
                origin_r: origin.r,
                origin_p: origin.p,
                axis: j.axis / norm,
                lower,
                upper,
                velocity,
                line: j.line,
            };
            n += 1;
        }
        let tip_fixed = align(&mut out[..n], acc);
        let base = Frame {
            r: base_r,
            p: spec.base_position,
        };
        Ok(Chain {
            n,
            joints: out,
            base,
            tip_fixed,
            paddle_centre: spec.paddle_centre,
            paddle_normal: spec.paddle_normal / nn,
            base_link: name_of(&spec.base_link)?,
            tip_link: name_of(&spec.tip_link)?,
        })
    }
}

fn name_of(s: &str) -> Result<Name, LoadError> {
    Name::new(s).ok_or(LoadError::NameTooLong {
        name: s.to_string(),
        max: MAX_NAME_LEN,
    })
}

/// A rotation taking +z to the unit vector `a`.
fn z_to(a: &Vector3<f64>) -> Matrix3<f64> {
    match Rotation3::rotation_between(&Vector3::z(), a) {
        Some(r) => *r.matrix(),
        // a = −z: a half turn about x.
        None => Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
    }
}

/// Re-expresses the joints' origins between *aligned* frames: joint i's frame turned by
/// P_i, with P_i e_z = axis_i, so that its motion is R_z(q) (or a slide along z):
/// P R_z(q) Pᵀ = R(axis, q). The origins become O'_i = P_{i−1}ᵀ O_i P_i, and the tip
/// transform P_nᵀ T. Returns the tip transform.
fn align(joints: &mut [Joint], tip: Frame) -> Frame {
    let mut prev = Matrix3::identity();
    for j in joints.iter_mut() {
        let p = z_to(&j.axis);
        j.origin_r = prev.transpose() * j.origin_r * p;
        j.origin_p = prev.transpose() * j.origin_p;
        prev = p;
    }
    Frame {
        r: prev.transpose() * tip.r,
        p: prev.transpose() * tip.p,
    }
}

fn parse_joint<'a>(
    doc: &roxmltree::Document,
    node: roxmltree::Node<'a, '_>,
    line: u32,
) -> Result<RawJoint<'a>, LoadError> {
    let name = node.attribute("name").ok_or(LoadError::Missing {
        element: "joint",
        name: String::new(),
        missing: "name",
        line,
    })?;
    let missing = |missing| LoadError::Missing {
        element: "joint",
        name: name.to_string(),
        missing,
        line,
    };
    let kind = node.attribute("type").ok_or(missing("type"))?;
    let unsupported = if child(node, "mimic").is_some() {
        Some("mimic")
    } else if !matches!(kind, "revolute" | "continuous" | "prismatic" | "fixed") {
        Some(kind)
    } else {
        None
    };
    let link_attr = |tag, missing_what| {
        child(node, tag)
            .and_then(|c| c.attribute("link"))
            .ok_or(missing(missing_what))
    };
    let parent = link_attr("parent", "parent link")?;
    let child_link = link_attr("child", "child link")?;
    let number =
        |el: roxmltree::Node, attr: &str, label: &'static str| -> Result<Option<f64>, LoadError> {
            match el.attribute(attr) {
                None => Ok(None),
                Some(s) => parse_f64(s).map(Some).ok_or_else(|| LoadError::BadNumber {
                    joint: name.to_string(),
                    attribute: label,
                    value: s.to_string(),
                    expected: "a finite number",
                    line: line_of(doc, el),
                }),
            }
        };
    let vec3 =
        |el: roxmltree::Node, attr: &str, label: &'static str, default: Vector3<f64>| match el
            .attribute(attr)
        {
            None => Ok(default),
            Some(s) => parse_vec3(s).ok_or_else(|| LoadError::BadNumber {
                joint: name.to_string(),
                attribute: label,
                value: s.to_string(),
                expected: "three finite numbers",
                line: line_of(doc, el),
            }),
        };
    let mut origin = Frame::IDENTITY;
    if let Some(o) = child(node, "origin") {
        let xyz = vec3(o, "xyz", "origin xyz", Vector3::zeros())?;
        let rpy = vec3(o, "rpy", "origin rpy", Vector3::zeros())?;
        origin = Frame {
            r: rpy_matrix(&rpy),
            p: xyz,
        };
    }
    let axis = match child(node, "axis") {
        Some(a) => vec3(a, "xyz", "axis xyz", Vector3::x())?,
        None => Vector3::x(), // the URDF default
    };
    let (mut lower, mut upper, mut velocity) = (None, None, None);
    if let Some(l) = child(node, "limit") {
        // URDF's defaults: lower = upper = 0 when absent.
        lower = Some(number(l, "lower", "limit lower")?.unwrap_or(0.0));
        upper = Some(number(l, "upper", "limit upper")?.unwrap_or(0.0));
        velocity = number(l, "velocity", "limit velocity")?;
    }
    Ok(RawJoint {
        name,
        kind,
        parent,
        child: child_link,
        origin,
        axis,
        lower,
        upper,
        velocity,
        line,
        unsupported,
    })
}
