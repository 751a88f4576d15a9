//! Rebound coefficients of the paddle and the ball radius, eq. (5).

use crate::Error;

/// Coefficients of the paddle–ball rebound, eq. (5) of the seed paper, and the ball radius.
///
/// Plain data: construct with the named preset [`PaddleParameters::serra2016`] or with
/// [`PaddleParameters::new`] (which validates). The fields are public; [`forward`](crate::forward)
/// and [`inverse`](crate::inverse) call [`PaddleParameters::validate`] on every call, so a
/// hand-edited value out of range yields [`Error::InvalidParameter`], never a wrong answer.
/// There is deliberately no `Default`: the caller has to say which paddle it means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaddleParameters {
    /// Tangential coefficient `e_v` (dimensionless), `0 < e_v ≤ 1`: the fraction of the
    /// tangential relative velocity the impact removes (`A_vv` tangential entries `1 − e_v`).
    pub e_v: f64,
    /// Normal restitution `e_r` (dimensionless), `0 ≤ e_r ≤ 1`: the relative normal velocity
    /// is reversed and scaled by `e_r` (`A_vv` normal entry `−e_r`, see parameters.md).
    pub e_r: f64,
    /// Spin coefficient `e_w` (1/m²), `> 0` (`A_ωv = e_w r S(e3)`, `A_ωω` tangential
    /// entries `1 − e_w r²`).
    pub e_w: f64,
    /// Ball radius `r` (m), `> 0`.
    pub r: f64,
}

impl PaddleParameters {
    /// The values of `../shared/reference/parameters.md` ("Ball and paddle"), recovered
    /// from the seed paper's Sec. 6.1 worked example because its Table 1 is lost:
    /// `e_v = 0.615`, `e_r = 0.73`, `e_w = 2570.1 1/m²`, `r = 0.02 m`
    /// (so `e_c = e_w r / e_v = 83.5805 1/m`).
    pub fn serra2016() -> Self {
        Self {
            e_v: 0.615,
            e_r: 0.73,
            e_w: 2570.1,
            r: 0.02,
        }
    }

    /// Parameters from explicit values, validated with [`PaddleParameters::validate`].
    pub fn new(e_v: f64, e_r: f64, e_w: f64, r: f64) -> Result<Self, Error> {
        let p = Self { e_v, e_r, e_w, r };
        p.validate()?;
        Ok(p)
    }

    /// Checks every field's range (see the field docs).
    ///
    /// The inverse divides by `e_v`, `1 + e_r` and `e_c`, so `e_v > 0`, `e_w > 0`, `r > 0`
    /// are needed for it to exist; `e_v ≤ 1` and `e_r ≤ 1` are the physical limits of a
    /// passive rubber (tangential slip is reduced, not reversed; no energy is added along
    /// the normal).
    pub fn validate(&self) -> Result<(), Error> {
        let checks: [(&'static str, f64, bool, &'static str); 4] = [
            (
                "e_v",
                self.e_v,
                self.e_v > 0.0 && self.e_v <= 1.0,
                "in (0, 1]",
            ),
            (
                "e_r",
                self.e_r,
                (0.0..=1.0).contains(&self.e_r),
                "in [0, 1]",
            ),
            (
                "e_w",
                self.e_w,
                self.e_w > 0.0 && self.e_w.is_finite(),
                "finite and > 0 (1/m^2)",
            ),
            (
                "r",
                self.r,
                self.r > 0.0 && self.r.is_finite(),
                "finite and > 0 (m)",
            ),
        ];
        for (name, value, ok, range) in checks {
            if !ok {
                return Err(Error::InvalidParameter { name, value, range });
            }
        }
        Ok(())
    }

    /// The spin-change coefficient `e_c = e_w r / e_v` (1/m) of eq. (10): the model gives
    /// `Δω = −e_c n × Δv`.
    pub fn e_c(&self) -> f64 {
        self.e_w * self.r / self.e_v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serra2016_is_valid_and_gives_the_documented_e_c() {
        let p = PaddleParameters::serra2016();
        p.validate().unwrap();
        // parameters.md: "derived e_c = e_w r / e_v = 83.5805 1/m" (4 decimals).
        assert!((p.e_c() - 83.5805).abs() < 5e-5, "e_c = {}", p.e_c());
        assert_eq!(PaddleParameters::new(0.615, 0.73, 2570.1, 0.02), Ok(p));
    }

    #[test]
    fn each_out_of_range_parameter_is_named() {
        let bad = [
            ("e_v", PaddleParameters::new(0.0, 0.73, 2570.1, 0.02)),
            ("e_v", PaddleParameters::new(1.5, 0.73, 2570.1, 0.02)),
            ("e_v", PaddleParameters::new(f64::NAN, 0.73, 2570.1, 0.02)),
            ("e_r", PaddleParameters::new(0.615, -0.1, 2570.1, 0.02)),
            ("e_r", PaddleParameters::new(0.615, 1.01, 2570.1, 0.02)),
            ("e_w", PaddleParameters::new(0.615, 0.73, 0.0, 0.02)),
            (
                "e_w",
                PaddleParameters::new(0.615, 0.73, f64::INFINITY, 0.02),
            ),
            ("r", PaddleParameters::new(0.615, 0.73, 2570.1, -0.02)),
            ("r", PaddleParameters::new(0.615, 0.73, 2570.1, f64::NAN)),
        ];
        for (name, result) in bad {
            match result {
                Err(Error::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: expected InvalidParameter, got {other:?}"),
            }
        }
        // The limits themselves are admissible.
        PaddleParameters::new(1.0, 0.0, 1e-9, 1e-9).unwrap();
        PaddleParameters::new(1.0, 1.0, 1e9, 1.0).unwrap();
    }

    #[test]
    fn messages_say_what_and_by_how_much() {
        let err = PaddleParameters::new(0.615, 1.2, 2570.1, 0.02).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("e_r") && msg.contains("1.2") && msg.contains("[0, 1]"),
            "{msg}"
        );
    }
}
