//! `Replanner`, `fit_track`, `batch`, `robustness`, `robustness_trials` and
//! `robustness_report`.

use std::sync::{Arc, Mutex};

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use rayon::prelude::*;
use serde_json::{Value, json};

use crate::api;
use crate::convert;
use crate::errors;
use crate::plan::{PyPlan, PyScenario, scenario_arg};

fn bad(py: Python<'_>) -> impl Fn(convert::Bad) -> PyErr + '_ {
    move |b| errors::from_bad(py, &b)
}

/// Runs `work` on a pool of `threads` workers (`None`: rayon's global pool, one per core).
fn on_pool<T: Send>(threads: Option<usize>, work: impl FnOnce() -> T + Send) -> Result<T, String> {
    match threads {
        None => Ok(work()),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|p| p.install(work))
            .map_err(|e| format!("starting {n} worker threads: {e}")),
    }
}

fn threads_arg(py: Python<'_>, t: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    match t {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => {
            let n = convert::count(o, "threads").map_err(bad(py))?;
            if !(1..=1024).contains(&n) {
                return Err(errors::bad_input(
                    py,
                    format!("threads: {n} must lie in 1..=1024"),
                ));
            }
            Ok(Some(n as usize))
        }
    }
}

fn opt_scalar(py: Python<'_>, o: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<f64>> {
    match o {
        None => Ok(None),
        Some(x) if x.is_none() => Ok(None),
        Some(x) => convert::scalar(x, name).map(Some).map_err(bad(py)),
    }
}

// ---------------------------------------------------------------- Replanner

/// A replanning control loop: ``plan()`` makes the first plan of the scenario, then each
/// ``replan(t_now, ball_estimate)`` replans from the state the previous plan commands at
/// ``t_now`` (s, on the first plan's clock): position, velocity, orientation and angular
/// velocity are continuous there to 1e-12 (accelerations jump), as the Rust
/// ``Replanner`` guarantees. ``ball_estimate`` is ``None`` (the scenario's ball) or
/// ``(t, position, velocity, spin)`` — the ball's state at ``t`` (s; m, m/s, rad/s) as an
/// estimator hands it over (a dict with these keys works too). Keeps the scratch storage
/// between calls; warm-starts every layer. Safe to share between threads (calls are
/// serialised); releases the GIL while planning.
#[pyclass(module = "batting", name = "Replanner", frozen)]
pub struct PyReplanner {
    scenario: Py<PyScenario>,
    state: Mutex<(api::Replanner, Option<Arc<api::Plan>>)>,
}

fn estimate_arg(py: Python<'_>, e: Option<&Bound<'_, PyAny>>) -> PyResult<Option<api::Estimate>> {
    let Some(e) = e else { return Ok(None) };
    if e.is_none() {
        return Ok(None);
    }
    let parts: Vec<Bound<'_, PyAny>> = if let Ok(d) = e.cast::<PyDict>() {
        let mut v = Vec::new();
        for k in ["t", "position", "velocity", "spin"] {
            v.push(d.get_item(k)?.ok_or_else(|| {
                errors::bad_input(
                    py,
                    format!("ball_estimate: missing key {k:?} (give t, position, velocity, spin)"),
                )
            })?);
        }
        if d.len() != 4 {
            return Err(errors::bad_input(
                py,
                "ball_estimate: unknown keys (give exactly t, position, velocity, spin)",
            ));
        }
        v
    } else if e.is_instance_of::<PyTuple>() || e.is_instance_of::<PyList>() {
        let v: Vec<Bound<'_, PyAny>> = e.try_iter()?.collect::<PyResult<_>>()?;
        if v.len() != 4 {
            return Err(errors::bad_input(
                py,
                format!(
                    "ball_estimate: {} items; expected (t, position, velocity, spin)",
                    v.len()
                ),
            ));
        }
        v
    } else {
        return Err(errors::bad_input(
            py,
            format!(
                "ball_estimate: expected None, (t, position, velocity, spin) or a dict, got {}",
                convert::repr(e)
            ),
        ));
    };
    Ok(Some((
        convert::scalar(&parts[0], "ball_estimate.t").map_err(bad(py))?,
        convert::triple(&parts[1], "ball_estimate.position").map_err(bad(py))?,
        convert::triple(&parts[2], "ball_estimate.velocity").map_err(bad(py))?,
        convert::triple(&parts[3], "ball_estimate.spin").map_err(bad(py))?,
    )))
}

#[pymethods]
impl PyReplanner {
    #[new]
    fn new(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = match scenario.cast::<PyScenario>() {
            Ok(s) => s.clone().unbind(),
            Err(_) => Py::new(py, PyScenario::from_py(py, scenario)?)?,
        };
        Ok(Self {
            scenario: s,
            state: Mutex::new((api::Replanner::new(), None)),
        })
    }

    /// The scenario.
    #[getter]
    fn scenario(&self, py: Python<'_>) -> Py<PyScenario> {
        self.scenario.clone_ref(py)
    }

    /// The last plan made (None before ``plan()``).
    #[getter]
    fn previous(&self, py: Python<'_>) -> PyResult<Option<PyPlan>> {
        let g = self
            .state
            .lock()
            .map_err(|_| errors::internal(py, "replanner lock poisoned"))?;
        Ok(g.1.as_ref().map(|p| PyPlan {
            plan: Arc::clone(p),
        }))
    }

    /// The first plan (cold, from the scenario at t = 0); becomes the previous plan.
    fn plan(&self, py: Python<'_>) -> PyResult<PyPlan> {
        let req = &self.scenario.get().request;
        let state = &self.state;
        let r = py.detach(|| -> Result<Result<Arc<api::Plan>, api::Error>, ()> {
            let mut g = state.lock().map_err(|_| ())?;
            let p = api::plan(req).map(Arc::new);
            if let Ok(p) = &p {
                g.1 = Some(Arc::clone(p));
            }
            Ok(p)
        });
        let p = r
            .map_err(|()| errors::internal(py, "replanner lock poisoned"))?
            .map_err(|e| errors::from_error(py, &e))?;
        Ok(PyPlan { plan: p })
    }

    /// Replans at ``t_now`` (s; inside the previous plan's arc, before the new t_i − ε)
    /// with the ball ``ball_estimate`` (see the class); becomes the previous plan.
    #[pyo3(signature = (t_now, ball_estimate = None))]
    fn replan(
        &self,
        py: Python<'_>,
        t_now: &Bound<'_, PyAny>,
        ball_estimate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyPlan> {
        let t_now = convert::scalar(t_now, "t_now").map_err(bad(py))?;
        let est = estimate_arg(py, ball_estimate)?;
        let req = &self.scenario.get().request;
        let state = &self.state;
        let r = py.detach(
            || -> Result<Result<Arc<api::Plan>, api::Error>, &'static str> {
                let mut g = state.lock().map_err(|_| "replanner lock poisoned")?;
                let (replanner, previous) = &mut *g;
                let Some(prev) = previous.clone() else {
                    return Err("call plan() before replan()");
                };
                let p = api::replan(replanner, &prev, t_now, req, est).map(Arc::new);
                if let Ok(p) = &p {
                    *previous = Some(Arc::clone(p));
                }
                Ok(p)
            },
        );
        let p = r
            .map_err(|m| {
                if m.starts_with("call") {
                    errors::bad_input(py, format!("replan: {m}"))
                } else {
                    errors::internal(py, m)
                }
            })?
            .map_err(|e| errors::from_error(py, &e))?;
        Ok(PyPlan { plan: p })
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let last = self
            .state
            .lock()
            .ok()
            .and_then(|g| {
                g.1.as_ref()
                    .map(|p| format!("last impact at t = {:.4} s", api::summary(p).impact_time))
            })
            .unwrap_or_else(|| "no plan yet".into());
        format!(
            "batting.Replanner({}; {last})",
            self.scenario.get().__repr_inner(py)
        )
    }
}

impl PyScenario {
    fn __repr_inner(&self, _py: Python<'_>) -> String {
        api::scenario_summary(&self.scenario)
    }
}

/// The replanning tolerance on the command's continuity at ``t_now`` (m, m/s, rad, rad/s).
#[pyfunction]
pub fn continuity_tolerance() -> f64 {
    api::continuity_tolerance()
}

// ---------------------------------------------------------------- fit_track

/// The forward solution over a track (eq. 7): the ball's position and velocity at the
/// last measurement fitted by least squares to timestamped measurements, with known spin,
/// and, if ``impact_time`` is given, flown forward to it with the covariance carried.
///
/// Arguments: ``t`` (n,) [s, strictly increasing], ``positions`` (n, 3) [m], ``spin`` (3,)
/// [rad/s], ``velocities`` (n, 3) [m/s] or None, the noise ``position_sigma`` [m] and
/// ``velocity_sigma`` [m/s], ``parameters`` (overrides of the model's keys, as in a
/// scenario). Returns a dict: ``time`` [s], ``position`` [m], ``velocity`` [m/s],
/// ``spin``, ``covariance`` (6, 6) of (p, v) [m², m²/s, m²/s²], ``position_rms`` [m],
/// ``velocity_rms`` [m/s or None], ``chi_squared``, ``iterations``, and ``impact``
/// (``time``, ``position``, ``velocity``, ``covariance``) or None. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (t, positions, spin, velocities = None, position_sigma = None, velocity_sigma = None, impact_time = None, parameters = None))]
pub fn fit_track<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    positions: &Bound<'py, PyAny>,
    spin: &Bound<'py, PyAny>,
    velocities: Option<&Bound<'py, PyAny>>,
    position_sigma: Option<&Bound<'py, PyAny>>,
    velocity_sigma: Option<&Bound<'py, PyAny>>,
    impact_time: Option<&Bound<'py, PyAny>>,
    parameters: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let max = api::MAX_TRACK_LEN;
    let times = convert::vector(t, "t", max).map_err(bad(py))?;
    let pos = convert::rows3(positions, "positions", max).map_err(bad(py))?;
    if times.is_empty() || pos.len() != times.len() {
        return Err(errors::bad_input(
            py,
            format!(
                "positions: {} rows for {} times (give one row per time, at least one)",
                pos.len(),
                times.len()
            ),
        ));
    }
    let vel = match velocities {
        Some(v) if !v.is_none() => {
            let v = convert::rows3(v, "velocities", max).map_err(bad(py))?;
            if v.len() != times.len() {
                return Err(errors::bad_input(
                    py,
                    format!("velocities: {} rows for {} times", v.len(), times.len()),
                ));
            }
            Some(v)
        }
        _ => None,
    };
    let spin = convert::triple(spin, "spin").map_err(bad(py))?;
    let sig = (
        opt_scalar(py, position_sigma, "position_sigma")?.unwrap_or(api::DEFAULT_TRACK_SIGMAS.0),
        opt_scalar(py, velocity_sigma, "velocity_sigma")?.unwrap_or(api::DEFAULT_TRACK_SIGMAS.1),
    );
    let ti = opt_scalar(py, impact_time, "impact_time")?;
    let params_v = match parameters {
        Some(p) if !p.is_none() => Some(
            convert::to_value(p)
                .map_err(|b| errors::bad_input(py, format!("parameters: {}", b.message())))?,
        ),
        _ => None,
    };
    let params = api::ball_parameters(params_v).map_err(|e| errors::from_error(py, &e))?;
    let fit = py
        .detach(|| api::fit_track(&params, &times, &pos, vel.as_deref(), spin, sig, ti))
        .map_err(|e| {
            if api::aero_is_bad_input(&e) {
                errors::bad_input(py, format!("track: {e}"))
            } else {
                errors::from_error(py, &api::Error::Aero(e))
            }
        })?;
    let d = PyDict::new(py);
    let cov = |m: &[[f64; 6]; 6]| -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<f64> = m.iter().flatten().copied().collect();
        Ok(PyArray1::from_vec(py, flat).reshape([6, 6])?.into_any())
    };
    d.set_item("time", fit.time)?;
    d.set_item("position", PyArray1::from_slice(py, &fit.state[0]))?;
    d.set_item("velocity", PyArray1::from_slice(py, &fit.state[1]))?;
    d.set_item("spin", PyArray1::from_slice(py, &fit.state[2]))?;
    d.set_item("covariance", cov(&fit.covariance)?)?;
    d.set_item("position_rms", fit.position_rms)?;
    d.set_item("velocity_rms", fit.velocity_rms)?;
    d.set_item("chi_squared", fit.chi_squared)?;
    d.set_item("iterations", fit.iterations)?;
    match fit.impact {
        None => d.set_item("impact", py.None())?,
        Some((time, s, c)) => {
            let i = PyDict::new(py);
            i.set_item("time", time)?;
            i.set_item("position", PyArray1::from_slice(py, &s[0]))?;
            i.set_item("velocity", PyArray1::from_slice(py, &s[1]))?;
            i.set_item("covariance", cov(&c)?)?;
            d.set_item("impact", i)?;
        }
    }
    Ok(d)
}

// ---------------------------------------------------------------- batch

fn frame_arg(py: Python<'_>, f: &Bound<'_, PyAny>) -> PyResult<api::Frame> {
    match f
        .cast::<PyString>()
        .ok()
        .and_then(|s| s.to_cow().ok().map(|c| c.into_owned()))
        .as_deref()
    {
        Some("ours") => Ok(api::Frame::Ours),
        Some("deepmind") => Ok(api::Frame::DeepMind),
        _ => Err(errors::bad_input(
            py,
            format!(
                "frame: {} must be \"ours\" or \"deepmind\"",
                convert::repr(f)
            ),
        )),
    }
}

/// The balls as the batch file's JSON array: records as given (dicts), or an (n, 9) array
/// of rows (position, velocity, spin) in `frame`.
fn balls_json(py: Python<'_>, balls: &Bound<'_, PyAny>, frame: api::Frame) -> PyResult<String> {
    let v = convert::to_value(balls)
        .map_err(|b| errors::bad_input(py, format!("balls: {}", b.message())))?;
    let Value::Array(items) = v else {
        return Err(errors::bad_input(
            py,
            "balls: expected a list of records (dicts) or an (n, 9) array",
        ));
    };
    if items.len() > api::MAX_RECORDS {
        return Err(errors::bad_input(
            py,
            format!(
                "balls: {} records; at most {} are accepted",
                items.len(),
                api::MAX_RECORDS
            ),
        ));
    }
    let records: Result<Vec<Value>, String> = items
        .into_iter()
        .enumerate()
        .map(|(i, item)| match item {
            Value::Object(_) => Ok(item),
            Value::Array(xs) => {
                if xs.len() != 9 {
                    return Err(format!(
                        "balls[{i}]: {} values; a row is 9 (position, velocity, spin)",
                        xs.len()
                    ));
                }
                Ok(match frame {
                    api::Frame::Ours => json!({
                        "position": [xs[0], xs[1], xs[2]],
                        "velocity": [xs[3], xs[4], xs[5]],
                        "spin": [xs[6], xs[7], xs[8]],
                    }),
                    api::Frame::DeepMind => json!({
                        "pos_x": xs[0], "pos_y": xs[1], "pos_z": xs[2],
                        "vel_x": xs[3], "vel_y": xs[4], "vel_z": xs[5],
                        "w_vel_x": xs[6], "w_vel_y": xs[7], "w_vel_z": xs[8],
                    }),
                })
            }
            other => Err(format!(
                "balls[{i}]: {other} is neither a record nor a row of 9 numbers"
            )),
        })
        .collect();
    let records = records.map_err(|m| errors::bad_input(py, m))?;
    serde_json::to_string(&records).map_err(|e| errors::internal(py, e.to_string()))
}

/// Plans and simulates a stroke for each ball (the CLI's ``batting batch``), on the Rust
/// thread pool (``threads`` workers; default one per core), with the GIL released. The
/// rows other than ``plan_us`` are the same for any thread count.
///
/// ``balls``: a list of records — in ``frame="ours"`` dicts ``{"id" (optional),
/// "position" [m], "velocity" [m/s], "spin" [rad/s]}`` at t = 0 in the paper's frame; in
/// ``frame="deepmind"`` the DeepMind serves records (``pos_x``, ..., ``w_vel_z``) — or an
/// (n, 9) array of rows (position, velocity, spin) in that frame. ``impact``: the
/// scenario's impact object (``{"plane_x": x}``, ``{"plane_x": x, "z_min": z}``,
/// ``{"workspace": {...}}`` or ``{"time": t}``). ``target``: ball-centre position [m]
/// (default the centre of the opponent's court at z = r), ``flight_time`` [s], ``spin``:
/// the wanted post-impact (ω_y, ω_z) [rad/s]. ``paddle``, ``contact``, ``method``,
/// ``parameters``, ``paddle_limits`` as in a scenario. Everything is validated as a
/// scenario is.
///
/// Returns one dict per ball, in input order: ``id``, ``outcome`` ("returned",
/// "unreturnable", "infeasible", "failed"), ``reason``, ``impact`` (the plan's impact:
/// ``time`` [s], ``ball_position`` [m], velocities [m/s], spins [rad/s]) or None,
/// ``landing_error_m``, and ``plan_us`` [µs] unless ``timing=False`` — the CLI's
/// ``batch --json`` lines.
#[pyfunction]
#[pyo3(signature = (balls, *, impact, frame = None, target = None, flight_time = None, spin = None, paddle = None, contact = None, method = None, parameters = None, paddle_limits = None, threads = None, timing = true))]
pub fn batch<'py>(
    py: Python<'py>,
    balls: &Bound<'py, PyAny>,
    impact: &Bound<'py, PyAny>,
    frame: Option<&Bound<'py, PyAny>>,
    target: Option<&Bound<'py, PyAny>>,
    flight_time: Option<&Bound<'py, PyAny>>,
    spin: Option<&Bound<'py, PyAny>>,
    paddle: Option<&Bound<'py, PyAny>>,
    contact: Option<&Bound<'py, PyAny>>,
    method: Option<&Bound<'py, PyAny>>,
    parameters: Option<&Bound<'py, PyAny>>,
    paddle_limits: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
    timing: bool,
) -> PyResult<Bound<'py, PyList>> {
    let frame = match frame {
        Some(f) if !f.is_none() => frame_arg(py, f)?,
        _ => api::Frame::Ours,
    };
    let threads = threads_arg(py, threads)?;
    let conv = |o: &Bound<'py, PyAny>, name: &str| {
        convert::to_value(o).map_err(|b| {
            let path = if b.path.is_empty() {
                name.to_owned()
            } else {
                format!("{name}.{}", b.path)
            };
            errors::bad_input(py, format!("{path}: {}", b.reason))
        })
    };
    let target = match target {
        Some(t) if !t.is_none() => conv(t, "target")?,
        _ => json!(api::default_target(api::ball_radius())),
    };
    let flight_time = match flight_time {
        Some(t) if !t.is_none() => conv(t, "flight_time")?,
        _ => json!(api::DEFAULT_FLIGHT_TIME),
    };
    let (sy, sz) = match spin {
        Some(s) if !s.is_none() => match conv(s, "spin")? {
            Value::Array(a) if a.len() == 2 => (a[0].clone(), a[1].clone()),
            other => {
                return Err(errors::bad_input(
                    py,
                    format!("spin: {other} must be two numbers (ω_y, ω_z) [rad/s]"),
                ));
            }
        },
        _ => (json!(0.0), json!(0.0)),
    };
    // One scenario carries the settings (its ball is replaced by each record's): every
    // argument is validated by the scenario's own rules and named by its field.
    let mut s = json!({
        "ball": {"position": [0.0, 0.0, 0.0], "velocity": [0.0, 0.0, 0.0], "spin": [0.0, 0.0, 0.0]},
        "impact": conv(impact, "impact")?,
        "target": {"position": target, "flight_time": flight_time, "spin": {"y": sy, "z": sz}},
    });
    for (name, o) in [
        ("paddle", paddle),
        ("contact", contact),
        ("method", method),
        ("parameters", parameters),
        ("paddle_limits", paddle_limits),
    ] {
        if let Some(o) = o
            && !o.is_none()
        {
            s[name] = conv(o, name)?;
        }
    }
    let settings = PyScenario::from_value(py, s)?;
    let text = balls_json(py, balls, frame)?;
    let config = api::batch_config(&settings.request);
    let results = py.detach(
        || -> Result<Result<Vec<api::BallResult>, api::Error>, String> {
            let records = match api::parse_balls(&text, frame) {
                Ok(r) => r,
                Err(e) => return Ok(Err(e)),
            };
            on_pool(threads, || {
                records
                    .par_iter()
                    .map(|r| api::run_ball(&config, r))
                    .collect()
            })
            .map(Ok)
        },
    );
    let results = results
        .map_err(|m| errors::internal(py, m))?
        .map_err(|e| errors::bad_input(py, format!("balls: {e}")))?;
    let out = PyList::empty(py);
    for r in &results {
        let v =
            api::ball_result_value(r, timing).map_err(|e| errors::internal(py, e.to_string()))?;
        out.append(convert::to_py(py, &v)?)?;
    }
    Ok(out)
}

// ---------------------------------------------------------------- robustness

struct SigmaArgs<'a, 'py> {
    position: Option<&'a Bound<'py, PyAny>>,
    velocity: Option<&'a Bound<'py, PyAny>>,
    spin_relative: Option<&'a Bound<'py, PyAny>>,
    spin: Option<&'a Bound<'py, PyAny>>,
    model: Option<&'a Bound<'py, PyAny>>,
    drag: Option<&'a Bound<'py, PyAny>>,
    lift: Option<&'a Bound<'py, PyAny>>,
    restitution: Option<&'a Bound<'py, PyAny>>,
}

impl SigmaArgs<'_, '_> {
    fn sigmas(&self, py: Python<'_>, req: &api::PlanRequest) -> PyResult<api::Sigmas> {
        let (p, v, w) = api::DEFAULT_SIGMAS;
        api::sigmas(
            req,
            opt_scalar(py, self.position, "sigma_position")?.unwrap_or(p),
            opt_scalar(py, self.velocity, "sigma_velocity")?.unwrap_or(v),
            opt_scalar(py, self.spin_relative, "sigma_spin_relative")?.unwrap_or(w),
            opt_scalar(py, self.spin, "sigma_spin")?,
            opt_scalar(py, self.model, "sigma_model")?,
            opt_scalar(py, self.drag, "sigma_drag")?,
            opt_scalar(py, self.lift, "sigma_lift")?,
            opt_scalar(py, self.restitution, "sigma_restitution")?,
        )
        .map_err(|e| errors::from_error(py, &e))
    }
}

fn seed_arg(py: Python<'_>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<u64> {
    match seed {
        None => Ok(1),
        Some(s) => convert::count(s, "seed").map_err(bad(py)),
    }
}

fn trials_arg(py: Python<'_>, t: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    let n = convert::count(t, name).map_err(bad(py))?;
    if !(1..=api::MAX_TRIALS as u64).contains(&n) {
        return Err(errors::bad_input(
            py,
            format!("{name}: {n} must lie in 1..={}", api::MAX_TRIALS),
        ));
    }
    Ok(n as usize)
}

/// The Monte Carlo robustness study (the CLI's ``batting robustness``): ``trials`` trials
/// of each planner variant (methods full and liu × contact models radius-aware and
/// paper) perturb what the planner is told — the ball's position (σ ``sigma_position``
/// [m] per component), velocity (``sigma_velocity`` [m/s]) and spin (``sigma_spin``
/// [rad/s], or ``sigma_spin_relative`` × |ω|), and optionally drag, lift and restitution
/// (relative σs; ``sigma_model`` sets all three) — plan from that belief and simulate the
/// true ball. Trial k's draws depend only on ``seed`` and k. Runs on the Rust thread pool
/// (``threads``) with the GIL released; the result is the same for any thread count.
///
/// Returns the CLI's ``robustness --json --no-timing`` object: ``format_version``,
/// ``trials``, ``seed``, ``sigmas``, and ``rows`` (one per variant: ``method``,
/// ``contact``, ``nominal_landing_error_m``, ``landing_error_m`` {median, p90, p99} [m],
/// ``within_5cm``, ``within_10cm``, ``cleared_net_and_on_court``, ``returned``,
/// ``missed``, ``failed``).
#[pyfunction]
#[pyo3(signature = (scenario, *, trials = None, seed = None, sigma_position = None, sigma_velocity = None, sigma_spin_relative = None, sigma_spin = None, sigma_model = None, sigma_drag = None, sigma_lift = None, sigma_restitution = None, threads = None))]
pub fn robustness<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    trials: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    sigma_position: Option<&Bound<'py, PyAny>>,
    sigma_velocity: Option<&Bound<'py, PyAny>>,
    sigma_spin_relative: Option<&Bound<'py, PyAny>>,
    sigma_spin: Option<&Bound<'py, PyAny>>,
    sigma_model: Option<&Bound<'py, PyAny>>,
    sigma_drag: Option<&Bound<'py, PyAny>>,
    sigma_lift: Option<&Bound<'py, PyAny>>,
    sigma_restitution: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = scenario_arg(scenario)?;
    let req = &s.get().request;
    let sig = SigmaArgs {
        position: sigma_position,
        velocity: sigma_velocity,
        spin_relative: sigma_spin_relative,
        spin: sigma_spin,
        model: sigma_model,
        drag: sigma_drag,
        lift: sigma_lift,
        restitution: sigma_restitution,
    }
    .sigmas(py, req)?;
    let n = match trials {
        None => 1000,
        Some(t) => trials_arg(py, t, "trials")?,
    };
    let seed = seed_arg(py, seed)?;
    let threads = threads_arg(py, threads)?;
    let report = py
        .detach(|| {
            on_pool(threads, || {
                api::study(req, n, seed, sig, |jobs, job| {
                    (0..jobs).into_par_iter().map(job).collect()
                })
            })
        })
        .map_err(|m| errors::internal(py, m))?
        .map_err(|e| errors::from_error(py, &e))?;
    let v = api::report_value(&report).map_err(|e| errors::internal(py, e.to_string()))?;
    convert::to_py(py, &v)
}

/// Trials ``start`` to ``stop`` (exclusive) of every variant of the robustness study, as
/// plain records (for splitting a study over processes or machines, e.g. Ray tasks): each
/// ``{"variant", "trial", "outcome" ("returned", "missed", "failed"), "contact" [m],
/// "landing" [m], "landing_error" [m], "cleared_net", "on_opponent_court", "stage",
/// "kind", "message"}``. Trial k's draws depend on ``seed`` and k only, so any split gives
/// the same records; ``robustness_report`` merges them into ``robustness``'s result.
/// Arguments as for ``robustness``.
#[pyfunction]
#[pyo3(signature = (scenario, start, stop, *, seed = None, sigma_position = None, sigma_velocity = None, sigma_spin_relative = None, sigma_spin = None, sigma_model = None, sigma_drag = None, sigma_lift = None, sigma_restitution = None, threads = None))]
pub fn robustness_trials<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    start: &Bound<'py, PyAny>,
    stop: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
    sigma_position: Option<&Bound<'py, PyAny>>,
    sigma_velocity: Option<&Bound<'py, PyAny>>,
    sigma_spin_relative: Option<&Bound<'py, PyAny>>,
    sigma_spin: Option<&Bound<'py, PyAny>>,
    sigma_model: Option<&Bound<'py, PyAny>>,
    sigma_drag: Option<&Bound<'py, PyAny>>,
    sigma_lift: Option<&Bound<'py, PyAny>>,
    sigma_restitution: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = scenario_arg(scenario)?;
    let req = &s.get().request;
    let sig = SigmaArgs {
        position: sigma_position,
        velocity: sigma_velocity,
        spin_relative: sigma_spin_relative,
        spin: sigma_spin,
        model: sigma_model,
        drag: sigma_drag,
        lift: sigma_lift,
        restitution: sigma_restitution,
    }
    .sigmas(py, req)?;
    let a = convert::count(start, "start").map_err(bad(py))? as usize;
    let b = convert::count(stop, "stop").map_err(bad(py))? as usize;
    if !(a < b && b <= api::MAX_TRIALS) {
        return Err(errors::bad_input(
            py,
            format!(
                "start, stop: [{a}, {b}) must be a non-empty range within 0..={}",
                api::MAX_TRIALS
            ),
        ));
    }
    let seed = seed_arg(py, seed)?;
    let threads = threads_arg(py, threads)?;
    let recs = py
        .detach(|| {
            on_pool(threads, || {
                api::trials(req, seed, &sig, a, b, |jobs, job| {
                    (0..jobs).into_par_iter().map(job).collect()
                })
            })
        })
        .map_err(|m| errors::internal(py, m))?
        .map_err(|e| errors::from_error(py, &e))?;
    let v = serde_json::to_value(&recs).map_err(|e| errors::internal(py, e.to_string()))?;
    convert::to_py(py, &v)
}

/// Merges trial records (``robustness_trials``, from any split, in any order; every trial
/// ``0..trials`` of every variant exactly once) into the study's result: the same dict
/// as ``robustness(scenario, trials=trials, seed=seed, ...)``. Arguments as there.
#[pyfunction]
#[pyo3(signature = (scenario, records, *, trials, seed = None, sigma_position = None, sigma_velocity = None, sigma_spin_relative = None, sigma_spin = None, sigma_model = None, sigma_drag = None, sigma_lift = None, sigma_restitution = None))]
pub fn robustness_report<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    records: &Bound<'py, PyAny>,
    trials: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
    sigma_position: Option<&Bound<'py, PyAny>>,
    sigma_velocity: Option<&Bound<'py, PyAny>>,
    sigma_spin_relative: Option<&Bound<'py, PyAny>>,
    sigma_spin: Option<&Bound<'py, PyAny>>,
    sigma_model: Option<&Bound<'py, PyAny>>,
    sigma_drag: Option<&Bound<'py, PyAny>>,
    sigma_lift: Option<&Bound<'py, PyAny>>,
    sigma_restitution: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = scenario_arg(scenario)?;
    let req = &s.get().request;
    let sig = SigmaArgs {
        position: sigma_position,
        velocity: sigma_velocity,
        spin_relative: sigma_spin_relative,
        spin: sigma_spin,
        model: sigma_model,
        drag: sigma_drag,
        lift: sigma_lift,
        restitution: sigma_restitution,
    }
    .sigmas(py, req)?;
    let n = trials_arg(py, trials, "trials")?;
    let seed = seed_arg(py, seed)?;
    let v = convert::to_value(records)
        .map_err(|b| errors::bad_input(py, format!("records: {}", b.message())))?;
    let recs: Vec<api::TrialRecord> = serde_path_to_error::deserialize(v)
        .map_err(|e| errors::bad_input(py, format!("records: at {}: {}", e.path(), e.inner())))?;
    let report = py
        .detach(|| api::report_from_records(req, n, seed, sig, &recs))
        .map_err(|e| errors::from_error(py, &e))?;
    let v = api::report_value(&report).map_err(|e| errors::internal(py, e.to_string()))?;
    convert::to_py(py, &v)
}
