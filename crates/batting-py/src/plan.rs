//! `Scenario`, `plan`, `Plan`, `Trajectory`, `simulate` and `SimulationReport`.

use std::sync::Arc;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

use crate::api::{self, PlanRequest, Scenario};
use crate::convert;
use crate::errors;

/// The largest scenario file or text accepted, bytes (the CLI's bound).
const MAX_INPUT_BYTES: usize = 1 << 20;

/// A planning scenario, validated.
///
/// ``Scenario(mapping)`` builds it from a dict with the fields of the scenario file (the
/// CLI's JSON/TOML schema: ``ball``, ``impact``, ``target``, and optionally ``paddle``,
/// ``contact``, ``method``, ``parameters``, ``paddle_limits``); ``Scenario(ball=...,
/// impact=..., target=...)`` takes the same fields as keyword arguments. Every field is
/// checked as the CLI checks it: a wrong type, a missing or unknown field, NaN or ∞, or a
/// value out of range raises :class:`batting.BadInput` naming the field. Units SI, the
/// paper's world frame (table top z = 0, x along the table from our end, net at
/// x = 1.37 m), times in s on the scenario's clock.
#[pyclass(module = "batting", name = "Scenario", frozen)]
pub struct PyScenario {
    pub(crate) scenario: Scenario,
    pub(crate) request: PlanRequest,
}

impl PyScenario {
    fn validated(py: Python<'_>, scenario: Scenario) -> PyResult<Self> {
        let request = api::to_request(&scenario).map_err(|e| errors::from_error(py, &e))?;
        Ok(Self { scenario, request })
    }

    /// From any Python value (a dict, or a mapping of the scenario's fields).
    pub(crate) fn from_py(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !obj.is_instance_of::<PyDict>() {
            return Err(errors::bad_input(
                py,
                format!(
                    "scenario: expected a dict of the scenario's fields or a batting.Scenario, got {}",
                    convert::repr(obj)
                ),
            ));
        }
        let v = convert::to_value(obj)
            .map_err(|b| errors::bad_input(py, format!("scenario: at {}", b.message())))?;
        Self::from_value(py, v)
    }

    pub(crate) fn from_value(py: Python<'_>, v: serde_json::Value) -> PyResult<Self> {
        let s = api::scenario_from_value(v).map_err(|(path, e)| parse_error(py, &path, &e))?;
        Self::validated(py, s)
    }
}

fn parse_error(py: Python<'_>, path: &str, e: &str) -> PyErr {
    if path.is_empty() || path == "." {
        errors::bad_input(py, format!("scenario: {e}"))
    } else {
        errors::bad_input(py, format!("scenario: at {path}: {e}"))
    }
}

fn text_arg(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    let s = obj.cast::<PyString>().map_err(|_| {
        errors::bad_input(
            py,
            format!("{what}: expected a str, got {}", convert::repr(obj)),
        )
    })?;
    let s = s
        .to_cow()
        .map_err(|e| errors::bad_input(py, format!("{what}: not UTF-8 text ({e})")))?;
    if s.len() > MAX_INPUT_BYTES {
        return Err(errors::bad_input(
            py,
            format!("{what}: larger than {MAX_INPUT_BYTES} bytes; a scenario is a few hundred"),
        ));
    }
    Ok(s.into_owned())
}

#[pymethods]
impl PyScenario {
    #[new]
    #[pyo3(signature = (mapping = None, **fields))]
    fn new(
        py: Python<'_>,
        mapping: Option<&Bound<'_, PyAny>>,
        fields: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        match (mapping, fields) {
            (Some(m), None) => Self::from_py(py, m),
            (None, Some(f)) => Self::from_py(py, f.as_any()),
            (Some(_), Some(_)) => Err(errors::bad_input(
                py,
                "scenario: give either a mapping or keyword arguments, not both",
            )),
            (None, None) => Err(errors::bad_input(
                py,
                "scenario: give the scenario's fields (ball, impact, target, ...) as a dict or as keyword arguments",
            )),
        }
    }

    /// Parses a JSON scenario (the CLI's schema); raises ``BadInput`` naming the field.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let t = text_arg(py, text, "scenario")?;
        let s = api::scenario_from_json(&t).map_err(|(p, e)| parse_error(py, &p, &e))?;
        Self::validated(py, s)
    }

    /// Parses a TOML scenario (the same fields); raises ``BadInput`` naming the field.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let t = text_arg(py, text, "scenario")?;
        let s = api::scenario_from_toml(&t).map_err(|(p, e)| parse_error(py, &p, &e))?;
        Self::validated(py, s)
    }

    /// Reads a scenario file: TOML by the extension ``.toml``, JSON by ``.json``,
    /// otherwise by content (as the CLI); at most 1 MiB.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let p: std::path::PathBuf = path
            .call_method0("__fspath__")
            .and_then(|s| s.extract::<String>())
            .or_else(|_| path.extract::<String>())
            .map_err(|_| {
                errors::bad_input(
                    py,
                    format!(
                        "path: expected a str or os.PathLike, got {}",
                        convert::repr(path)
                    ),
                )
            })?
            .into();
        let name = p.display().to_string();
        let bytes = read_bounded(&p).map_err(|e| errors::bad_input(py, format!("{name}: {e}")))?;
        let text = String::from_utf8(bytes)
            .map_err(|e| errors::bad_input(py, format!("{name}: not UTF-8 text ({e})")))?;
        let ext = p
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let is_toml = match ext.as_deref() {
            Some("toml") => true,
            Some("json") => false,
            _ => !text.trim_start().starts_with('{'),
        };
        let parsed = if is_toml {
            api::scenario_from_toml(&text)
        } else {
            api::scenario_from_json(&text)
        };
        let s = parsed.map_err(|(path, e)| {
            if path.is_empty() || path == "." {
                errors::bad_input(py, format!("{name}: {e}"))
            } else {
                errors::bad_input(py, format!("{name}: at {path}: {e}"))
            }
        })?;
        Self::validated(py, s)
    }

    /// The scenario as a dict (the scenario file's fields; absent optional fields left out).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = api::scenario_to_value(&self.scenario)
            .map_err(|e| errors::internal(py, e.to_string()))?;
        convert::to_py(py, &v)
    }

    fn __repr__(&self) -> String {
        format!(
            "batting.Scenario({})",
            api::scenario_summary(&self.scenario)
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let cls = slf.get_type().into_any();
        let d = slf.get().to_dict(py)?;
        PyTuple::new(py, [cls, PyTuple::new(py, [d])?.into_any()])
    }
}

fn read_bounded(p: &std::path::Path) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let f = std::fs::File::open(p).map_err(|e| format!("cannot open: {e}"))?;
    let mut buf = Vec::new();
    f.take(MAX_INPUT_BYTES as u64 + 1)
        .read_to_end(&mut buf)
        .map_err(|e| format!("cannot read: {e}"))?;
    if buf.len() > MAX_INPUT_BYTES {
        return Err(format!(
            "larger than {MAX_INPUT_BYTES} bytes; a scenario is a few hundred"
        ));
    }
    Ok(buf)
}

/// A scenario argument: a `Scenario` (borrowed) or a dict (validated now).
pub(crate) enum ScenarioArg<'py> {
    Borrowed(Bound<'py, PyScenario>),
    Owned(Box<PyScenario>),
}

impl ScenarioArg<'_> {
    pub(crate) fn get(&self) -> &PyScenario {
        match self {
            Self::Borrowed(b) => b.get(),
            Self::Owned(o) => o,
        }
    }
}

pub(crate) fn scenario_arg<'py>(obj: &Bound<'py, PyAny>) -> PyResult<ScenarioArg<'py>> {
    match obj.cast::<PyScenario>() {
        Ok(s) => Ok(ScenarioArg::Borrowed(s.clone())),
        Err(_) => Ok(ScenarioArg::Owned(Box::new(PyScenario::from_py(
            obj.py(),
            obj,
        )?))),
    }
}

/// A planned stroke: the ball at the impact, the paddle there, and the commanded motion.
///
/// Times in s on the scenario's clock, positions m, velocities m/s, spins and angular
/// velocities rad/s (the paddle's in its body frame), orientations as 3×3 rotation
/// matrices (body to world; the third column is the paddle's normal) or unit quaternions
/// ``[w, x, y, z]`` with ``w ≥ 0``. ``to_dict()`` is the CLI's ``plan --json`` object;
/// ``trajectory`` evaluates the commanded motion. Picklable.
#[pyclass(module = "batting", name = "Plan", frozen)]
pub struct PyPlan {
    pub(crate) plan: Arc<api::Plan>,
}

/// A rate argument, Hz (default 1 kHz); `None` given explicitly is refused.
fn rate_arg(py: Python<'_>, r: Option<&Bound<'_, PyAny>>) -> PyResult<f64> {
    match r {
        None => Ok(api::DEFAULT_COMMAND_RATE_HZ),
        Some(r) => convert::scalar(r, "rate_hz").map_err(|b| errors::from_bad(py, &b)),
    }
}

fn arr<'py>(py: Python<'py>, x: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, x).into_any()
}

fn mat<'py>(py: Python<'py>, m: &[[f64; 3]; 3]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat).reshape([3, 3])?.into_any())
}

fn quat(m: &[[f64; 3]; 3]) -> [f64; 4] {
    let r = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_fn(|i, j| m[i][j]));
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&r).into_inner();
    let q = if q.w < 0.0 { -q } else { q };
    [q.w, q.i, q.j, q.k]
}

impl PyPlan {
    pub(crate) fn new(plan: api::Plan) -> Self {
        Self {
            plan: Arc::new(plan),
        }
    }
    fn s(&self) -> api::PlanSummary {
        api::summary(&self.plan)
    }
}

#[pymethods]
impl PyPlan {
    /// Planned impact time t_i, s.
    #[getter]
    fn impact_time(&self) -> f64 {
        api::summary(&self.plan).impact_time
    }
    /// Ball centre at the impact p_B^i, m, shape (3,).
    #[getter]
    fn ball_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arr(py, &self.s().ball[0])
    }
    /// Ball velocity just before the impact v⁻, m/s.
    #[getter]
    fn ball_velocity_before<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arr(py, &self.s().ball[1])
    }
    /// Ball spin before the impact ω⁻, rad/s.
    #[getter]
    fn ball_spin_before<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arr(py, &self.s().ball[2])
    }
    /// Ball velocity just after the impact v⁺, m/s.
    #[getter]
    fn ball_velocity_after<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arr(py, &self.s().ball[3])
    }
    /// Ball spin after the impact ω⁺, rad/s.
    #[getter]
    fn ball_spin_after<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arr(py, &self.s().ball[4])
    }
    /// Paddle centre at the impact p_P^i, m.
    #[getter]
    fn paddle_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arr(py, &self.s().paddle_position)
    }
    /// Paddle orientation at the impact R_P^i, a 3×3 rotation matrix (body to world).
    #[getter]
    fn paddle_orientation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        mat(py, &self.s().paddle_orientation)
    }
    /// The same orientation as a unit quaternion [w, x, y, z], w ≥ 0.
    #[getter]
    fn paddle_quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arr(py, &quat(&self.s().paddle_orientation))
    }
    /// Paddle velocity at the impact v_P^i, m/s (world frame).
    #[getter]
    fn paddle_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arr(py, &self.s().paddle_velocity)
    }
    /// Paddle angular velocity at the impact, rad/s (body frame; the stroke holds the
    /// orientation through the impact, so zero).
    #[getter]
    fn paddle_angular_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arr(py, &self.s().paddle_angular_velocity)
    }
    /// The arc's cost parts, eq. (12): ``{"rotational": ∫|ω̇|² dt [rad²/s³],
    /// "translational": ∫|p̈|² dt [m²/s³]}``.
    #[getter]
    fn cost<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (r, t) = self.s().cost;
        let d = PyDict::new(py);
        d.set_item("rotational", r)?;
        d.set_item("translational", t)?;
        Ok(d)
    }
    /// Which solver produced the rotational arc: "closed-form", "shooting" or "collocation".
    #[getter]
    fn solver(&self) -> &'static str {
        self.s().solver
    }
    /// Wall-clock time of each stage of this plan, µs: ``forward``, ``backward``,
    /// ``reset_inverse``, ``trajectory``, ``total`` (the CLI's ``timing_us``).
    #[getter]
    fn timing_us<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = self.s().timing_us;
        let d = PyDict::new(py);
        for (k, v) in [
            "forward",
            "backward",
            "reset_inverse",
            "trajectory",
            "total",
        ]
        .iter()
        .zip(t)
        {
            d.set_item(*k, v)?;
        }
        Ok(d)
    }
    /// The plan's predictions of itself: ``landing_position`` (m), ``landing_time`` (s),
    /// ``net_clearance`` (m, None if it never crosses the net plane),
    /// ``lands_on_opponent_court``, ``early_contact_clearance`` (m, None if not computed).
    #[getter]
    fn checks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (lp, lt, net, court, early) = api::checks(&self.plan);
        let d = PyDict::new(py);
        d.set_item("landing_position", arr(py, &lp))?;
        d.set_item("landing_time", lt)?;
        d.set_item("net_clearance", net)?;
        d.set_item("lands_on_opponent_court", court)?;
        d.set_item("early_contact_clearance", early)?;
        Ok(d)
    }
    /// The whole commanded paddle motion (arc, constant velocity through the impact,
    /// decay): ``.at(t)`` and ``.sample(rate_hz)``.
    #[getter]
    fn trajectory(&self) -> PyTrajectory {
        PyTrajectory {
            plan: Arc::clone(&self.plan),
        }
    }

    /// The CLI's ``plan --json`` object: impact, paddle, trajectory (101 samples of the
    /// arc), command (samples at ``rate_hz`` Hz from t = 0 to t_i + δ + 0.1 s), checks, and
    /// ``timing_us`` unless ``timing=False`` (then equal to ``plan --json --no-timing``).
    /// Samples the command now (a plan call does not).
    #[pyo3(signature = (rate_hz = None, timing = None))]
    fn to_dict<'py>(
        &self,
        py: Python<'py>,
        rate_hz: Option<&Bound<'py, PyAny>>,
        timing: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rate = rate_arg(py, rate_hz)?;
        let timing = match timing {
            None => true,
            Some(t) => t
                .cast::<pyo3::types::PyBool>()
                .map_err(|_| {
                    errors::bad_input(
                        py,
                        format!("timing: expected a bool, got {}", convert::repr(t)),
                    )
                })?
                .is_true(),
        };
        let s = self.s();
        if s.arc.0 != 0.0 {
            return Err(errors::bad_input(
                py,
                format!(
                    "to_dict: this plan's motion starts at t = {} s (a replan); the plan output \
                     format samples the command from t = 0 — use trajectory.sample()",
                    s.arc.0
                ),
            ));
        }
        let n = rate * s.command_end;
        if n > api::MAX_COMMAND_SAMPLES as f64 {
            return Err(errors::bad_input(
                py,
                format!(
                    "rate_hz: {rate} Hz over the {:.3} s command gives {n:.0} samples; at most {} are rendered",
                    s.command_end,
                    api::MAX_COMMAND_SAMPLES
                ),
            ));
        }
        let plan = Arc::clone(&self.plan);
        let v = py
            .detach(move || api::plan_output(&plan, rate, timing))
            .map_err(|e| errors::from_error(py, &e))?;
        convert::to_py(py, &v)
    }

    fn __repr__(&self) -> String {
        let s = self.s();
        let p = s.ball[0];
        let v = s.paddle_velocity;
        format!(
            "batting.Plan(impact at t = {:.4} s, ball at ({:.3}, {:.3}, {:.3}) m, paddle speed {:.3} m/s, cost rotational {:.4e} rad²/s³ translational {:.4e} m²/s³, solver {})",
            s.impact_time,
            p[0],
            p[1],
            p[2],
            (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(),
            s.cost.0,
            s.cost.1,
            s.solver
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = api::plan_state(&self.plan).map_err(|m| errors::bad_input(py, m))?;
        let state = serde_json::to_value(state).map_err(|e| errors::internal(py, e.to_string()))?;
        let f = py.import("batting")?.getattr("_restore_plan")?;
        PyTuple::new(
            py,
            [
                f,
                PyTuple::new(py, [convert::to_py(py, &state)?])?.into_any(),
            ],
        )
    }
}

/// Rebuilds a plan from its pickled state (``Plan.__reduce__``).
#[pyfunction]
pub fn _plan_from_state(py: Python<'_>, state: &Bound<'_, PyAny>) -> PyResult<PyPlan> {
    let v = convert::to_value(state).map_err(|b| errors::from_bad(py, &b))?;
    let s: api::PlanState =
        serde_json::from_value(v).map_err(|e| errors::bad_input(py, format!("plan state: {e}")))?;
    Ok(PyPlan::new(api::plan_from_state(&s)))
}

/// The commanded paddle motion of a plan: the optimal arc over [t_a, t_i − ε], the
/// constant velocity through the impact until t_i + δ, then the exponential decay.
#[pyclass(module = "batting", name = "Trajectory", frozen)]
pub struct PyTrajectory {
    plan: Arc<api::Plan>,
}

const KEYS: [&str; 7] = [
    "position",
    "velocity",
    "acceleration",
    "orientation",
    "quaternion",
    "angular_velocity",
    "angular_acceleration",
];

#[pymethods]
impl PyTrajectory {
    /// Start of the commanded motion (the arc's start), s.
    #[getter]
    fn start_time(&self) -> f64 {
        api::summary(&self.plan).arc.0
    }
    /// End of the optimal arc, t_i − ε, s.
    #[getter]
    fn arc_end(&self) -> f64 {
        api::summary(&self.plan).arc.1
    }
    /// The planned impact time t_i, s.
    #[getter]
    fn impact_time(&self) -> f64 {
        api::summary(&self.plan).impact_time
    }
    /// End of the sampled command, t_i + δ + 0.1 s (later times are defined: the paddle
    /// comes to rest).
    #[getter]
    fn end_time(&self) -> f64 {
        api::summary(&self.plan).command_end
    }

    /// The commanded state at ``t`` (s, ≥ ``start_time``): a dict of numpy arrays
    /// ``t`` [s], ``position`` (3,) [m], ``velocity`` (3,) [m/s, world],
    /// ``acceleration`` (3,) [m/s², world], ``orientation`` (3, 3), ``quaternion`` (4,)
    /// [w, x, y, z], ``angular_velocity`` (3,) [rad/s, body], ``angular_acceleration``
    /// (3,) [rad/s², body].
    fn at<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let t = convert::scalar(t, "t").map_err(|b| errors::from_bad(py, &b))?;
        let p = api::eval(&self.plan, t).map_err(|e| errors::from_error(py, &e))?;
        let d = PyDict::new(py);
        d.set_item("t", t)?;
        d.set_item(KEYS[0], arr(py, &p.position))?;
        d.set_item(KEYS[1], arr(py, &p.velocity))?;
        d.set_item(KEYS[2], arr(py, &p.acceleration))?;
        d.set_item(KEYS[3], mat(py, &p.orientation)?)?;
        d.set_item(KEYS[4], arr(py, &p.quaternion))?;
        d.set_item(KEYS[5], arr(py, &p.angular_velocity))?;
        d.set_item(KEYS[6], arr(py, &p.angular_acceleration))?;
        Ok(d)
    }

    /// The commanded motion sampled at ``rate_hz`` (Hz, in (0, 1e6]) on the CLI's grid
    /// t = k / rate_hz from the motion's start to ``end_time`` (for a plan from t = 0 the
    /// CLI's ``command.samples``): a dict of numpy arrays ``t`` (n,), ``position``,
    /// ``velocity``, ``acceleration``, ``angular_velocity``, ``angular_acceleration``
    /// (n, 3), ``orientation`` (n, 3, 3), ``quaternion`` (n, 4); units as in ``at``.
    #[pyo3(signature = (rate_hz = None))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        rate_hz: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let rate = rate_arg(py, rate_hz)?;
        if !(rate > 0.0 && rate <= 1e6) {
            return Err(errors::bad_input(
                py,
                format!("rate_hz: {rate} Hz must lie in (0, 1e6]"),
            ));
        }
        let s = api::summary(&self.plan);
        let dt = 1.0 / rate;
        let last = (s.command_end / dt).floor();
        let mut first = (s.arc.0 / dt).ceil();
        while first * dt < s.arc.0 {
            first += 1.0;
        }
        let count = last - first + 1.0;
        if count.is_nan() || count >= api::MAX_COMMAND_SAMPLES as f64 {
            return Err(errors::bad_input(
                py,
                format!(
                    "rate_hz: {rate} Hz over the {:.3} s command gives {count:.0} samples; at most {} are sampled",
                    s.command_end - s.arc.0,
                    api::MAX_COMMAND_SAMPLES
                ),
            ));
        }
        let (k0, n) = (first as usize, count.max(0.0) as usize);
        let plan = Arc::clone(&self.plan);
        let sampled = py.detach(move || -> Result<[Vec<f64>; 8], api::Error> {
            let mut out: [Vec<f64>; 8] = [
                Vec::with_capacity(n),
                Vec::with_capacity(3 * n),
                Vec::with_capacity(3 * n),
                Vec::with_capacity(3 * n),
                Vec::with_capacity(9 * n),
                Vec::with_capacity(4 * n),
                Vec::with_capacity(3 * n),
                Vec::with_capacity(3 * n),
            ];
            for k in k0..k0 + n {
                let t = k as f64 * dt;
                let p = api::eval(&plan, t)?;
                out[0].push(t);
                out[1].extend_from_slice(&p.position);
                out[2].extend_from_slice(&p.velocity);
                out[3].extend_from_slice(&p.acceleration);
                out[4].extend(p.orientation.iter().flatten());
                out[5].extend_from_slice(&p.quaternion);
                out[6].extend_from_slice(&p.angular_velocity);
                out[7].extend_from_slice(&p.angular_acceleration);
            }
            Ok(out)
        });
        let [t, p, v, a, r, q, w, wd] = sampled.map_err(|e| errors::from_error(py, &e))?;
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, t))?;
        let three = |x: Vec<f64>| PyArray1::from_vec(py, x).reshape([n, 3]);
        d.set_item(KEYS[0], three(p)?)?;
        d.set_item(KEYS[1], three(v)?)?;
        d.set_item(KEYS[2], three(a)?)?;
        d.set_item(KEYS[3], PyArray1::from_vec(py, r).reshape([n, 3, 3])?)?;
        d.set_item(KEYS[4], PyArray1::from_vec(py, q).reshape([n, 4])?)?;
        d.set_item(KEYS[5], three(w)?)?;
        d.set_item(KEYS[6], three(wd)?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let s = api::summary(&self.plan);
        format!(
            "batting.Trajectory(arc [{:.4}, {:.4}] s, impact at {:.4} s, command to {:.4} s)",
            s.arc.0, s.arc.1, s.impact_time, s.command_end
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = api::plan_state(&self.plan).map_err(|m| errors::bad_input(py, m))?;
        let state = serde_json::to_value(state).map_err(|e| errors::internal(py, e.to_string()))?;
        let f = py.import("batting")?.getattr("_restore_trajectory")?;
        PyTuple::new(
            py,
            [
                f,
                PyTuple::new(py, [convert::to_py(py, &state)?])?.into_any(),
            ],
        )
    }
}

/// Plans the stroke of ``scenario`` (a :class:`Scenario` or a dict of its fields): the
/// forward solution to the impact (eq. 7), the backward solution to the target (eq. 8),
/// the reset-map inverse (eqs. 9–10) and the paddle's minimum-acceleration trajectory on
/// SE(3) (eqs. 12–16), with the plan's checks (predicted return, no early contact).
/// Releases the GIL while planning. The command is not sampled here (see
/// ``Plan.to_dict`` and ``Plan.trajectory.sample``).
///
/// Raises :class:`BadInput` for a malformed scenario and :class:`NoPlan` (with
/// ``.reason``) when the scenario has no plan.
#[pyfunction]
pub fn plan(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<PyPlan> {
    let s = scenario_arg(scenario)?;
    let req = &s.get().request;
    let p = py
        .detach(|| api::plan(req))
        .map_err(|e| errors::from_error(py, &e))?;
    Ok(PyPlan::new(p))
}

/// Plans ``scenario`` (unless ``plan`` is given) and flies the ball against the commanded
/// paddle motion: the paper's measures (Sec. 6.1) in a :class:`SimulationReport`.
/// Releases the GIL.
#[pyfunction]
#[pyo3(signature = (scenario, plan = None))]
pub fn simulate(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    plan: Option<&Bound<'_, PyAny>>,
) -> PyResult<PySimulationReport> {
    let s = scenario_arg(scenario)?;
    let req = &s.get().request;
    let given = match plan {
        None => None,
        Some(p) => Some(
            p.cast::<PyPlan>()
                .map_err(|_| {
                    errors::bad_input(
                        py,
                        format!(
                            "plan: expected a batting.Plan or None, got {}",
                            convert::repr(p)
                        ),
                    )
                })?
                .get()
                .plan
                .clone(),
        ),
    };
    let v = py
        .detach(|| -> Result<serde_json::Value, api::Error> {
            match given {
                Some(p) => api::simulate(req, &p),
                None => api::simulate(req, &api::plan(req)?),
            }
        })
        .map_err(|e| errors::from_error(py, &e))?;
    Ok(PySimulationReport { out: v })
}

/// The closed-loop simulation of a plan: the ball (full aerodynamic model, eqs. 1–3)
/// against the commanded paddle disc, the rebound (eqs. 4–5) where they meet. Fields as
/// the CLI's ``simulate --json`` (``to_dict()``): ``outcome`` ("returned" or "miss"),
/// ``impact_time_error`` Δt_i = planned − actual [s], ``impact_position_error`` Δp_i [m],
/// ``landing_time_error`` Δt_d = wanted − actual [s], ``landing_position_error`` Δp_d [m],
/// ``cleared_net``, ``landed_on_opponent_court``, ``contact_time`` [s], ``landing_time``
/// [s], ``landing_position`` [m] (None on a miss). Picklable.
#[pyclass(module = "batting", name = "SimulationReport", frozen)]
pub struct PySimulationReport {
    out: serde_json::Value,
}

impl PySimulationReport {
    fn field<'py>(&self, py: Python<'py>, k: &str) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, self.out.get(k).unwrap_or(&serde_json::Value::Null))
    }
}

#[pymethods]
impl PySimulationReport {
    /// "returned" or "miss".
    #[getter]
    fn outcome<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "outcome")
    }
    /// Δt_i = planned − actual impact time, s (None on a miss).
    #[getter]
    fn impact_time_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "impact_time_error")
    }
    /// Δp_i = |planned − actual ball position at the impact|, m.
    #[getter]
    fn impact_position_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "impact_position_error")
    }
    /// Δt_d = wanted − actual landing time, s.
    #[getter]
    fn landing_time_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "landing_time_error")
    }
    /// Δp_d = |actual − wanted landing point|, m.
    #[getter]
    fn landing_position_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "landing_position_error")
    }
    /// Whether the returned ball cleared the net.
    #[getter]
    fn cleared_net<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "cleared_net")
    }
    /// Whether it landed on the opponent's court.
    #[getter]
    fn landed_on_opponent_court<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "landed_on_opponent_court")
    }
    /// Actual contact time, s (None on a miss).
    #[getter]
    fn contact_time<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "contact_time")
    }
    /// Actual landing time, s.
    #[getter]
    fn landing_time<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "landing_time")
    }
    /// Actual landing point, m, shape (3,) (None on a miss).
    #[getter]
    fn landing_position<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match self.out.get("landing_position").and_then(|v| v.as_array()) {
            Some(a) => {
                let x: Vec<f64> = a.iter().filter_map(serde_json::Value::as_f64).collect();
                Ok(arr(py, &x))
            }
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// The CLI's ``simulate --json`` object.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.out)
    }

    fn __repr__(&self) -> String {
        let f = |k: &str| {
            self.out
                .get(k)
                .and_then(serde_json::Value::as_f64)
                .map_or_else(|| "n/a".to_owned(), |x| format!("{x:.3e}"))
        };
        format!(
            "batting.SimulationReport(outcome {}, Δt_i {} s, Δp_i {} m, Δt_d {} s, Δp_d {} m)",
            self.out
                .get("outcome")
                .and_then(|v| v.as_str())
                .unwrap_or("?"),
            f("impact_time_error"),
            f("impact_position_error"),
            f("landing_time_error"),
            f("landing_position_error")
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let f = py.import("batting")?.getattr("_restore_report")?;
        PyTuple::new(
            py,
            [
                f,
                PyTuple::new(py, [convert::to_py(py, &self.out)?])?.into_any(),
            ],
        )
    }
}

/// Rebuilds a simulation report from its pickled dict.
#[pyfunction]
pub fn _report_from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<PySimulationReport> {
    let v = convert::to_value(d).map_err(|b| errors::from_bad(py, &b))?;
    let out = api::simulation_from_value(v)
        .map_err(|e| errors::bad_input(py, format!("simulation report: {e}")))?;
    Ok(PySimulationReport { out })
}
