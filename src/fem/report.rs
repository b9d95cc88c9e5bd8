//! The solver's settings and the reports it returns: what each pressure increment and the
//! whole solve did (iterations, rejected steps, cut-backs, where the time went).

use serde::{Deserialize, Serialize};

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SolverSettings {
    /// Relative residual tolerance (against the pressure forces).
    pub tol: f64,
    /// Newton iterations allowed per increment.
    pub max_iterations: usize,
    /// First pressure increment, kPa.
    pub initial_step_kpa: f64,
    /// Smallest increment before giving up, kPa.
    pub min_step_kpa: f64,
    /// Largest increment, kPa.
    pub max_step_kpa: f64,
    /// Outward bump of the faces before the first increment, as a fraction of the smaller sheet
    /// dimension (a flat pillow has no stiffness against pressure).
    pub perturbation: f64,
    /// Include the bending energy.
    pub bending: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tol: 1e-8,
            max_iterations: 200,
            initial_step_kpa: 1.0,
            min_step_kpa: 1e-4,
            max_step_kpa: 10.0,
            perturbation: 1e-3,
            bending: true,
        }
    }
}

/// One attempted pressure increment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    pub p_kpa: f64,
    pub converged: bool,
    pub iterations: usize,
    pub rejected_steps: usize,
    pub residual: f64,
    pub reference: f64,
    pub final_mu: f64,
}

/// What the solver did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct SolveReport {
    pub dofs: usize,
    pub steps: Vec<StepReport>,
    pub cutbacks: usize,
    pub newton_iterations: usize,
    pub factorizations: usize,
    /// Wall time (kept out of the output files, which must not depend on the machine; report.json has it).
    #[serde(skip)]
    pub assemble_seconds: f64,
    #[serde(skip)]
    pub factor_seconds: f64,
    #[serde(skip)]
    pub solve_seconds: f64,
    #[serde(skip)]
    pub total_seconds: f64,
}
