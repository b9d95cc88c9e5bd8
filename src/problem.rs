//! The vocabulary of validation: a [`Problem`] names the field, what is wrong with its value and
//! the fix; [`Problems`] collects every problem of one file so that the user sees them all at once.
//!
//! This module sits below everything that validates (the scene, the pattern model, the planner):
//! it imports nothing of the crate.

use std::fmt;

/// One problem found while validating a user file: the field, what is wrong, and the fix.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Dotted path of the offending field, e.g. `sheet.length_mm`.
    pub field: String,
    /// What is wrong with the value given.
    pub problem: String,
    /// What to write instead.
    pub fix: String,
}

impl Problem {
    pub fn new(field: impl Into<String>, problem: impl Into<String>, fix: impl Into<String>) -> Self {
        Self { field: field.into(), problem: problem.into(), fix: fix.into() }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}. Fix: {}", self.field, self.problem, self.fix)
    }
}

/// A list of problems, displayed one per line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Problems(pub Vec<Problem>);

impl Problems {
    pub fn push(&mut self, field: impl Into<String>, problem: impl Into<String>, fix: impl Into<String>) {
        self.0.push(Problem::new(field, problem, fix));
    }
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    pub fn len(&self) -> usize {
        self.0.len()
    }
    /// Whether a problem about `field` is already listed.
    pub fn mentions(&self, field: &str) -> bool {
        self.0.iter().any(|p| p.field == field)
    }
}

impl From<Problem> for Problems {
    fn from(p: Problem) -> Self {
        Problems(vec![p])
    }
}

impl fmt::Display for Problems {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "  - {p}")?;
        }
        Ok(())
    }
}

/// A number as a message shows it: plain between 1e-4 and 1e7 (and zero), in exponent form
/// outside, so that 1e-12 reads `1e-12` and not as thirteen digits (both the shortest form that
/// reads back as the same number).
pub fn number(v: f64) -> String {
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) { format!("{v}") } else { format!("{v:e}") }
}

/// Pushes a problem unless `value` is finite and in `[min, max]`; returns whether it is.
pub fn check_range(p: &mut Problems, field: &str, value: f64, min: f64, max: f64, unit: &str, fix: &str) -> bool {
    if !value.is_finite() {
        p.push(field, format!("is {value}, not a finite number"), fix);
        false
    } else if value < min || value > max {
        let (v, lo, hi) = (number(value), number(min), number(max));
        p.push(field, format!("is {v}{unit}, outside the accepted range {lo}..{hi}{unit}"), fix);
        false
    } else {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_problems_show_tiny_and_huge_numbers_in_exponent_form() {
        assert_eq!(number(20.0), "20");
        assert_eq!(number(0.3), "0.3");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-1.5), "-1.5");
        assert_eq!(number(1e-12), "1e-12");
        assert_eq!(number(1e-300), "1e-300");
        assert_eq!(number(2.5e9), "2.5e9");
        for v in [1e-12, 1e-300, 2.5e9, 0.3, 123.456] {
            assert_eq!(number(v).parse::<f64>().unwrap(), v, "reads back");
        }
        let mut p = Problems::default();
        assert!(!check_range(&mut p, "materials.soft.bending_rigidity_nmm", 1e-300, 1e-9, 1e4, " N mm", "fix it"));
        let text = p.to_string();
        assert!(text.contains("is 1e-300 N mm, outside the accepted range 1e-9..10000 N mm"), "{text}");
        assert!(text.len() < 200, "{text}");
    }
}
