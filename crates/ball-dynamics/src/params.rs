//! Ball, air and table parameters.

use crate::Error;

/// Physical parameters of the ball, the air and the table. Keys and values:
/// `../shared/reference/parameters.md` (the seed paper's Table 1 is lost; that file says how
/// each value was recovered). The paddle's coefficients live in the `reset-map` crate.
///
/// No `Default`: pick a preset ([`Parameters::serra2016`]) and override what you measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameters {
    /// Air density ρ, kg/m³.
    pub rho: f64,
    /// Ball radius r, m.
    pub r: f64,
    /// Ball mass m, kg.
    pub m: f64,
    /// Gravitational acceleration g (along −z), m/s².
    pub g: f64,
    /// Drag coefficient, constant part a_d (dimensionless), eq. (2a).
    pub a_d: f64,
    /// Drag coefficient, spin-axis part b_d (dimensionless), eq. (2a).
    pub b_d: f64,
    /// Lift coefficient, constant part a_l (dimensionless), eq. (2b).
    pub a_l: f64,
    /// Lift coefficient, spin-axis part b_l (dimensionless), eq. (2b).
    pub b_l: f64,
    /// Table restitution e_t (dimensionless, 0..=1): the normal velocity after a bounce is
    /// −e_t times the one before.
    pub table_restitution: f64,
    /// Table Coulomb friction coefficient μ (dimensionless, ≥ 0).
    pub table_friction: f64,
}

impl Parameters {
    /// The values of `../shared/reference/parameters.md`: the seed paper's (recovered from
    /// its Sec. 6.1 worked example), the drag split of the published fit
    /// C_D = 0.505 + 0.065 f, and the table bounce of Nakashima et al. (2010).
    pub const fn serra2016() -> Self {
        Self {
            rho: 1.184,
            r: 0.02,
            m: 2.7e-3,
            g: 9.8,
            a_d: 0.505,
            b_d: 0.065,
            a_l: 0.0227,
            b_l: 0.0,
            table_restitution: 0.93,
            table_friction: 0.25,
        }
    }

    /// Checks every field against its physical range.
    pub fn validate(&self) -> Result<(), Error> {
        let positive = |name: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidParameter {
                    name,
                    value,
                    reason: "must be finite and > 0",
                })
            }
        };
        let non_negative = |name: &'static str, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidParameter {
                    name,
                    value,
                    reason: "must be finite and >= 0",
                })
            }
        };
        non_negative("rho", self.rho)?;
        positive("r", self.r)?;
        positive("m", self.m)?;
        non_negative("g", self.g)?;
        non_negative("a_d", self.a_d)?;
        non_negative("b_d", self.b_d)?;
        if !self.a_l.is_finite() {
            return Err(Error::InvalidParameter {
                name: "a_l",
                value: self.a_l,
                reason: "must be finite",
            });
        }
        if !self.b_l.is_finite() {
            return Err(Error::InvalidParameter {
                name: "b_l",
                value: self.b_l,
                reason: "must be finite",
            });
        }
        if !(self.table_restitution.is_finite() && (0.0..=1.0).contains(&self.table_restitution)) {
            return Err(Error::InvalidParameter {
                name: "table_restitution",
                value: self.table_restitution,
                reason: "must lie in [0, 1]",
            });
        }
        non_negative("table_friction", self.table_friction)?;
        Ok(())
    }

    /// The drag factor k_d of eq. (2a) for a spin-axis factor `f` (eq. 3), 1/m.
    pub fn k_d(&self, f: f64) -> f64 {
        self.rho * core::f64::consts::PI * self.r * self.r * (self.a_d + self.b_d * f)
            / (2.0 * self.m)
    }

    /// The lift factor k_l of eq. (2b) for a spin-axis factor `f` (eq. 3), dimensionless.
    pub fn k_l(&self, f: f64) -> f64 {
        self.rho * 4.0 * core::f64::consts::PI * self.r.powi(3) * (self.a_l + self.b_l * f) / self.m
    }

    /// Liu et al. (2012)'s constant drag parameter c_d of eq. (6), 1/m: the full model's
    /// drag factor at f = 1 (parameters.md), 0.15705 1/m for the preset.
    pub fn liu_c_d(&self) -> f64 {
        self.k_d(1.0)
    }
}
