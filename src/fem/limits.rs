//! The solver's size limits, which scenes are checked against before anything is built.
//!
//! The limit follows a measured memory model (benches/memory.sh, BENCHMARKS.md "Peak memory of
//! a solve"): the peak resident set of `fspa simulate` on a 300 x 40 mm two-face pillow was
//! 38.9, 116, 402 and 976 MiB at 480, 1920, 7680 and 18 750 cells per face (2448 to 84 720
//! dofs), linear in the cells above a base: about 55 KB per cell of a face (12 KB per dof), the
//! sparse Cholesky factor's fill, the tangent's lower side (values and the map of every
//! assembled entry; the bending stencils couple each node with two rings of neighbours) growing
//! no faster than the size over that range. The model's constants lie above every measured point.

/// Memory of a solve apart from its mesh (the program, the texture grid), bytes.
pub const SIM_BASE_BYTES: f64 = 20e6;
/// Memory a solve needs per cell of one face (both faces, the matrix pattern, values, factor),
/// bytes.
pub const SIM_BYTES_PER_CELL: f64 = 54_600.0;
/// The memory a solve may take, bytes: 4 GB (a scene is also refused where the machine it runs
/// on has less available, `pipeline::plan`).
pub const SIM_MEMORY_BUDGET: f64 = 4e9;
/// Most cells per face the simulation accepts: what the budget holds by the memory model.
pub const MAX_SIM_CELLS: f64 = (SIM_MEMORY_BUDGET - SIM_BASE_BYTES) / SIM_BYTES_PER_CELL;

/// Estimated peak memory of a solve on a mesh of `cells` cells per face, bytes.
pub fn sim_bytes(cells: f64) -> f64 {
    SIM_BASE_BYTES + SIM_BYTES_PER_CELL * cells
}
