//! `batting.Robot`: the kinematic chain of an arm from its URDF (the layer `arm-kinematics`
//! through [`api`]), so that its forward kinematics and Jacobian can be checked against
//! other libraries and the scenario's `"robot"` object built from Python.
//!
//! The chain is loaded once (that allocates); `fk`, `jacobian`, `paddle_twist` and
//! `manipulability` validate their arguments (length, finite) and raise `BadInput` on
//! anything else.

use std::path::{Path, PathBuf};

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::api::{self, ArmError, Chain, ChainSpec, JacobianPoint, JointKind, RobotSpec};
use crate::convert::{self, Bad};
use crate::errors;

/// Path of a URDF argument: a `str` or an `os.PathLike`.
fn path_arg(obj: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    let py = obj.py();
    let fspath = py.import("os")?.getattr("fspath")?;
    match fspath.call1((obj,)) {
        Ok(p) if p.is_instance_of::<PyString>() => Ok(PathBuf::from(p.extract::<String>()?)),
        _ => Err(errors::bad_input(
            py,
            format!(
                "urdf: {} is not a path (expected a str or an os.PathLike of text)",
                convert::repr(obj)
            ),
        )),
    }
}

/// A Python value as one of the scenario's robot sub-objects (strict serde: unknown fields
/// rejected, the failing field named).
fn sub_object<T: DeserializeOwned>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<T> {
    let py = obj.py();
    let v = convert::to_value(obj).map_err(|b| {
        errors::from_bad(
            py,
            &Bad {
                path: if b.path.is_empty() {
                    name.to_owned()
                } else {
                    format!("{name}.{}", b.path)
                },
                reason: b.reason,
            },
        )
    })?;
    serde_path_to_error::deserialize::<_, T>(v).map_err(|e| {
        let path = e.path().to_string();
        let at = if path == "." || path.is_empty() {
            name.to_owned()
        } else {
            format!("{name}.{path}")
        };
        errors::bad_input(py, format!("{at}: {}", e.inner()))
    })
}

/// Up to 4 rows of 4 finite numbers.
fn rows4(obj: &Bound<'_, PyAny>) -> Result<Vec<[f64; 4]>, Bad> {
    let bad = |path: String, reason: String| Bad { path, reason };
    let v = convert::to_value(obj).map_err(|b| bad(format!("base_pose{}", b.path), b.reason))?;
    let Value::Array(items) = v else {
        return Err(bad(
            "base_pose".into(),
            "expected a dict or a 4×4 array".into(),
        ));
    };
    if items.len() > 4 {
        return Err(bad(
            "base_pose".into(),
            format!("{} rows; expected 4", items.len()),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, row)| {
            let p = format!("base_pose[{i}]");
            let Value::Array(xs) = row else {
                return Err(bad(p, "expected a row of 4 numbers".into()));
            };
            if xs.len() != 4 {
                return Err(bad(p, format!("{} values; expected 4", xs.len())));
            }
            let mut out = [0.0; 4];
            for (k, x) in xs.iter().enumerate() {
                out[k] = convert::number(x, &format!("{p}[{k}]"))?;
            }
            Ok(out)
        })
        .collect()
}

/// A base pose given as a 4×4 homogeneous matrix (numpy array or nested lists).
fn homogeneous(obj: &Bound<'_, PyAny>) -> PyResult<api::BasePose> {
    let py = obj.py();
    let rows = rows4(obj).map_err(|b| errors::from_bad(py, &b))?;
    if rows.len() != 4 {
        return Err(errors::bad_input(
            py,
            format!(
                "base_pose: {} rows; a 4×4 homogeneous matrix has 4",
                rows.len()
            ),
        ));
    }
    if rows[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(errors::bad_input(
            py,
            format!(
                "base_pose[3]: {:?}; the last row of a homogeneous matrix is [0, 0, 0, 1]",
                rows[3]
            ),
        ));
    }
    let mut b = api::BasePose {
        position: [0.0; 3],
        orientation: [[0.0; 3]; 3],
    };
    for i in 0..3 {
        b.position[i] = rows[i][3];
        b.orientation[i] = [rows[i][0], rows[i][1], rows[i][2]];
    }
    Ok(b)
}

fn arm_error(py: Python<'_>, field: &str, e: &ArmError) -> PyErr {
    match e {
        ArmError::BadInput { what, value, .. } => {
            errors::bad_input(py, format!("{field}: {what} (got {value})"))
        }
        other => errors::bad_input(py, format!("{field}: {other}")),
    }
}

/// The chain of an arm from its URDF: forward kinematics and the geometric Jacobian.
#[pyclass(module = "batting", name = "Robot", frozen)]
pub struct PyRobot {
    chain: Chain,
    spec: RobotSpec,
    has_acceleration_limits: bool,
}

impl PyRobot {
    fn joints_vec(&self, py: Python<'_>, q: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
        let v = convert::vector(q, name, api::MAX_JOINTS).map_err(|b| errors::from_bad(py, &b))?;
        if v.len() != self.chain.dof() {
            return Err(errors::bad_input(
                py,
                format!(
                    "{name}: {} values; the chain has {} moving joints ({})",
                    v.len(),
                    self.chain.dof(),
                    self.names().join(", ")
                ),
            ));
        }
        Ok(v)
    }

    fn names(&self) -> Vec<String> {
        self.chain
            .joints()
            .iter()
            .map(|j| j.name().as_str().to_owned())
            .collect()
    }

    fn per_joint<'py>(&self, py: Python<'py>, f: impl Fn(&api::Joint) -> f64) -> Bound<'py, PyAny> {
        let v: Vec<f64> = self.chain.joints().iter().map(f).collect();
        PyArray1::from_vec(py, v).into_any()
    }
}

fn matrix4<'py>(py: Python<'py>, f: &api::ArmFrame) -> PyResult<Bound<'py, PyAny>> {
    let mut flat = Vec::with_capacity(16);
    for i in 0..3 {
        for j in 0..3 {
            flat.push(f.r[(i, j)]);
        }
        flat.push(f.p[i]);
    }
    flat.extend_from_slice(&[0.0, 0.0, 0.0, 1.0]);
    Ok(PyArray1::from_vec(py, flat).reshape([4, 4])?.into_any())
}

fn vec3<'py>(py: Python<'py>, v: &nalgebra::Vector3<f64>) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v.as_slice()).into_any()
}

#[pymethods]
impl PyRobot {
    /// Loads the chain from `base_link` to `tip_link` of the URDF at `urdf` (a path; a
    /// relative one from the current directory).
    #[new]
    #[pyo3(signature = (urdf, base_link, tip_link, base_pose=None, paddle_mount=None,
                        acceleration_limits=None, rest=None, start=None))]
    fn new(
        py: Python<'_>,
        urdf: &Bound<'_, PyAny>,
        base_link: &str,
        tip_link: &str,
        base_pose: Option<&Bound<'_, PyAny>>,
        paddle_mount: Option<&Bound<'_, PyAny>>,
        acceleration_limits: Option<&Bound<'_, PyAny>>,
        rest: Option<&Bound<'_, PyAny>>,
        start: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let path = path_arg(urdf)?;
        let path = if path.is_absolute() {
            path
        } else {
            std::env::current_dir()
                .map_err(|e| errors::bad_input(py, format!("urdf: no current directory: {e}")))?
                .join(path)
        };
        let base_pose = match base_pose {
            None => None,
            Some(b) if b.is_instance_of::<PyDict>() => {
                Some(sub_object::<api::BasePose>(b, "base_pose")?)
            }
            Some(b) => Some(homogeneous(b)?),
        };
        let paddle_mount = match paddle_mount {
            None => None,
            Some(m) => Some(sub_object::<api::PaddleMount>(m, "paddle_mount")?),
        };
        let start = match start {
            None => None,
            Some(s) => Some(sub_object::<api::JointStart>(s, "start")?),
        };
        let rest = match rest {
            None => None,
            Some(r) => Some(
                convert::vector(r, "rest", api::MAX_JOINTS)
                    .map_err(|b| errors::from_bad(py, &b))?,
            ),
        };
        let accel = match acceleration_limits {
            None => None,
            Some(a) => Some(
                convert::vector(a, "acceleration_limits", api::MAX_JOINTS)
                    .map_err(|b| errors::from_bad(py, &b))?,
            ),
        };
        let chain = load_chain(py, &path, base_link, tip_link, &base_pose, &paddle_mount)?;
        let spec = RobotSpec {
            urdf: path.display().to_string(),
            base_link: base_link.to_owned(),
            tip_link: tip_link.to_owned(),
            base_pose,
            paddle_mount,
            acceleration_limits: accel.clone().unwrap_or_default(),
            rest,
            start,
        };
        match &accel {
            // Everything the scenario's robot object holds, validated as the planner does.
            Some(_) => {
                spec.load(Path::new("."))
                    .map_err(|e| errors::from_error(py, &e))?;
            }
            None => {
                if let Some(r) = &spec.rest {
                    chain
                        .check_positions(r)
                        .map_err(|e| arm_error(py, "rest", &e))?;
                }
                if let Some(s) = &spec.start {
                    chain
                        .check_positions(&s.q)
                        .map_err(|e| arm_error(py, "start.q", &e))?;
                    if let Some(qd) = &s.qd {
                        chain
                            .check_velocities(qd)
                            .map_err(|e| arm_error(py, "start.qd", &e))?;
                    }
                }
            }
        }
        Ok(PyRobot {
            chain,
            spec,
            has_acceleration_limits: accel.is_some(),
        })
    }

    /// Number of moving joints.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The URDF names of the moving joints from the base link to the tip link.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.names()
    }

    /// `"revolute"`, `"continuous"` or `"prismatic"`, per moving joint.
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.chain
            .joints()
            .iter()
            .map(|j| match j.kind() {
                JointKind::Revolute => "revolute",
                JointKind::Continuous => "continuous",
                JointKind::Prismatic => "prismatic",
            })
            .collect()
    }

    /// Lower position limits (rad or m; -inf for continuous joints).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.per_joint(py, |j| j.lower())
    }

    /// Upper position limits (rad or m; +inf for continuous joints).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.per_joint(py, |j| j.upper())
    }

    /// Velocity limits from the URDF (rad/s or m/s).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.per_joint(py, |j| j.velocity_limit())
    }

    /// The acceleration limits given (rad/s² or m/s²), or None.
    #[getter]
    fn acceleration_limits<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.has_acceleration_limits
            .then(|| PyArray1::from_slice(py, &self.spec.acceleration_limits).into_any())
    }

    /// The base link's name.
    #[getter]
    fn base_link(&self) -> &str {
        self.chain.base_link()
    }

    /// The tip link's name.
    #[getter]
    fn tip_link(&self) -> &str {
        self.chain.tip_link()
    }

    /// The base link's pose in the world frame, a 4×4 homogeneous matrix.
    #[getter]
    fn base_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix4(py, &self.chain.base_pose())
    }

    /// Forward kinematics at `q` (one value per moving joint, finite; the position limits
    /// are not checked): a dict of numpy arrays, world frame — `"tip"` the tip link's frame
    /// as a 4×4 homogeneous matrix (rotation columns: the tip's axes), `"tip_position"` (3,)
    /// and `"tip_rotation"` (3, 3) the same split, `"paddle_position"` (3,) the paddle
    /// centre, `"paddle_normal"` (3,) its unit face normal.
    fn fk<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let q = self.joints_vec(py, q, "q")?;
        let pose = self.chain.fk(&q).map_err(|e| arm_error(py, "q", &e))?;
        let d = PyDict::new(py);
        d.set_item("tip", matrix4(py, &pose.tip)?)?;
        d.set_item("tip_position", vec3(py, &pose.tip.p))?;
        let r: Vec<f64> = (0..9).map(|k| pose.tip.r[(k / 3, k % 3)]).collect();
        d.set_item("tip_rotation", PyArray1::from_vec(py, r).reshape([3, 3])?)?;
        d.set_item("paddle_position", vec3(py, &pose.paddle_position))?;
        d.set_item("paddle_normal", vec3(py, &pose.paddle_normal))?;
        Ok(d)
    }

    /// The geometric Jacobian at `q`, a (6, dof) array, world-aligned (Pinocchio's
    /// `LOCAL_WORLD_ALIGNED`): rows 0-2 the linear velocity of `point` (`"tip"`, the tip
    /// link's origin, or `"paddle"`, the paddle centre), rows 3-5 the angular velocity, both
    /// along the world axes.
    #[pyo3(signature = (q, point="tip"))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        point: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let at = match point {
            "tip" => JacobianPoint::Tip,
            "paddle" => JacobianPoint::Paddle,
            other => {
                return Err(errors::bad_input(
                    py,
                    format!("point: {other:?}; expected \"tip\" or \"paddle\""),
                ));
            }
        };
        let q = self.joints_vec(py, q, "q")?;
        let jac = self
            .chain
            .jacobian(&q, at)
            .map_err(|e| arm_error(py, "q", &e))?;
        let n = self.chain.dof();
        let mut flat = Vec::with_capacity(6 * n);
        for i in 0..6 {
            for k in 0..n {
                flat.push(jac[(i, k)]);
            }
        }
        Ok(PyArray1::from_vec(py, flat).reshape([6, n])?.into_any())
    }

    /// The paddle centre's velocity (m/s) and the angular velocity (rad/s, world axes) at
    /// `(q, qd)`, as two (3,) arrays.
    fn paddle_twist<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let q = self.joints_vec(py, q, "q")?;
        let qd = self.joints_vec(py, qd, "qd")?;
        let (v, w) = self
            .chain
            .paddle_twist(&q, &qd)
            .map_err(|e| arm_error(py, "q", &e))?;
        Ok((vec3(py, &v), vec3(py, &w)))
    }

    /// The manipulability √det(J_v J_vᵀ) of the paddle centre's linear Jacobian at `q`.
    fn manipulability(&self, py: Python<'_>, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        let q = self.joints_vec(py, q, "q")?;
        self.chain
            .manipulability(&q)
            .map_err(|e| arm_error(py, "q", &e))
    }

    /// The scenario's `"robot"` object for this arm (the `urdf` path absolute), for
    /// `Scenario.from_dict` and `batting batch --robot`; needs `acceleration_limits`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        if !self.has_acceleration_limits {
            return Err(errors::bad_input(
                py,
                "acceleration_limits: not given; the scenario's robot object needs them",
            ));
        }
        let v: Value = serde_json::to_value(&self.spec)
            .map_err(|e| errors::internal(py, format!("robot object: {e}")))?;
        convert::to_py(py, &v)
    }

    fn __repr__(&self) -> String {
        format!(
            "batting.Robot({} → {}, {} moving joints: {})",
            self.chain.base_link(),
            self.chain.tip_link(),
            self.chain.dof(),
            self.names().join(", ")
        )
    }
}

fn load_chain(
    py: Python<'_>,
    path: &Path,
    base_link: &str,
    tip_link: &str,
    base_pose: &Option<api::BasePose>,
    paddle_mount: &Option<api::PaddleMount>,
) -> PyResult<Chain> {
    let meta = std::fs::metadata(path)
        .map_err(|e| errors::bad_input(py, format!("urdf: cannot read {}: {e}", path.display())))?;
    if meta.len() > api::MAX_URDF_BYTES as u64 {
        return Err(errors::bad_input(
            py,
            format!(
                "urdf: {} is {} bytes, more than the {}-byte cap",
                path.display(),
                meta.len(),
                api::MAX_URDF_BYTES
            ),
        ));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| errors::bad_input(py, format!("urdf: cannot read {}: {e}", path.display())))?;
    let mut spec = ChainSpec::new(base_link, tip_link);
    // Finite, a rotation, a non-zero normal: checked by the loader (`LoadError::BadSpec`).
    let v3 = |v: &[f64; 3]| nalgebra::Vector3::new(v[0], v[1], v[2]);
    if let Some(b) = base_pose {
        spec.base_position = v3(&b.position);
        for (i, row) in b.orientation.iter().enumerate() {
            for j in 0..3 {
                spec.base_orientation[(i, j)] = row[j];
            }
        }
    }
    if let Some(m) = paddle_mount {
        spec.paddle_centre = v3(&m.position);
        spec.paddle_normal = v3(&m.normal);
    }
    Chain::from_urdf(&text, &spec).map_err(|e| match e {
        api::LoadError::BadSpec { field, what } => {
            errors::bad_input(py, format!("{field}: {what}"))
        }
        e => errors::bad_input(
            py,
            format!("urdf: {} ({})", e, path.display()).replace('\n', " "),
        ),
    })
}
