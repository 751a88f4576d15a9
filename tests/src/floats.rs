//! Finding non-finite numbers anywhere in an output: a serde `Serializer` that visits every
//! `f64` (and `f32`) a value serialises and records the path of each one that is NaN or
//! infinite. Serialising to JSON would not do: `serde_json` writes NaN and ±∞ as `null`,
//! indistinguishable from an absent optional field.

use std::fmt;

use batting_planner::Plan;
use batting_sim::SimulationReport;
use nalgebra::{Rotation3, Vector3};
use serde::Serialize;
use serde::ser;

/// The paths (e.g. `.impact.ball_position[2]`) of every non-finite float in `value`.
pub fn non_finite_floats<T: Serialize + ?Sized>(value: &T) -> Vec<String> {
    let mut bad = Vec::new();
    value
        .serialize(Walker {
            path: String::new(),
            bad: &mut bad,
        })
        .expect("the float walker accepts every serde data model type");
    bad
}

/// Every non-finite number of a [`Plan`]: its impact, paddle and checks, the commanded
/// motion's fields, the whole stored trajectory (through its `Serialize`), and the
/// commanded state at `samples + 1` times from 0 to t_i + min(δ, 10 s) + 0.1 s (so the arc,
/// the hold and the decay are all evaluated). The early-contact clearance may be +∞ (documented:
/// the ball's known flight starts after the arc ends); NaN there is reported.
pub fn plan_non_finite(plan: &Plan, samples: usize) -> Vec<String> {
    let mut bad = Vec::new();
    let b = &mut bad;
    let i = &plan.impact;
    scalar(b, "impact.time", i.time);
    for (name, v) in [
        ("impact.ball_position", i.ball_position),
        ("impact.ball_velocity_before", i.ball_velocity_before),
        ("impact.ball_spin_before", i.ball_spin_before),
        ("impact.ball_velocity_after", i.ball_velocity_after),
        ("impact.ball_spin_after", i.ball_spin_after),
        ("paddle.position", plan.paddle.position),
        ("paddle.velocity", plan.paddle.velocity),
        ("checks.landing_position", plan.checks.landing_position),
        ("motion.impact_position", plan.motion.impact_position),
        ("motion.impact_velocity", plan.motion.impact_velocity),
        ("ball_start.position", plan.ball_start.state.position),
        ("ball_start.velocity", plan.ball_start.state.velocity),
        ("ball_start.spin", plan.ball_start.state.spin),
    ] {
        vector(b, name, &v);
    }
    rotation(b, "paddle.orientation", &plan.paddle.orientation);
    rotation(
        b,
        "motion.impact_orientation",
        &plan.motion.impact_orientation,
    );
    let c = &plan.checks;
    scalar(b, "checks.landing_time", c.landing_time);
    if let Some(n) = c.net_clearance {
        scalar(b, "checks.net_clearance", n);
    }
    if c.early_contact_clearance != f64::INFINITY {
        scalar(
            b,
            "checks.early_contact_clearance",
            c.early_contact_clearance,
        );
    }
    let t = &plan.timing;
    for (name, x) in [
        ("timing.forward", t.forward),
        ("timing.backward", t.backward),
        ("timing.reset_inverse", t.reset_inverse),
        ("timing.trajectory", t.trajectory),
        ("timing.total", t.total),
        ("ball_start.time", plan.ball_start.time),
        ("motion.impact_time", plan.motion.impact_time),
        ("motion.delta", plan.motion.delta),
        ("motion.decay_rate", plan.motion.decay_rate),
    ] {
        scalar(b, name, x);
    }
    let traj = &plan.motion.trajectory;
    scalar(b, "trajectory.weighted_cost", traj.weighted_cost());
    // The arc, the hold to t_i + δ and 0.1 s of the decay (δ capped at 10 s: the motion is
    // defined at every finite time, and a huge δ would leave only the hold sampled).
    let t_end = plan.impact.time + plan.motion.delta.min(10.0) + 0.1;
    let t0 = traj.t_a();
    let n = samples.max(1);
    for k in 0..=n {
        let t = t0 + (t_end - t0) * k as f64 / n as f64;
        match plan.motion.eval(t) {
            Ok(p) => {
                for (name, v) in [
                    ("position", p.position),
                    ("velocity", p.velocity),
                    ("acceleration", p.acceleration),
                    ("angular_velocity", p.angular_velocity),
                    ("angular_acceleration", p.angular_acceleration),
                ] {
                    vector(b, &format!("motion.eval({t}).{name}"), &v);
                }
                rotation(b, &format!("motion.eval({t}).orientation"), &p.orientation);
            }
            Err(e) => b.push(format!("motion.eval({t}) failed on a plan: {e}")),
        }
    }
    b.extend(
        non_finite_floats(traj)
            .into_iter()
            .map(|p| format!("trajectory{p}")),
    );
    bad
}

/// Every non-finite number of a [`SimulationReport`] (the contact, the landing and the
/// four errors, where present).
pub fn report_non_finite(r: &SimulationReport) -> Vec<String> {
    let mut bad = Vec::new();
    let b = &mut bad;
    if let Some(c) = &r.contact {
        scalar(b, "contact.time", c.time);
        vector(b, "contact.ball_position", &c.ball_position);
        vector(b, "contact.after.position", &c.after.position);
        vector(b, "contact.after.velocity", &c.after.velocity);
        vector(b, "contact.after.spin", &c.after.spin);
    }
    if let Some(l) = &r.landing {
        scalar(b, "landing.time", l.time);
        vector(b, "landing.position", &l.position);
    }
    for (name, x) in [
        ("impact_time_error", r.impact_time_error),
        ("impact_position_error", r.impact_position_error),
        ("landing_time_error", r.landing_time_error),
        ("landing_position_error", r.landing_position_error),
    ] {
        if let Some(x) = x {
            scalar(b, name, x);
        }
    }
    bad
}

fn scalar(bad: &mut Vec<String>, name: &str, x: f64) {
    if !x.is_finite() {
        bad.push(format!("{name} = {x}"));
    }
}

fn vector(bad: &mut Vec<String>, name: &str, v: &Vector3<f64>) {
    for (k, x) in v.iter().enumerate() {
        scalar(bad, &format!("{name}[{k}]"), *x);
    }
}

fn rotation(bad: &mut Vec<String>, name: &str, r: &Rotation3<f64>) {
    for (k, x) in r.matrix().iter().enumerate() {
        scalar(bad, &format!("{name}[{k}]"), *x);
    }
}

/// The walker's error: never raised by the walker itself, only by `Serialize` impls that
/// call `custom`.
#[derive(Debug)]
pub struct WalkError(String);

impl fmt::Display for WalkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for WalkError {}

impl ser::Error for WalkError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Self(msg.to_string())
    }
}

struct Walker<'a> {
    path: String,
    bad: &'a mut Vec<String>,
}

impl<'a> Walker<'a> {
    fn float(self, x: f64) -> Result<(), WalkError> {
        if !x.is_finite() {
            self.bad.push(format!("{} = {x}", self.path));
        }
        Ok(())
    }

    fn compound(self) -> Compound<'a> {
        Compound {
            path: self.path,
            bad: self.bad,
            index: 0,
        }
    }
}

/// A sequence, tuple, map or struct being walked: its path and the next element's index.
struct Compound<'a> {
    path: String,
    bad: &'a mut Vec<String>,
    index: usize,
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), WalkError> {
        let path = format!("{}[{}]", self.path, self.index);
        self.index += 1;
        value.serialize(Walker {
            path,
            bad: &mut *self.bad,
        })
    }

    fn field<T: Serialize + ?Sized>(&mut self, key: &str, value: &T) -> Result<(), WalkError> {
        value.serialize(Walker {
            path: format!("{}.{key}", self.path),
            bad: &mut *self.bad,
        })
    }
}

impl<'a> ser::Serializer for Walker<'a> {
    type Ok = ();
    type Error = WalkError;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    fn serialize_bool(self, _: bool) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_i8(self, _: i8) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_i16(self, _: i16) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_i32(self, _: i32) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_i64(self, _: i64) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_u8(self, _: u8) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_u16(self, _: u16) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_u32(self, _: u32) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_u64(self, _: u64) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_f32(self, x: f32) -> Result<(), WalkError> {
        self.float(f64::from(x))
    }
    fn serialize_f64(self, x: f64) -> Result<(), WalkError> {
        self.float(x)
    }
    fn serialize_char(self, _: char) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_str(self, _: &str) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_none(self) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), WalkError> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<(), WalkError> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), WalkError> {
        let path = format!("{}::{variant}", self.path);
        value.serialize(Walker {
            path,
            bad: self.bad,
        })
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, WalkError> {
        Ok(self.compound())
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, WalkError> {
        Ok(self.compound())
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, WalkError> {
        Ok(self.compound())
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, WalkError> {
        let mut c = self.compound();
        c.path = format!("{}::{variant}", c.path);
        Ok(c)
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, WalkError> {
        Ok(self.compound())
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, WalkError> {
        Ok(self.compound())
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, WalkError> {
        let mut c = self.compound();
        c.path = format!("{}::{variant}", c.path);
        Ok(c)
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), WalkError> {
        self.element(value)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), WalkError> {
        self.element(value)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), WalkError> {
        self.element(value)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), WalkError> {
        self.element(value)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), WalkError> {
        // A float key is checked like any float; the entry's value follows as the next
        // element.
        key.serialize(Walker {
            path: format!("{}{{key {}}}", self.path, self.index),
            bad: &mut *self.bad,
        })
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), WalkError> {
        self.element(value)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), WalkError> {
        self.field(key, value)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), WalkError> {
        self.field(key, value)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::non_finite_floats;

    #[derive(serde::Serialize)]
    struct S {
        a: f64,
        b: Option<f64>,
        c: Vec<[f64; 2]>,
        d: Option<f64>,
    }

    #[test]
    fn finds_nan_and_infinity_where_json_would_write_null() {
        let s = S {
            a: 1.0,
            b: Some(f64::NAN),
            c: vec![[0.0, f64::NEG_INFINITY], [2.0, 3.0]],
            d: None,
        };
        assert_eq!(non_finite_floats(&s), [".b = NaN", ".c[0][1] = -inf"]);
        // The failure this guards against: JSON cannot tell b's NaN from d's None.
        let json = serde_json::to_value(&s).unwrap();
        assert_eq!(json["b"], json["d"]);
    }
}
