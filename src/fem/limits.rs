//! The solver's size limits, which scenes are checked against before anything is built.
//!
//! The limit follows a measured memory model (benches/memory.sh, BENCHMARKS.md "Peak memory of
//! a solve"): the peak resident set of `fspa simulate` on a 300 x 40 mm two-face pillow was
//! 26.8, 77.6, 281 and 660 MB at 480, 1920, 7680 and 18 750 cells per face (2448 to 84 720
//! dofs), linear in the cells above a base: about 7.8 KB per dof, 34.3 KB per cell of a face,
//! the sparse Cholesky factor's fill growing no faster than the size over that range.

/// Memory of a solve apart from its mesh (the program, the texture grid), bytes.
pub const SIM_BASE_BYTES: f64 = 18e6;
/// Memory a solve needs per cell of one face (both faces, the matrix pattern, values, factor),
/// bytes.
pub const SIM_BYTES_PER_CELL: f64 = 34_300.0;
/// The memory a solve may take, bytes: 2 GB, which any machine that runs fspa has free.
pub const SIM_MEMORY_BUDGET: f64 = 2e9;
/// Most cells per face the simulation accepts: what the budget holds by the memory model.
pub const MAX_SIM_CELLS: f64 = (SIM_MEMORY_BUDGET - SIM_BASE_BYTES) / SIM_BYTES_PER_CELL;

/// Estimated peak memory of a solve on a mesh of `cells` cells per face, bytes.
pub fn sim_bytes(cells: f64) -> f64 {
    SIM_BASE_BYTES + SIM_BYTES_PER_CELL * cells
}
