//! Physical and servo parameters of the two-link arm (SPEC §1.2–§1.3).

use serde::{Deserialize, Serialize};

/// Everything that defines the arm's dynamics and its PD servo. Every field has the
/// SPEC default; [`ArmParams::validate`] rejects values that make the model meaningless.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "ArmFields")]
pub struct ArmParams {
    /// Length of link 1 (shoulder to elbow), m. Default 0.5.
    pub l1: f64,
    /// Length of link 2 (elbow to end-effector), m. Default 0.5.
    pub l2: f64,
    /// Mass of link 1, kg. Default 1.0.
    pub m1: f64,
    /// Mass of link 2, kg. Default 1.0.
    pub m2: f64,
    /// Distance from the shoulder to link 1's centre of mass, m. Default 0.25.
    pub lc1: f64,
    /// Distance from the elbow to link 2's centre of mass, m. Default 0.25.
    pub lc2: f64,
    /// Moment of inertia of link 1 about its centre of mass, kg·m². Default m1·l1²/12
    /// (with the m1 and l1 given).
    pub i1: f64,
    /// Moment of inertia of link 2 about its centre of mass, kg·m². Default m2·l2²/12
    /// (with the m2 and l2 given).
    pub i2: f64,
    /// Gravitational acceleration along −y, m/s². Default 9.81.
    pub g: f64,
    /// Proportional servo gains [joint 1, joint 2], N·m/rad. Default [80, 15].
    pub k1: [f64; 2],
    /// Derivative servo gains [joint 1, joint 2], N·m·s/rad. Default [8, 1.5].
    pub k2: [f64; 2],
    /// Control period T_c: one command per joint is held this long, s. Default 0.05.
    pub control_period: f64,
    /// RK4 substep h, s. Default 0.002 (500 Hz); T_c / h must be a whole number.
    pub substep: f64,
}

impl Default for ArmParams {
    fn default() -> Self {
        Self {
            l1: 0.5,
            l2: 0.5,
            m1: 1.0,
            m2: 1.0,
            lc1: 0.25,
            lc2: 0.25,
            i1: 1.0 * 0.5 * 0.5 / 12.0,
            i2: 1.0 * 0.5 * 0.5 / 12.0,
            g: 9.81,
            k1: [80.0, 15.0],
            k2: [8.0, 1.5],
            control_period: 0.05,
            substep: 0.002,
        }
    }
}

/// [`ArmParams`] as read from a file: every field optional. A missing inertia follows the
/// masses and lengths given (I_i = m_i l_i² / 12), as the SPEC's default does.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmFields {
    l1: Option<f64>,
    l2: Option<f64>,
    m1: Option<f64>,
    m2: Option<f64>,
    lc1: Option<f64>,
    lc2: Option<f64>,
    i1: Option<f64>,
    i2: Option<f64>,
    g: Option<f64>,
    k1: Option<[f64; 2]>,
    k2: Option<[f64; 2]>,
    control_period: Option<f64>,
    substep: Option<f64>,
}

impl From<ArmFields> for ArmParams {
    fn from(f: ArmFields) -> Self {
        let d = ArmParams::default();
        let (l1, l2) = (f.l1.unwrap_or(d.l1), f.l2.unwrap_or(d.l2));
        let (m1, m2) = (f.m1.unwrap_or(d.m1), f.m2.unwrap_or(d.m2));
        ArmParams {
            l1,
            l2,
            m1,
            m2,
            lc1: f.lc1.unwrap_or(d.lc1),
            lc2: f.lc2.unwrap_or(d.lc2),
            i1: f.i1.unwrap_or(m1 * l1 * l1 / 12.0),
            i2: f.i2.unwrap_or(m2 * l2 * l2 / 12.0),
            g: f.g.unwrap_or(d.g),
            k1: f.k1.unwrap_or(d.k1),
            k2: f.k2.unwrap_or(d.k2),
            control_period: f.control_period.unwrap_or(d.control_period),
            substep: f.substep.unwrap_or(d.substep),
        }
    }
}

/// A parameter that makes the arm model meaningless: names the field and its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("arm.{field} must be finite, got {value}")]
    NotFinite { field: &'static str, value: f64 },
    #[error("arm.{field} must be positive, got {value}")]
    NotPositive { field: &'static str, value: f64 },
    #[error("arm.{field} must not be negative, got {value}")]
    Negative { field: &'static str, value: f64 },
    #[error(
        "arm.control_period ({period}) must be a whole number of arm.substep ({substep}); \
         the ratio is {ratio}"
    )]
    NotWholeSubsteps { period: f64, substep: f64, ratio: f64 },
    #[error("arm.control_period / arm.substep = {0} substeps; at most 255 are supported")]
    TooManySubsteps(u64),
}

/// The arm's constant coefficients: M11 = a + 2 b cos θ2, M12 = d + b cos θ2, M22 = d, the
/// Coriolis factor h = b sin θ2, gravity G1 = ga sin θ1 + gb sin(θ1+θ2), G2 = gb sin(θ1+θ2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    pub a: f64,
    pub b: f64,
    pub d: f64,
    pub ga: f64,
    pub gb: f64,
}

impl ArmParams {
    /// Checks every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = [
            ("l1", self.l1),
            ("l2", self.l2),
            ("m1", self.m1),
            ("m2", self.m2),
            ("lc1", self.lc1),
            ("lc2", self.lc2),
            ("control_period", self.control_period),
            ("substep", self.substep),
        ];
        let non_negative =
            [("i1", self.i1), ("i2", self.i2), ("k1[0]", self.k1[0]), ("k1[1]", self.k1[1]), ("k2[0]", self.k2[0]), ("k2[1]", self.k2[1])];
        for (field, value) in positive.iter().chain(&non_negative).chain(&[("g", self.g)]) {
            if !value.is_finite() {
                return Err(match *field {
                    // A derived default: name what it was derived from.
                    "i1" if !(self.m1 * self.l1 * self.l1).is_finite() => {
                        ParamError::NotFinite { field: "l1 (m1·l1²/12, the default i1, overflows)", value: self.l1 }
                    }
                    "i2" if !(self.m2 * self.l2 * self.l2).is_finite() => {
                        ParamError::NotFinite { field: "l2 (m2·l2²/12, the default i2, overflows)", value: self.l2 }
                    }
                    _ => ParamError::NotFinite { field, value: *value },
                });
            }
        }
        if let Some(&(field, value)) = positive.iter().find(|(_, v)| *v <= 0.0) {
            return Err(ParamError::NotPositive { field, value });
        }
        if let Some(&(field, value)) = non_negative.iter().find(|(_, v)| *v < 0.0) {
            return Err(ParamError::Negative { field, value });
        }
        let ratio = self.control_period / self.substep;
        let n = ratio.round();
        if n < 1.0 || (ratio - n).abs() > 1e-9 * n {
            return Err(ParamError::NotWholeSubsteps { period: self.control_period, substep: self.substep, ratio });
        }
        if n > 255.0 {
            return Err(ParamError::TooManySubsteps(n as u64));
        }
        Ok(())
    }

    /// The constant parts of the dynamics (SPEC §1.2), computed once for both twins — the f64
    /// reference and the f32 lane kernel — so that neither writes the formulas again.
    pub fn coefficients(&self) -> Coefficients {
        Coefficients {
            a: self.m1 * self.lc1 * self.lc1 + self.m2 * (self.l1 * self.l1 + self.lc2 * self.lc2) + self.i1 + self.i2,
            b: self.m2 * self.l1 * self.lc2,
            d: self.m2 * self.lc2 * self.lc2 + self.i2,
            ga: (self.m1 * self.lc1 + self.m2 * self.l1) * self.g,
            gb: self.m2 * self.lc2 * self.g,
        }
    }

    /// RK4 substeps per control period, T_c / h (25 by default). Assumes a validated set.
    pub fn substeps(&self) -> u32 {
        (self.control_period / self.substep).round() as u32
    }

    /// Total mechanical energy T + V (J) of state z = [θ1, θ̇1, θ2, θ̇2]; V = 0 with both
    /// centres of mass at the shoulder's height. Conserved when the servo is off.
    pub fn energy(&self, z: &[f64; 4]) -> f64 {
        let [th1, thd1, th2, thd2] = *z;
        let (m11, m12, m22) = self.mass_matrix(th2);
        let kinetic = 0.5 * (m11 * thd1 * thd1 + 2.0 * m12 * thd1 * thd2 + m22 * thd2 * thd2);
        let potential = -(self.m1 * self.lc1 + self.m2 * self.l1) * self.g * th1.cos() - self.m2 * self.lc2 * self.g * (th1 + th2).cos();
        kinetic + potential
    }

    /// The mass matrix entries (M11, M12 = M21, M22) at elbow angle θ2 (SPEC §1.2).
    pub fn mass_matrix(&self, th2: f64) -> (f64, f64, f64) {
        let c2 = th2.cos();
        let m11 = self.m1 * self.lc1 * self.lc1
            + self.m2 * (self.l1 * self.l1 + self.lc2 * self.lc2 + 2.0 * self.l1 * self.lc2 * c2)
            + self.i1
            + self.i2;
        let m12 = self.m2 * (self.lc2 * self.lc2 + self.l1 * self.lc2 * c2) + self.i2;
        let m22 = self.m2 * self.lc2 * self.lc2 + self.i2;
        (m11, m12, m22)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_give_25_substeps() {
        let p = ArmParams::default();
        p.validate().unwrap();
        assert_eq!(p.substeps(), 25);
    }

    #[test]
    fn each_bad_field_is_named() {
        let bad = |f: fn(&mut ArmParams)| {
            let mut p = ArmParams::default();
            f(&mut p);
            p.validate().unwrap_err().to_string()
        };
        assert!(bad(|p| p.m1 = -1.0).contains("arm.m1 must be positive"));
        assert!(bad(|p| p.l2 = 0.0).contains("arm.l2 must be positive"));
        assert!(bad(|p| p.g = f64::NAN).contains("arm.g must be finite"));
        // An overflowing default inertia is blamed on the length it comes from.
        assert!(bad(|p| {
            p.l1 = 1e308;
            p.i1 = f64::INFINITY;
        })
        .contains("arm.l1"));
        assert!(bad(|p| p.k2[1] = -0.5).contains("arm.k2[1]"));
        assert!(bad(|p| p.substep = 0.003).contains("whole number"));
        assert!(bad(|p| p.control_period = 0.001).contains("whole number"));
    }
}
