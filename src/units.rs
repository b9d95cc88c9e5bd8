//! The internal unit system: lengths in millimetres, angles in radians (degrees only at the file
//! boundary), pressures in kPa, moduli in MPa, axes x along the actuator, y across it, y up.
//!
//! Values that enter the numerics go through these constructors, which refuse non-finite or
//! out-of-range input, so a kernel never has to ask whether its tolerance is positive.

use std::fmt;

/// A strictly positive, finite tolerance in millimetres (e.g. a chord error).
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Tolerance(f64);

impl Tolerance {
    /// Returns `None` unless `mm` is finite and > 0.
    pub fn from_mm(mm: f64) -> Option<Self> {
        (mm.is_finite() && mm > 0.0).then_some(Self(mm))
    }
    pub fn mm(self) -> f64 {
        self.0
    }
}

impl fmt::Display for Tolerance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} mm", self.0)
    }
}

/// Degrees to radians.
pub fn deg_to_rad(deg: f64) -> f64 {
    deg.to_radians()
}

/// Radians to degrees.
pub fn rad_to_deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Wraps an axial angle (a direction without sign, period pi) into [-pi/2, pi/2).
pub fn wrap_axial(theta: f64) -> f64 {
    let p = std::f64::consts::PI;
    let mut t = (theta + p / 2.0).rem_euclid(p) - p / 2.0;
    if t >= p / 2.0 {
        t -= p;
    }
    t
}

/// Kilopascals to megapascals (N/mm^2): the stress unit that goes with mm.
pub fn kpa_to_mpa(kpa: f64) -> f64 {
    kpa * 1e-3
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn tolerance_refuses_bad_values() {
        assert!(Tolerance::from_mm(0.0).is_none());
        assert!(Tolerance::from_mm(-1.0).is_none());
        assert!(Tolerance::from_mm(f64::NAN).is_none());
        assert!(Tolerance::from_mm(f64::INFINITY).is_none());
        assert_eq!(Tolerance::from_mm(0.05).unwrap().mm(), 0.05);
    }

    #[test]
    fn axial_wrap_is_periodic_in_pi() {
        for k in -3..=3 {
            let t = 0.3 + k as f64 * PI;
            assert!((wrap_axial(t) - 0.3).abs() < 1e-12);
        }
        assert!((wrap_axial(PI / 2.0) + PI / 2.0).abs() < 1e-12);
    }
}
