//! The numbers of `cargo xtask reproduce-tables`: the seed paper's Sec. 6.1 worked example,
//! its Tables 3-5 (Sec. 6.2), and the moving-paddle reference, each computed with
//! `batting-planner` and set beside the reference values.
//!
//! The paper's closed-loop measures (Sec. 6.1): Δt_i = planned − actual impact time,
//! Δp_i = |planned − actual ball centre at the impact|, Δt_d = wanted − actual landing time,
//! Δp_d = |actual − wanted landing point|. Rows of Tables 3-5: A is Liu et al. (2012)'s
//! backward solution (method `"liu"`), B the paper's (method `"full"`), both with the paper's
//! contact (`p_P^i = p_B^i`); C is ours, `"full"` with the radius-aware contact
//! (`p_P^i = p_B^i − r n`). The protocol of Sec. 6.2 gives the ball's state at the impact,
//! so its state at t = 0 is found by flying that state backward for t_i.
#![forbid(unsafe_code)]

pub mod figures;
pub mod pytest;

use std::fmt::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use batting_format::Scenario;
use batting_format::impact_state::ImpactState;
use batting_format::overrides::ParameterOverrides;
use batting_planner::request::{BackwardMethod, ContactModel};
use batting_planner::{Plan, PlanRequest, PlannerParameters, plan};
use batting_sim::simulate;
use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// Plans per row for the backward stage's median time t_c.
pub const DEFAULT_REPETITIONS: usize = 200;

/// Relative tolerance of the paper's Δt_i and Δp_i for rows A and B: the closed-loop
/// impact errors depend on the simulated contact, which the paper does not specify beyond
/// "the ball meets the paddle plane"; 10% is the agreement asked for.
pub const TABLE_IMPACT_REL_TOL: f64 = 0.10;

/// Row C's bounds: with the radius-aware contact the ball meets the paddle exactly when and
/// where planned, up to the simulator's event location and the solvers' tolerances
/// (micrometres and microseconds).
pub const ROW_C_TIME_TOL: f64 = 1e-6;
/// Row C's landing bound, m (see [`ROW_C_TIME_TOL`]).
pub const ROW_C_LANDING_TOL: f64 = 1e-6;

/// Bound on |ours − printed| for the 21 intermediate values of Sec. 6.1. They are printed to
/// 4 decimals (half a unit: 5e-5), but the paper integrated with MATLAB's ode45 at its
/// default tolerance, which moves the velocities by up to 2.7e-4 (ball-dynamics' Sec. 6.1
/// test); the bound is 5e-4.
pub const SEC_6_1_TOL: f64 = 5e-4;

/// The repository's root (the xtask crate's parent).
pub fn repo_root() -> Result<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    root.canonicalize()
        .with_context(|| format!("finding the repository root {}", root.display()))
}

/// `<repo>/../shared`, or `BATTING_SHARED_DIR` if set.
pub fn shared_dir() -> Result<PathBuf> {
    let dir = match std::env::var_os("BATTING_SHARED_DIR") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared"),
    };
    reference_dir(&dir)?;
    Ok(dir)
}

/// `<shared>/reference`, or an error saying where it was looked for.
fn reference_dir(shared: &Path) -> Result<PathBuf> {
    let reference = shared.join("reference");
    if !reference.is_dir() {
        bail!(
            "the reference data is missing: {} is not a directory (expected the project's shared/ \
             folder beside the repository, or set BATTING_SHARED_DIR)",
            reference.display()
        );
    }
    Ok(reference)
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

fn read_scenario(path: &Path) -> Result<Scenario> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    Scenario::parse(&text).with_context(|| format!("parsing {}", path.display()))
}

fn v3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn rows(r: &Rotation3<f64>) -> [[f64; 3]; 3] {
    let m = r.matrix();
    [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]])
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The paper's four closed-loop measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Errors {
    /// Δt_i, s.
    pub dt_i: f64,
    /// Δp_i, m.
    pub dp_i: f64,
    /// Δt_d, s.
    pub dt_d: f64,
    /// Δp_d, m.
    pub dp_d: f64,
}

/// One row of Tables 3-5.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Δt_i, s.
    pub dt_i: f64,
    /// Δp_i, m.
    pub dp_i: f64,
    /// Δt_d, s.
    pub dt_d: f64,
    /// Δp_d, m.
    pub dp_d: f64,
    /// The backward stage's median time, ms (ours: this machine; the paper's: a 2.4 GHz
    /// Core 2 Quad).
    pub t_c_ms: f64,
}

/// Plans and simulates a request: the plan and the four measures.
pub fn closed_loop(req: &PlanRequest) -> Result<(Plan, Errors)> {
    let p = plan(req)?;
    let r = simulate(req, &p)?;
    let (Some(dt_i), Some(dp_i), Some(dt_d), Some(dp_d)) = (
        r.impact_time_error,
        r.impact_position_error,
        r.landing_time_error,
        r.landing_position_error,
    ) else {
        bail!("the simulated ball missed the paddle");
    };
    Ok((
        p,
        Errors {
            dt_i,
            dp_i,
            dt_d,
            dp_d,
        },
    ))
}

/// Median of the backward stage's time over `repetitions` plans, ms.
pub fn backward_median_ms(req: &PlanRequest, repetitions: usize) -> Result<f64> {
    let mut ts = Vec::with_capacity(repetitions);
    for _ in 0..repetitions.max(1) {
        ts.push(plan(req)?.timing.backward);
    }
    ts.sort_by(f64::total_cmp);
    let n = ts.len();
    let median = if n % 2 == 1 {
        ts[n / 2]
    } else {
        0.5 * (ts[n / 2 - 1] + ts[n / 2])
    };
    Ok(median * 1e-3)
}

// ---------------------------------------------------------------------------------------
// Sec. 6.1

/// The printed values of Sec. 6.1 (`paper-6-1-expected.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Example61Values {
    /// p_B^i, m.
    pub impact_ball_position: [f64; 3],
    /// v_B^-, m/s.
    pub impact_ball_velocity_before: [f64; 3],
    /// v_B^+, m/s.
    pub impact_ball_velocity_after: [f64; 3],
    /// R_P^i, rows.
    pub paddle_orientation: [[f64; 3]; 3],
    /// v_P^i, m/s.
    pub paddle_velocity: [f64; 3],
    /// Δt_i, Δp_i, Δt_d, Δp_d under the paper's protocol (contact `"paper"`).
    pub closed_loop_errors_paper_protocol: Errors,
}

impl Example61Values {
    fn printed(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(21);
        v.extend(self.impact_ball_position);
        v.extend(self.impact_ball_velocity_before);
        v.extend(self.impact_ball_velocity_after);
        v.extend(self.paddle_orientation.iter().flatten());
        v.extend(self.paddle_velocity);
        v
    }
}

/// Sec. 6.1: ours beside the paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Example61 {
    /// Our values (the same keys as the paper's file).
    #[serde(flatten)]
    pub ours: Example61Values,
    /// The closed-loop measures with the radius-aware contact.
    pub closed_loop_errors_radius_aware: Errors,
    /// Largest |ours − paper| over the 21 printed intermediate values.
    pub max_abs_deviation_printed: f64,
    /// The paper's values.
    pub paper: Example61Values,
}

fn example_6_1(reference: &Path) -> Result<Example61> {
    let mut scenario = read_scenario(&reference.join("paper-6-1.json"))?;
    let paper: Example61Values = read_json(&reference.join("paper-6-1-expected.json"))?;
    scenario.contact = Some(ContactModel::Paper);
    let (p, paper_protocol) =
        closed_loop(&scenario.to_request()?).context("Sec. 6.1, contact \"paper\"")?;
    scenario.contact = Some(ContactModel::RadiusAware);
    let (_, radius_aware) =
        closed_loop(&scenario.to_request()?).context("Sec. 6.1, contact \"radius-aware\"")?;
    let ours = Example61Values {
        impact_ball_position: v3(&p.impact.ball_position),
        impact_ball_velocity_before: v3(&p.impact.ball_velocity_before),
        impact_ball_velocity_after: v3(&p.impact.ball_velocity_after),
        paddle_orientation: rows(&p.paddle.orientation),
        paddle_velocity: v3(&p.paddle.velocity),
        closed_loop_errors_paper_protocol: paper_protocol,
    };
    Ok(Example61 {
        max_abs_deviation_printed: max_abs_diff(&ours.printed(), &paper.printed()),
        ours,
        closed_loop_errors_radius_aware: radius_aware,
        paper,
    })
}

// ---------------------------------------------------------------------------------------
// Sec. 6.2, Tables 3-5

/// `paper-tables.json`: the protocol of Sec. 6.2 and its three cases.
#[derive(Debug, Deserialize)]
pub(crate) struct PaperTables {
    pub(crate) protocol: Protocol,
    pub(crate) cases: Vec<PaperCase>,
}

#[derive(Debug, Deserialize)]
pub(crate) struct Protocol {
    pub(crate) impact_position_ball_and_paddle: [f64; 3],
    pub(crate) impact_time: f64,
    pub(crate) target_position: [f64; 3],
    pub(crate) flight_time_after_impact: f64,
    pub(crate) epsilon: f64,
}

#[derive(Debug, Deserialize)]
pub(crate) struct PaperCase {
    pub(crate) name: String,
    pub(crate) table: u32,
    pub(crate) ball_velocity_before: [f64; 3],
    pub(crate) ball_spin_before: [f64; 3],
    pub(crate) spin_after_yz: [f64; 2],
    #[serde(rename = "A")]
    pub(crate) a: Row,
    #[serde(rename = "B")]
    pub(crate) b: Row,
}

/// The paper's rows A and B of one table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperRows {
    /// Liu's planner.
    #[serde(rename = "A")]
    pub a: Row,
    /// The paper's planner.
    #[serde(rename = "B")]
    pub b: Row,
}

/// One of Tables 3-5: our rows A, B, C and the paper's A, B.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// `"backspin"`, `"topspin"` or `"sidespin"`.
    pub name: String,
    /// The paper's table number.
    pub table: u32,
    /// Ours: method `"liu"`, contact `"paper"`.
    #[serde(rename = "A")]
    pub a: Row,
    /// Ours: method `"full"`, contact `"paper"`.
    #[serde(rename = "B")]
    pub b: Row,
    /// Ours: method `"full"`, contact `"radius-aware"`.
    #[serde(rename = "C")]
    pub c: Row,
    /// The paper's printed rows.
    pub paper: PaperRows,
    /// The scenario of this case (ball state at t = 0 flown back from the given impact
    /// state), without contact and method.
    pub scenario: Scenario,
}

impl Case {
    /// Rows A and B reproduce the paper's Δt_i and Δp_i within [`TABLE_IMPACT_REL_TOL`].
    pub fn impact_errors_match_paper(&self) -> bool {
        let close =
            |ours: f64, paper: f64| (ours - paper).abs() <= TABLE_IMPACT_REL_TOL * paper.abs();
        [(&self.a, &self.paper.a), (&self.b, &self.paper.b)]
            .iter()
            .all(|(o, p)| close(o.dt_i, p.dt_i) && close(o.dp_i, p.dp_i))
    }

    /// Row B lands closer to the target than row A.
    pub fn b_lands_closer_than_a(&self) -> bool {
        self.b.dp_d < self.a.dp_d
    }

    /// Row C meets the ball when planned and lands on the target, within
    /// [`ROW_C_TIME_TOL`] and [`ROW_C_LANDING_TOL`].
    pub fn c_is_exact(&self) -> bool {
        self.c.dt_i.abs() <= ROW_C_TIME_TOL && self.c.dp_d <= ROW_C_LANDING_TOL
    }
}

/// The scenario of one table's case: the given impact state flown back to t = 0.
fn case_scenario(
    protocol: &Protocol,
    case: &PaperCase,
    overrides: Option<&ParameterOverrides>,
) -> Result<Scenario> {
    let params = match overrides {
        Some(o) => o.apply(PlannerParameters::serra2016())?,
        None => PlannerParameters::serra2016(),
    };
    if protocol.epsilon != params.epsilon {
        bail!(
            "paper-tables.json's epsilon {} s differs from the planner's default {} s",
            protocol.epsilon,
            params.epsilon
        );
    }
    Ok(Scenario::from_impact_state_with(
        &impact_state(protocol, case),
        overrides,
    )?)
}

/// One table case's impact state and wanted return, as `paper-tables.json` gives them.
pub(crate) fn impact_state(protocol: &Protocol, case: &PaperCase) -> ImpactState {
    ImpactState {
        impact_position: Vector3::from(protocol.impact_position_ball_and_paddle),
        velocity_before: Vector3::from(case.ball_velocity_before),
        spin_before: Vector3::from(case.ball_spin_before),
        impact_time: protocol.impact_time,
        target: Vector3::from(protocol.target_position),
        flight_time: protocol.flight_time_after_impact,
        spin_after: batting_planner::request::SpinAfter {
            y: case.spin_after_yz[0],
            z: case.spin_after_yz[1],
        },
    }
}

fn row(
    scenario: &Scenario,
    method: BackwardMethod,
    contact: ContactModel,
    repetitions: usize,
) -> Result<Row> {
    let mut s = scenario.clone();
    s.method = Some(method);
    s.contact = Some(contact);
    let req = s.to_request()?;
    let (_, e) = closed_loop(&req)?;
    Ok(Row {
        dt_i: e.dt_i,
        dp_i: e.dp_i,
        dt_d: e.dt_d,
        dp_d: e.dp_d,
        t_c_ms: backward_median_ms(&req, repetitions)?,
    })
}

fn tables(
    reference: &Path,
    repetitions: usize,
    overrides: Option<&ParameterOverrides>,
) -> Result<Vec<Case>> {
    let paper: PaperTables = read_json(&reference.join("paper-tables.json"))?;
    paper
        .cases
        .iter()
        .map(|c| {
            let scenario = case_scenario(&paper.protocol, c, overrides)
                .with_context(|| format!("case {}", c.name))?;
            let r = |m, k, label| {
                row(&scenario, m, k, repetitions)
                    .with_context(|| format!("case {}, row {label}", c.name))
            };
            Ok(Case {
                name: c.name.clone(),
                table: c.table,
                a: r(BackwardMethod::Liu, ContactModel::Paper, "A")?,
                b: r(BackwardMethod::Full, ContactModel::Paper, "B")?,
                c: r(BackwardMethod::Full, ContactModel::RadiusAware, "C")?,
                paper: PaperRows { a: c.a, b: c.b },
                scenario,
            })
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// The moving-paddle reference

#[derive(Debug, Deserialize)]
struct MovingExpected {
    impact: MovingImpact,
    paddle: MovingPaddle,
    trajectory: MovingTrajectory,
}

#[derive(Debug, Deserialize)]
struct MovingImpact {
    time: f64,
    ball_position: [f64; 3],
    ball_velocity_before: [f64; 3],
    ball_spin_before: [f64; 3],
    ball_velocity_after: [f64; 3],
    ball_spin_after: [f64; 3],
}

#[derive(Debug, Deserialize)]
struct MovingPaddle {
    position: [f64; 3],
    orientation: [[f64; 3]; 3],
    velocity: [f64; 3],
}

#[derive(Debug, Deserialize)]
struct MovingTrajectory {
    start_time: f64,
    end_time: f64,
    cost_rotational: f64,
    orientation_at: std::collections::BTreeMap<String, [[f64; 3]; 3]>,
}

/// The moving-paddle example against its independent reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MovingPaddleCheck {
    /// Largest |ours − reference| over the impact time, ball position, velocities and
    /// spins (mixed units: s, m, m/s, rad/s).
    pub impact_max_abs_deviation: f64,
    /// Largest |ours − reference| over the paddle's position (m), orientation entries and
    /// velocity (m/s) at the impact.
    pub paddle_max_abs_deviation: f64,
    /// Our ∫|ω̇|² dt over the arc, rad²/s³.
    pub cost_rotational: f64,
    /// The reference's, rad²/s³.
    pub cost_rotational_expected: f64,
    /// Largest |ours − reference| over the orientation entries at the reference's times
    /// (five, from 0 to t_i − ε).
    pub orientation_max_abs_deviation: f64,
    /// Largest |ours − reference| of the arc's start and end times, s.
    pub arc_times_max_abs_deviation: f64,
    /// Which BVP solver produced our arc.
    pub solver: String,
}

fn moving_paddle(reference: &Path) -> Result<MovingPaddleCheck> {
    let scenario = read_scenario(&reference.join("moving-paddle-example.json"))?;
    let expected: MovingExpected =
        read_json(&reference.join("moving-paddle-example-expected.json"))?;
    let p = plan(&scenario.to_request()?).context("moving-paddle example")?;
    let i = &p.impact;
    let e = &expected.impact;
    let mut ours = vec![i.time];
    let mut theirs = vec![e.time];
    for (o, t) in [
        (i.ball_position, e.ball_position),
        (i.ball_velocity_before, e.ball_velocity_before),
        (i.ball_spin_before, e.ball_spin_before),
        (i.ball_velocity_after, e.ball_velocity_after),
        (i.ball_spin_after, e.ball_spin_after),
    ] {
        ours.extend(v3(&o));
        theirs.extend(t);
    }
    let impact_max_abs_deviation = max_abs_diff(&ours, &theirs);
    let mut ours: Vec<f64> = v3(&p.paddle.position).into();
    ours.extend(rows(&p.paddle.orientation).iter().flatten());
    ours.extend(v3(&p.paddle.velocity));
    let mut theirs: Vec<f64> = expected.paddle.position.into();
    theirs.extend(expected.paddle.orientation.iter().flatten());
    theirs.extend(expected.paddle.velocity);
    let paddle_max_abs_deviation = max_abs_diff(&ours, &theirs);
    let traj = &p.motion.trajectory;
    let mut orientation_max_abs_deviation: f64 = 0.0;
    for (key, r) in &expected.trajectory.orientation_at {
        let t: f64 = key
            .parse()
            .with_context(|| format!("orientation_at key {key:?}"))?;
        // The keys are rounded to 12 decimals; clamp into the arc's span.
        let t = t.clamp(traj.t_a(), traj.t_b());
        let s = traj.eval(t)?;
        let d = max_abs_diff(&rows(&s.orientation).concat(), &r.concat());
        orientation_max_abs_deviation = orientation_max_abs_deviation.max(d);
    }
    Ok(MovingPaddleCheck {
        impact_max_abs_deviation,
        paddle_max_abs_deviation,
        cost_rotational: traj.cost().rotational,
        cost_rotational_expected: expected.trajectory.cost_rotational,
        orientation_max_abs_deviation,
        arc_times_max_abs_deviation: (traj.t_a() - expected.trajectory.start_time)
            .abs()
            .max((traj.t_b() - expected.trajectory.end_time).abs()),
        solver: format!("{:?}", traj.solver()).to_lowercase(),
    })
}

// ---------------------------------------------------------------------------------------
// The report

/// Everything `reproduce-tables` prints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Sec. 6.1.
    pub example_6_1: Example61,
    /// Tables 3, 4, 5.
    pub cases: Vec<Case>,
    /// The moving-paddle reference.
    pub moving_paddle: MovingPaddleCheck,
    /// Plans per row behind each t_c.
    pub repetitions: usize,
    /// The parameter overrides the tables' cases were flown and planned with (`None`:
    /// parameters.md's values, as the paper's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameters: Option<ParameterOverrides>,
}

/// Computes the report from the files in `<shared>/reference`; `repetitions` plans per row
/// give the backward stage's median time.
pub fn reproduce(shared: &Path, repetitions: usize) -> Result<Report> {
    reproduce_with(shared, repetitions, None)
}

/// [`reproduce`], with Tables 3-5's cases flown back from their impact states and planned
/// with `overrides` applied to parameters.md's values (a scenario's `"parameters"` object,
/// as `batting identify --output` writes it); the Sec. 6.1 example and the moving-paddle
/// reference keep the paper's values (they check our numbers against printed ones).
pub fn reproduce_with(
    shared: &Path,
    repetitions: usize,
    overrides: Option<ParameterOverrides>,
) -> Result<Report> {
    let reference = reference_dir(shared)?;
    Ok(Report {
        example_6_1: example_6_1(&reference).context("Sec. 6.1 example")?,
        cases: tables(&reference, repetitions, overrides.as_ref()).context("Tables 3-5")?,
        moving_paddle: moving_paddle(&reference).context("moving-paddle example")?,
        repetitions,
        parameters: overrides,
    })
}

fn e(x: f64) -> String {
    format!("{x:.3e}")
}

fn vec_cell(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", parts.join(", "))
}

fn check(ok: bool) -> &'static str {
    if ok { "yes" } else { "**NO**" }
}

impl Report {
    /// The report as Markdown.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let x = &self.example_6_1;
        let (o, p) = (&x.ours, &x.paper);
        // Writing into a String cannot fail.
        let _ = writeln!(
            s,
            "# Serra et al. (2016), Sec. 6: the paper's numbers beside ours\n"
        );
        let _ = writeln!(s, "## Sec. 6.1 worked example (`paper-6-1.json`)\n");
        let _ = writeln!(s, "| quantity | paper | ours | max abs diff |");
        let _ = writeln!(s, "|---|---|---|---|");
        for (name, a, b) in [
            (
                "p_B^i [m]",
                &p.impact_ball_position,
                &o.impact_ball_position,
            ),
            (
                "v_B^- [m/s]",
                &p.impact_ball_velocity_before,
                &o.impact_ball_velocity_before,
            ),
            (
                "v_B^+ [m/s]",
                &p.impact_ball_velocity_after,
                &o.impact_ball_velocity_after,
            ),
        ] {
            let _ = writeln!(
                s,
                "| {name} | {} | {} | {} |",
                vec_cell(a),
                vec_cell(b),
                e(max_abs_diff(a, b))
            );
        }
        for i in 0..3 {
            let (a, b) = (&p.paddle_orientation[i], &o.paddle_orientation[i]);
            let _ = writeln!(
                s,
                "| R_P row {} | {} | {} | {} |",
                i + 1,
                vec_cell(a),
                vec_cell(b),
                e(max_abs_diff(a, b))
            );
        }
        let (a, b) = (&p.paddle_velocity, &o.paddle_velocity);
        let _ = writeln!(
            s,
            "| v_P [m/s] | {} | {} | {} |",
            vec_cell(a),
            vec_cell(b),
            e(max_abs_diff(a, b))
        );
        let _ = writeln!(
            s,
            "\nLargest deviation over the 21 printed values: {}; bound {} (printed to 4 decimals, and \
             the paper's ode45 at its default tolerance moves the velocities by up to 2.7e-4): {}.\n",
            e(x.max_abs_deviation_printed),
            e(SEC_6_1_TOL),
            check(x.max_abs_deviation_printed <= SEC_6_1_TOL),
        );
        let _ = writeln!(s, "Closed-loop errors:\n");
        let _ = writeln!(s, "| | Δt_i [s] | Δp_i [m] | Δt_d [s] | Δp_d [m] |");
        let _ = writeln!(s, "|---|---|---|---|---|");
        for (name, r) in [
            ("paper", &p.closed_loop_errors_paper_protocol),
            (
                "ours, contact \"paper\"",
                &o.closed_loop_errors_paper_protocol,
            ),
            (
                "ours, contact \"radius-aware\"",
                &x.closed_loop_errors_radius_aware,
            ),
        ] {
            let _ = writeln!(
                s,
                "| {name} | {} | {} | {} | {} |",
                e(r.dt_i),
                e(r.dp_i),
                e(r.dt_d),
                e(r.dp_d)
            );
        }
        if let Some(o) = &self.parameters {
            // Only with --parameters: the default report stays as it was.
            let mut v = serde_json::to_value(o).unwrap_or_default();
            if let Some(m) = v.as_object_mut() {
                m.retain(|_, x| !x.is_null());
            }
            let text = v.to_string();
            let _ = writeln!(
                s,
                "\nTables 3-5 below: each case's ball flown back from its impact state and planned \
                 with these parameters over parameters.md's (the paper's rows are the paper's): {text}"
            );
        }
        for c in &self.cases {
            let _ = writeln!(s, "\n## Table {}: {}\n", c.table, c.name);
            let _ = writeln!(
                s,
                "| row | Δt_i [s] | Δp_i [m] | Δt_d [s] | Δp_d [m] | t_c [ms] |"
            );
            let _ = writeln!(s, "|---|---|---|---|---|---|");
            for (name, r) in [
                ("A paper (Liu)", &c.paper.a),
                ("A ours (`liu`, contact `paper`)", &c.a),
                ("B paper (full model)", &c.paper.b),
                ("B ours (`full`, contact `paper`)", &c.b),
                ("C ours (`full`, contact `radius-aware`)", &c.c),
            ] {
                let _ = writeln!(
                    s,
                    "| {name} | {} | {} | {} | {} | {} |",
                    e(r.dt_i),
                    e(r.dp_i),
                    e(r.dt_d),
                    e(r.dp_d),
                    e(r.t_c_ms)
                );
            }
            let rel = |ours: f64, paper: f64| (ours - paper) / paper;
            let _ = writeln!(
                s,
                "\nΔt_i, Δp_i of A and B within {:.0}% of the paper: {} (A: {:+.1}%, {:+.1}%; B: {:+.1}%, {:+.1}%). \
                 B lands closer than A: {} (Δp_d ratio A/B {:.1}). \
                 C |Δt_i| ≤ {} s and Δp_d ≤ {} m: {}.",
                TABLE_IMPACT_REL_TOL * 100.0,
                check(c.impact_errors_match_paper()),
                100.0 * rel(c.a.dt_i, c.paper.a.dt_i),
                100.0 * rel(c.a.dp_i, c.paper.a.dp_i),
                100.0 * rel(c.b.dt_i, c.paper.b.dt_i),
                100.0 * rel(c.b.dp_i, c.paper.b.dp_i),
                check(c.b_lands_closer_than_a()),
                c.a.dp_d / c.b.dp_d,
                e(ROW_C_TIME_TOL),
                e(ROW_C_LANDING_TOL),
                check(c.c_is_exact()),
            );
        }
        let _ = writeln!(
            s,
            "\nt_c is the backward stage's median wall-clock time over {} plans on this machine \
             (rows A: Liu's closed form; B, C: least squares over the full model). The paper's \
             t_c was measured on an Intel Core 2 Quad Q6600 at 2.4 GHz (C++, levmar), so only \
             the ratio between rows compares.",
            self.repetitions
        );
        let m = &self.moving_paddle;
        let _ = writeln!(
            s,
            "\n## Moving-paddle reference (`moving-paddle-example.json`)\n"
        );
        let _ = writeln!(
            s,
            "Against its independent reference (SciPy DOP853, MINPACK LM, shooting on SO(3)), {} solver: \
             impact values max abs diff {}, paddle at the impact {}, orientation along the arc {}, \
             arc times {} s, rotational cost {:.6} vs {:.6} rad²/s³ (relative diff {}).",
            m.solver,
            e(m.impact_max_abs_deviation),
            e(m.paddle_max_abs_deviation),
            e(m.orientation_max_abs_deviation),
            e(m.arc_times_max_abs_deviation),
            m.cost_rotational,
            m.cost_rotational_expected,
            e((m.cost_rotational - m.cost_rotational_expected).abs()
                / m.cost_rotational_expected.abs()),
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--parameters` reaches the tables' cases: overriding with parameters.md's own
    /// values leaves every case's scenario's ball as it is, and another a_d moves the
    /// ball flown back from the same impact state (less drag: a slower start).
    #[test]
    fn parameters_override_the_cases() -> Result<()> {
        let reference = reference_dir(&shared_dir()?)?;
        let paper: PaperTables = read_json(&reference.join("paper-tables.json"))?;
        let base = PlannerParameters::serra2016().ball;
        let same = ParameterOverrides {
            a_d: Some(base.a_d),
            a_l: Some(base.a_l),
            ..ParameterOverrides::default()
        };
        let other = ParameterOverrides {
            a_d: Some(0.4496),
            ..ParameterOverrides::default()
        };
        for c in &paper.cases {
            let plain = case_scenario(&paper.protocol, c, None)?;
            let with_same = case_scenario(&paper.protocol, c, Some(&same))?;
            let with_other = case_scenario(&paper.protocol, c, Some(&other))?;
            let speed = |s: &Scenario| -> Result<f64> {
                match s.to_request()?.ball() {
                    batting_planner::request::BallSource::State(b) => Ok(b.velocity.norm()),
                    _ => bail!("the case's ball is a state"),
                }
            };
            assert_eq!(speed(&plain)?, speed(&with_same)?, "case {}", c.name);
            assert!(
                speed(&with_other)? < speed(&plain)?,
                "case {}: less drag needs a slower start",
                c.name
            );
            assert_eq!(with_other.to_request()?.params().ball.a_d, 0.4496);
        }
        Ok(())
    }
}
