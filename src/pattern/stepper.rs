//! The reaction-diffusion time stepper: a conservative, symmetric discretisation of the
//! anisotropic diffusion with a spatially varying tensor, and explicit (forward Euler) steps,
//! parallel over row bands.
//!
//! # Discretisation
//!
//! Cell-centred grid, `nx` x `ny` active cells of `hx` x `hy` mm, padded by one inactive cell on
//! every side; cells inside the valve zone are inactive too. Each species' tensor is split into
//! an isotropic part and a positive semi-definite remainder:
//!
//! ```text
//! D = W I + (L - W) a      = W I + c a          if L >= W  (c = L - W >= 0)
//!                          = L I + |c| (I - a)  if L <  W  (I - a is PSD because tr a <= 1)
//! ```
//!
//! The isotropic part uses the 5-point stencil with face weights that vanish across inactive
//! cells. The remainder `c T(x)` uses the "vertex" scheme: at every grid vertex the gradient is
//! taken over the 2x2 block of cells around it, and the discrete energy
//! `E = 1/2 sum_v hx hy g_v^T c T_v g_v` (vertices whose four cells are all active) defines the
//! operator `L u = -(1/(hx hy)) dE/du`. Both parts are therefore symmetric, negative
//! semi-definite, conserve mass exactly (constants are in the kernel; no flux crosses the
//! boundary) and never mix the two parts' checkerboard modes badly: the 5-point part damps the
//! 2x2-block gradient's checkerboard null space.
//!
//! # Stability
//!
//! With `G_v G_v^T = diag(1/hx^2, 1/hy^2)` for the block gradient, the spectral radius obeys the
//! exact bound `rho <= 4 W (1/hx^2 + 1/hy^2) + 4 |c| max lambda(T) max(1/hx^2, 1/hy^2)`, tight for
//! axis-aligned fibres. Forward Euler is stable for `dt < 2 / rho`; the stepper uses
//! `dt = cfl * 2 / rho_max` with `cfl < 1` (validated), so it cannot blow up from diffusion. The
//! reaction terms' rates are below 0.1 per time unit, far inside that limit.
//!
//! # Performance
//!
//! State in f32 (structure of arrays), one pass per step: each row band keeps a rolling pair of
//! vertex-flux rows, so every vertex is evaluated once per step and each cell reads its 3x3
//! neighbourhood from cache. Per cell and step the stepper moves 8 bytes of state in, 8 out, 12
//! bytes of tensor and 1 of mask (29 bytes; BENCHMARKS.md compares this with the measured memory
//! bandwidth). Results do not depend on the number of threads: every cell is computed by the
//! same sequence of floating-point operations.

use std::sync::atomic::{AtomicUsize, Ordering};

use super::model::KondoParams;
use crate::field::Tensor2;

/// Which positive semi-definite tensor a species' anisotropic part uses.
#[derive(Debug, Clone, Copy, PartialEq)]
enum TensorKind {
    /// `a(x)`
    A,
    /// `I - a(x)`
    Complement,
}

/// One species' diffusion: isotropic coefficient and optional anisotropic remainder.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SpeciesDiffusion {
    iso: f64,
    aniso: Option<(TensorKind, f64)>,
}

impl SpeciesDiffusion {
    fn new(w: f64, l: f64) -> Self {
        let c = l - w;
        if c.abs() <= 1e-15 * w.abs().max(1e-300) {
            Self { iso: w, aniso: None }
        } else if c > 0.0 {
            Self { iso: w, aniso: Some((TensorKind::A, c)) }
        } else {
            Self { iso: l, aniso: Some((TensorKind::Complement, -c)) }
        }
    }
}

/// Per-vertex tensor arrays, already multiplied by the geometric factors:
/// `m11 = t11 / (4 hx^2)`, `m12 = t12 / (4 hx hy)`, `m22 = t22 / (4 hy^2)`; zero where a vertex
/// touches an inactive cell.
#[derive(Debug, Clone)]
struct VertexTensor {
    m11: Vec<f32>,
    m12: Vec<f32>,
    m22: Vec<f32>,
    /// Largest eigenvalue of the unscaled tensor over active vertices.
    lambda_max: f64,
}

/// The state and coefficients of one reaction-diffusion run.
pub struct Stepper {
    /// Padded dimensions.
    sx: usize,
    sy: usize,
    hx: f64,
    hy: f64,
    u: Vec<f32>,
    v: Vec<f32>,
    un: Vec<f32>,
    vn: Vec<f32>,
    mask: Vec<u8>,
    tensors: Vec<(TensorKind, VertexTensor)>,
    species: [SpeciesDiffusion; 2],
    params: KondoParams,
    dt: f64,
    rho: [f64; 2],
}

/// Coefficients of one species as the kernel uses them (f32).
#[derive(Clone, Copy)]
struct KernelSpecies<'a> {
    kx: f32,
    ky: f32,
    aniso: Option<(&'a VertexTensor, f32)>,
}

impl Stepper {
    /// Sets up a run on `nx` x `ny` active cells. `active(i, j)` says whether cell (i, j) is in
    /// the texture; `tensor_at_vertex(i, j)` gives `a` at the corner (x0 + i hx, y0 + j hy),
    /// for i in 0..=nx, j in 0..=ny. `w_u`, `l_u`, ... are the diffusivities in mm^2 per time unit.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        nx: usize,
        ny: usize,
        hx: f64,
        hy: f64,
        active: impl Fn(usize, usize) -> bool,
        tensor_at_vertex: impl Fn(usize, usize) -> Tensor2,
        diffusivities: (f64, f64, f64, f64),
        params: KondoParams,
    ) -> Self {
        let (sx, sy) = (nx + 2, ny + 2);
        let mut mask = vec![0u8; sx * sy];
        for j in 0..ny {
            for i in 0..nx {
                if active(i, j) {
                    mask[(j + 1) * sx + i + 1] = 1;
                }
            }
        }
        let (wu, lu, wv, lv) = diffusivities;
        let species = [SpeciesDiffusion::new(wu, lu), SpeciesDiffusion::new(wv, lv)];
        let mut tensors: Vec<(TensorKind, VertexTensor)> = Vec::new();
        for s in &species {
            if let Some((kind, _)) = s.aniso {
                if tensors.iter().any(|(k, _)| *k == kind) {
                    continue;
                }
                // Vertex (i, k) in storage sits between storage cells (i, k) .. (i+1, k+1), i.e. at
                // the active-grid corner (i, k).
                let mut vt = VertexTensor {
                    m11: vec![0.0; sx * sy],
                    m12: vec![0.0; sx * sy],
                    m22: vec![0.0; sx * sy],
                    lambda_max: 0.0,
                };
                for k in 0..sy - 1 {
                    for i in 0..sx - 1 {
                        let c = k * sx + i;
                        let all = mask[c] & mask[c + 1] & mask[c + sx] & mask[c + sx + 1];
                        if all == 0 {
                            continue;
                        }
                        let a = tensor_at_vertex(i, k);
                        let t = match kind {
                            TensorKind::A => a,
                            TensorKind::Complement => Tensor2 { a11: 1.0 - a.a11, a12: -a.a12, a22: 1.0 - a.a22 },
                        };
                        vt.lambda_max = vt.lambda_max.max(t.eigenvalues().0);
                        vt.m11[c] = (t.a11 / (4.0 * hx * hx)) as f32;
                        vt.m12[c] = (t.a12 / (4.0 * hx * hy)) as f32;
                        vt.m22[c] = (t.a22 / (4.0 * hy * hy)) as f32;
                    }
                }
                tensors.push((kind, vt));
            }
        }
        let mut st = Self {
            sx,
            sy,
            hx,
            hy,
            u: vec![0.0; sx * sy],
            v: vec![0.0; sx * sy],
            un: vec![0.0; sx * sy],
            vn: vec![0.0; sx * sy],
            mask,
            tensors,
            species,
            params,
            dt: 0.0,
            rho: [0.0; 2],
        };
        st.rho = [st.spectral_bound(0), st.spectral_bound(1)];
        st
    }

    fn tensor(&self, kind: TensorKind) -> &VertexTensor {
        &self.tensors.iter().find(|(k, _)| *k == kind).expect("tensor built for every anisotropic species").1
    }

    /// Upper bound of the diffusion operator's spectral radius for species `s` (0 = U, 1 = V).
    fn spectral_bound(&self, s: usize) -> f64 {
        let sp = self.species[s];
        let (ix2, iy2) = (1.0 / (self.hx * self.hx), 1.0 / (self.hy * self.hy));
        let mut rho = 4.0 * sp.iso * (ix2 + iy2);
        if let Some((kind, c)) = sp.aniso {
            rho += 4.0 * c * self.tensor(kind).lambda_max * ix2.max(iy2);
        }
        rho
    }

    /// The explicit stability limit `2 / rho_max`.
    pub fn stability_limit(&self) -> f64 {
        2.0 / self.rho[0].max(self.rho[1]).max(1e-300)
    }

    /// Sets the time step; refuses one at or past the stability limit.
    pub fn set_dt(&mut self, dt: f64) -> Result<(), f64> {
        let lim = self.stability_limit();
        if !(dt > 0.0 && dt < lim) {
            return Err(lim);
        }
        self.dt = dt;
        Ok(())
    }

    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Fills the state: `u(i, j)`, `v(i, j)` for active cells; inactive cells hold 0.
    pub fn set_state(&mut self, u: impl Fn(usize, usize) -> (f32, f32)) {
        for j in 0..self.sy - 2 {
            for i in 0..self.sx - 2 {
                let c = (j + 1) * self.sx + i + 1;
                if self.mask[c] != 0 {
                    let (a, b) = u(i, j);
                    self.u[c] = a;
                    self.v[c] = b;
                }
            }
        }
    }

    /// U of the active grid, row-major (inactive cells 0).
    pub fn u_active(&self) -> Vec<f32> {
        let (nx, ny) = (self.sx - 2, self.sy - 2);
        let mut out = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            out.extend_from_slice(&self.u[(j + 1) * self.sx + 1..(j + 1) * self.sx + 1 + nx]);
        }
        out
    }

    /// V of the active grid, row-major.
    pub fn v_active(&self) -> Vec<f32> {
        let (nx, ny) = (self.sx - 2, self.sy - 2);
        let mut out = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            out.extend_from_slice(&self.v[(j + 1) * self.sx + 1..(j + 1) * self.sx + 1 + nx]);
        }
        out
    }

    /// True when every value is finite.
    pub fn is_finite(&self) -> bool {
        self.u.iter().chain(&self.v).all(|x| x.is_finite())
    }

    /// Bytes moved per active-cell update by one step (state in and out, tensors, mask).
    pub fn bytes_per_cell_update(&self) -> usize {
        16 + 12 * self.tensors.len() + 1
    }

    fn kernel_species(&self, s: usize) -> KernelSpecies<'_> {
        kernel_species(self.species[s], &self.tensors, self.hx, self.hy)
    }

    /// Advances `n` steps. With `reaction = false` only diffusion acts (used by the tests).
    pub fn run(&mut self, n: usize, reaction: bool) {
        if n == 0 {
            return;
        }
        let (sx, ny) = (self.sx, self.sy - 2);
        let threads = rayon::current_num_threads().clamp(1, (ny / 4).max(1));
        let ks = [
            kernel_species(self.species[0], &self.tensors, self.hx, self.hy),
            kernel_species(self.species[1], &self.tensors, self.hx, self.hy),
        ];
        let p = &self.params;
        let r = ReactionF32 {
            au: p.a_u as f32,
            bu: p.b_u as f32,
            cu: p.c_u as f32,
            du: p.d_u as f32,
            av: p.a_v as f32,
            bv: p.b_v as f32,
            cv: p.c_v as f32,
            dv: p.d_v as f32,
            fmax: p.f_max as f32,
            gmax: p.g_max as f32,
            on: reaction,
        };
        let dt = self.dt as f32;
        let mask = &self.mask[..];
        if threads == 1 || sx * ny < 8_192 {
            for _ in 0..n {
                let (un, vn) = (&mut self.un[sx..sx * (ny + 1)], &mut self.vn[sx..sx * (ny + 1)]);
                band_kernel(&self.u, &self.v, mask, sx, 1, ny, &ks, &r, dt, un, vn);
                std::mem::swap(&mut self.u, &mut self.un);
                std::mem::swap(&mut self.v, &mut self.vn);
            }
            return;
        }
        // A persistent team of `threads` threads, each owning a fixed band of rows, stepping in
        // lock-step with a spin barrier: waking a thread pool every step costs more than a small
        // grid's step. Safety: during a step every thread reads the source buffers (shared, not
        // written by anyone) and writes only its own rows of the destination buffers (disjoint);
        // the barrier's acquire/release orders one step's writes before the next step's reads;
        // the slices of a step are dropped before its barrier.
        let len = self.u.len();
        let bufs =
            Buffers { u: [self.u.as_mut_ptr(), self.un.as_mut_ptr()], v: [self.v.as_mut_ptr(), self.vn.as_mut_ptr()] };
        let barrier = SpinBarrier::new(threads);
        let bufs = &bufs;
        let worker = |t: usize| {
            let j0 = 1 + t * ny / threads;
            let j1 = 1 + (t + 1) * ny / threads;
            for step in 0..n {
                let (src, dst) = (step % 2, 1 - step % 2);
                {
                    // SAFETY: see above; `j0 * sx .. j1 * sx` lies inside the buffers of `len`.
                    let (u, v, un, vn) = unsafe {
                        (
                            std::slice::from_raw_parts(bufs.u[src] as *const f32, len),
                            std::slice::from_raw_parts(bufs.v[src] as *const f32, len),
                            std::slice::from_raw_parts_mut(bufs.u[dst].add(j0 * sx), (j1 - j0) * sx),
                            std::slice::from_raw_parts_mut(bufs.v[dst].add(j0 * sx), (j1 - j0) * sx),
                        )
                    };
                    band_kernel(u, v, mask, sx, j0, j1 - j0, &ks, &r, dt, un, vn);
                }
                barrier.wait();
            }
        };
        std::thread::scope(|scope| {
            for t in 1..threads {
                let w = &worker;
                scope.spawn(move || w(t));
            }
            worker(0);
        });
        if n % 2 == 1 {
            std::mem::swap(&mut self.u, &mut self.un);
            std::mem::swap(&mut self.v, &mut self.vn);
        }
    }

    /// Applies the diffusion operator of species `s` to a padded field (for tests): returns
    /// `div(D grad f)` at every storage cell.
    pub fn apply_diffusion(&self, s: usize, f: &[f32]) -> Vec<f32> {
        let ks = self.kernel_species(s);
        let mut out = vec![0.0f32; f.len()];
        let sx = self.sx;
        let mut a_prev = vec![0.0f32; sx];
        let mut b_prev = vec![0.0f32; sx];
        let mut a_cur = vec![0.0f32; sx];
        let mut b_cur = vec![0.0f32; sx];
        if let Some((t, c)) = ks.aniso {
            vertex_row(f, t, c, sx, 0, &mut a_prev, &mut b_prev);
        }
        for j in 1..self.sy - 1 {
            if let Some((t, c)) = ks.aniso {
                vertex_row(f, t, c, sx, j, &mut a_cur, &mut b_cur);
            }
            for i in 1..sx - 1 {
                let k = j * sx + i;
                if self.mask[k] == 0 {
                    continue;
                }
                let m = |q: usize| self.mask[q] as f32;
                let lap = ks.kx * (m(k + 1) * (f[k + 1] - f[k]) + m(k - 1) * (f[k - 1] - f[k]))
                    + ks.ky * (m(k + sx) * (f[k + sx] - f[k]) + m(k - sx) * (f[k - sx] - f[k]));
                let vert = a_cur[i] - b_cur[i - 1] + b_prev[i] - a_prev[i - 1];
                out[k] = lap + vert;
            }
            std::mem::swap(&mut a_prev, &mut a_cur);
            std::mem::swap(&mut b_prev, &mut b_cur);
        }
        out
    }

    /// Padded storage size and a copy of the padded U (for tests).
    pub fn padded_u(&self) -> (usize, usize, Vec<f32>, Vec<u8>) {
        (self.sx, self.sy, self.u.clone(), self.mask.clone())
    }

    /// Replaces U by a padded field (for tests).
    pub fn set_padded_u(&mut self, f: &[f32]) {
        self.u.copy_from_slice(f);
    }
}

fn kernel_species(sp: SpeciesDiffusion, tensors: &[(TensorKind, VertexTensor)], hx: f64, hy: f64) -> KernelSpecies<'_> {
    KernelSpecies {
        kx: (sp.iso / (hx * hx)) as f32,
        ky: (sp.iso / (hy * hy)) as f32,
        aniso: sp.aniso.map(|(kind, c)| {
            let t = &tensors.iter().find(|(k, _)| *k == kind).expect("tensor built for every anisotropic species").1;
            (t, c as f32)
        }),
    }
}

/// Raw pointers to the two state buffers of each species, shared by the stepping team.
struct Buffers {
    u: [*mut f32; 2],
    v: [*mut f32; 2],
}

// SAFETY: the team accesses the buffers under the discipline documented in `Stepper::run`.
unsafe impl Sync for Buffers {}

/// A sense-counting spin barrier for a team no larger than the number of cores.
struct SpinBarrier {
    n: usize,
    count: AtomicUsize,
    generation: AtomicUsize,
}

impl SpinBarrier {
    fn new(n: usize) -> Self {
        Self { n, count: AtomicUsize::new(0), generation: AtomicUsize::new(0) }
    }

    fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.count.fetch_add(1, Ordering::AcqRel) + 1 == self.n {
            self.count.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
        } else {
            let mut spins = 0u32;
            while self.generation.load(Ordering::Acquire) == generation {
                spins = spins.saturating_add(1);
                if spins < 20_000 {
                    std::hint::spin_loop();
                } else {
                    std::thread::yield_now();
                }
            }
        }
    }
}

#[derive(Clone, Copy)]
struct ReactionF32 {
    au: f32,
    bu: f32,
    cu: f32,
    du: f32,
    av: f32,
    bv: f32,
    cv: f32,
    dv: f32,
    fmax: f32,
    gmax: f32,
    on: bool,
}

/// Vertex fluxes of vertex row `k` (between storage rows k and k+1): `a[i] = P + Q`,
/// `b[i] = P - Q` with `P = m11 dx + m12 dy`, `Q = m12 dx + m22 dy` (times c), where `dx`, `dy` are
/// the 2x2-block differences around vertex (i, k).
#[inline]
fn vertex_row(f: &[f32], t: &VertexTensor, c: f32, sx: usize, k: usize, a: &mut [f32], b: &mut [f32]) {
    let r0 = &f[k * sx..(k + 1) * sx];
    let r1 = &f[(k + 1) * sx..(k + 2) * sx];
    let m11 = &t.m11[k * sx..(k + 1) * sx];
    let m12 = &t.m12[k * sx..(k + 1) * sx];
    let m22 = &t.m22[k * sx..(k + 1) * sx];
    let n = sx - 1;
    let (a, b) = (&mut a[..n], &mut b[..n]);
    let (r0l, r0r, r1l, r1r) = (&r0[..n], &r0[1..n + 1], &r1[..n], &r1[1..n + 1]);
    let (m11, m12, m22) = (&m11[..n], &m12[..n], &m22[..n]);
    for i in 0..n {
        let (ua, ub, uc, ud) = (r0l[i], r0r[i], r1l[i], r1r[i]);
        let dx = (ub + ud) - (ua + uc);
        let dy = (uc + ud) - (ua + ub);
        let p = c * (m11[i] * dx + m12[i] * dy);
        let q = c * (m12[i] * dx + m22[i] * dy);
        a[i] = p + q;
        b[i] = p - q;
    }
}

/// The rows one output row reads: centre, down and up rows of U, V and the mask, and the
/// previous (below) and current (above) vertex-flux rows of each species.
struct RowRefs<'a> {
    uc: &'a [f32],
    ud: &'a [f32],
    uu: &'a [f32],
    vc: &'a [f32],
    vd: &'a [f32],
    vu: &'a [f32],
    mc: &'a [u8],
    md: &'a [u8],
    mu: &'a [u8],
    uap: &'a [f32],
    ubp: &'a [f32],
    uac: &'a [f32],
    ubc: &'a [f32],
    vap: &'a [f32],
    vbp: &'a [f32],
    vac: &'a [f32],
    vbc: &'a [f32],
}

/// One output row, specialised on which species have an anisotropic part and on whether the
/// reaction acts, so the hot loop has no branches. Every input is re-sliced to the interior
/// length first, which lets the compiler drop the bounds checks and vectorise.
#[inline(always)]
fn row_update<const AU: bool, const AV: bool, const R: bool>(
    w: &RowRefs,
    ks: &[KernelSpecies; 2],
    r: &ReactionF32,
    dt: f32,
    out_u: &mut [f32],
    out_v: &mut [f32],
) {
    let sx = w.uc.len();
    let m = sx - 2;
    let (kux, kuy, kvx, kvy) = (ks[0].kx, ks[0].ky, ks[1].kx, ks[1].ky);
    fn centre(x: &[f32], m: usize) -> &[f32] {
        &x[1..m + 1]
    }
    fn left(x: &[f32], m: usize) -> &[f32] {
        &x[0..m]
    }
    fn right(x: &[f32], m: usize) -> &[f32] {
        &x[2..m + 2]
    }
    let c = |x| centre(x, m);
    let l = |x| left(x, m);
    let rr = |x| right(x, m);
    let (uc, ul, ur, ud, uu) = (c(w.uc), l(w.uc), rr(w.uc), c(w.ud), c(w.uu));
    let (vc, vl, vr, vd, vu) = (c(w.vc), l(w.vc), rr(w.vc), c(w.vd), c(w.vu));
    let (mc, ml, mr, md, mu) = (&w.mc[1..m + 1], &w.mc[0..m], &w.mc[2..m + 2], &w.md[1..m + 1], &w.mu[1..m + 1]);
    let (uac, ubc_l, ubp, uap_l) = (c(w.uac), l(w.ubc), c(w.ubp), l(w.uap));
    let (vac, vbc_l, vbp, vap_l) = (c(w.vac), l(w.vbc), c(w.vbp), l(w.vap));
    let (ou, ov) = (&mut out_u[1..m + 1], &mut out_v[1..m + 1]);
    for i in 0..m {
        let mm = mc[i] as f32;
        let (fl, fr, fd, fu) = (ml[i] as f32, mr[i] as f32, md[i] as f32, mu[i] as f32);
        let (u0, v0) = (uc[i], vc[i]);
        let mut du = kux * (fr * (ur[i] - u0) + fl * (ul[i] - u0)) + kuy * (fu * (uu[i] - u0) + fd * (ud[i] - u0));
        let mut dv = kvx * (fr * (vr[i] - v0) + fl * (vl[i] - v0)) + kvy * (fu * (vu[i] - v0) + fd * (vd[i] - v0));
        if AU {
            du += uac[i] - ubc_l[i] + ubp[i] - uap_l[i];
        }
        if AV {
            dv += vac[i] - vbc_l[i] + vbp[i] - vap_l[i];
        }
        if R {
            let f = (r.au * u0 + r.bu * v0 + r.cu).max(0.0).min(r.fmax);
            let g = (r.av * u0 + r.bv * v0 + r.cv).max(0.0).min(r.gmax);
            du += f - r.du * u0;
            dv += g - r.dv * v0;
        }
        ou[i] = u0 + mm * dt * du;
        ov[i] = v0 + mm * dt * dv;
    }
}

/// Updates the storage rows `j0 .. j0 + rows` into `un`, `vn` (which start at row j0).
#[allow(clippy::too_many_arguments)]
fn band_kernel(
    u: &[f32],
    v: &[f32],
    mask: &[u8],
    sx: usize,
    j0: usize,
    rows: usize,
    ks: &[KernelSpecies; 2],
    r: &ReactionF32,
    dt: f32,
    un: &mut [f32],
    vn: &mut [f32],
) {
    let zero = vec![0.0f32; sx];
    let mut bufs: [[Vec<f32>; 4]; 2] = Default::default();
    for (s, k) in ks.iter().enumerate() {
        if let Some((t, c)) = k.aniso {
            bufs[s] = [vec![0.0; sx], vec![0.0; sx], vec![0.0; sx], vec![0.0; sx]];
            let f = if s == 0 { u } else { v };
            let [ap, bp, _, _] = &mut bufs[s];
            vertex_row(f, t, c, sx, j0 - 1, ap, bp);
        }
    }
    for jr in 0..rows {
        let j = j0 + jr;
        for (s, k) in ks.iter().enumerate() {
            if let Some((t, c)) = k.aniso {
                let f = if s == 0 { u } else { v };
                let [_, _, ac, bc] = &mut bufs[s];
                vertex_row(f, t, c, sx, j, ac, bc);
            }
        }
        let row = j * sx;
        let (uc, ud, uu) = (&u[row..row + sx], &u[row - sx..row], &u[row + sx..row + 2 * sx]);
        let (vc, vd, vu) = (&v[row..row + sx], &v[row - sx..row], &v[row + sx..row + 2 * sx]);
        let (mc, md, mu) = (&mask[row..row + sx], &mask[row - sx..row], &mask[row + sx..row + 2 * sx]);
        let out_u = &mut un[jr * sx..(jr + 1) * sx];
        let out_v = &mut vn[jr * sx..(jr + 1) * sx];
        let pick = |s: usize| -> (&[f32], &[f32], &[f32], &[f32]) {
            if ks[s].aniso.is_some() {
                let [ap, bp, ac, bc] = &bufs[s];
                (&ap[..], &bp[..], &ac[..], &bc[..])
            } else {
                (&zero[..], &zero[..], &zero[..], &zero[..])
            }
        };
        let (uap, ubp, uac, ubc) = pick(0);
        let (vap, vbp, vac, vbc) = pick(1);
        let rows = RowRefs { uc, ud, uu, vc, vd, vu, mc, md, mu, uap, ubp, uac, ubc, vap, vbp, vac, vbc };
        let (out_u, out_v) = (&mut out_u[..], &mut out_v[..]);
        match (ks[0].aniso.is_some(), ks[1].aniso.is_some(), r.on) {
            (true, false, true) => row_update::<true, false, true>(&rows, ks, r, dt, out_u, out_v),
            (true, false, false) => row_update::<true, false, false>(&rows, ks, r, dt, out_u, out_v),
            (false, true, true) => row_update::<false, true, true>(&rows, ks, r, dt, out_u, out_v),
            (false, true, false) => row_update::<false, true, false>(&rows, ks, r, dt, out_u, out_v),
            (true, true, true) => row_update::<true, true, true>(&rows, ks, r, dt, out_u, out_v),
            (true, true, false) => row_update::<true, true, false>(&rows, ks, r, dt, out_u, out_v),
            (false, false, true) => row_update::<false, false, true>(&rows, ks, r, dt, out_u, out_v),
            (false, false, false) => row_update::<false, false, false>(&rows, ks, r, dt, out_u, out_v),
        }
        let n = sx - 1;
        out_u[0] = uc[0];
        out_u[n] = uc[n];
        out_v[0] = vc[0];
        out_v[n] = vc[n];
        for s in 0..2 {
            if ks[s].aniso.is_some() {
                let [ap, bp, ac, bc] = &mut bufs[s];
                std::mem::swap(ap, ac);
                std::mem::swap(bp, bc);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::rng::SplitMix64;

    fn stepper(angle: f64, strength: f64, notch: bool, l: (f64, f64)) -> Stepper {
        let (nx, ny) = (37, 23);
        let p = KondoParams::default();
        Stepper::new(
            nx,
            ny,
            0.9,
            1.1,
            |i, j| !(notch && (5..12).contains(&i) && (8..15).contains(&j)),
            |i, j| Tensor2::from_angle(angle + 0.05 * i as f64 - 0.03 * j as f64, strength),
            (0.3, 0.3 * l.0 * l.0, 0.5, 0.5 * l.1 * l.1),
            p,
        )
    }

    fn random_padded(st: &Stepper, seed: u64) -> Vec<f32> {
        let (sx, sy, _, mask) = st.padded_u();
        let mut r = SplitMix64::new(seed);
        (0..sx * sy).map(|k| if mask[k] != 0 { r.next_signed() as f32 } else { 0.0 }).collect()
    }

    fn dot(a: &[f32], b: &[f32]) -> f64 {
        a.iter().zip(b).map(|(x, y)| *x as f64 * *y as f64).sum()
    }

    use proptest::prelude::*;

    proptest! {
        /// The split D = iso I + c T reproduces D = (L - W) a + W I, and both parts are positive
        /// semi-definite, for any orientation tensor (trace <= 1) and any l.
        #[test]
        fn diffusion_split_is_exact_and_positive(theta in -3.2f64..3.2, s in 0.0f64..1.0, w in 1e-4f64..1.0, l in 0.2f64..4.0) {
            let a = Tensor2::from_angle(theta, s);
            let big_l = l * l * w;
            let sp = SpeciesDiffusion::new(w, big_l);
            let t = match sp.aniso {
                None => Tensor2::ZERO,
                Some((TensorKind::A, c)) => a.scale(c),
                Some((TensorKind::Complement, c)) => Tensor2 { a11: 1.0 - a.a11, a12: -a.a12, a22: 1.0 - a.a22 }.scale(c),
            };
            let d = Tensor2 { a11: sp.iso + t.a11, a12: t.a12, a22: sp.iso + t.a22 };
            let want = a.scale(big_l - w).add(&Tensor2 { a11: w, a12: 0.0, a22: w });
            for (x, y) in [(d.a11, want.a11), (d.a12, want.a12), (d.a22, want.a22)] {
                prop_assert!((x - y).abs() <= 1e-12 * (1.0 + y.abs()));
            }
            prop_assert!(sp.iso > 0.0);
            prop_assert!(t.eigenvalues().1 >= -1e-12);
            prop_assert!(d.eigenvalues().1 > 0.0, "D is positive definite");
        }

        /// Symmetry and negative semi-definiteness for random smooth fields of any strength.
        #[test]
        fn operator_is_symmetric_for_random_fields(theta in -1.6f64..1.6, s in 0.0f64..1.0, l_u in 0.5f64..3.0, seed in 0u64..1000) {
            let st = stepper(theta, s, seed % 2 == 0, (l_u, 1.0 / l_u));
            let x = random_padded(&st, seed);
            let y = random_padded(&st, seed + 1);
            for sp in 0..2 {
                let (lx, ly) = (st.apply_diffusion(sp, &x), st.apply_diffusion(sp, &y));
                let (a, b) = (dot(&y, &lx), dot(&x, &ly));
                prop_assert!((a - b).abs() <= 1e-4 * a.abs().max(b.abs()).max(1.0));
                prop_assert!(dot(&x, &lx) <= 1e-6);
            }
        }
    }

    #[test]
    fn operator_is_symmetric_and_negative_semidefinite() {
        for (l, notch) in [((2.0, 1.0), true), ((1.0, 2.0), false), ((1.5, 0.7), true)] {
            let st = stepper(0.4, 0.9, notch, l);
            for s in 0..2 {
                let x = random_padded(&st, 1);
                let y = random_padded(&st, 2);
                let (lx, ly) = (st.apply_diffusion(s, &x), st.apply_diffusion(s, &y));
                let (a, b) = (dot(&y, &lx), dot(&x, &ly));
                assert!((a - b).abs() <= 1e-4 * a.abs().max(b.abs()).max(1.0), "symmetry {a} vs {b}");
                assert!(dot(&x, &lx) <= 1e-6, "negative semi-definite");
            }
        }
    }

    #[test]
    fn constants_are_in_the_kernel_and_mass_is_conserved() {
        let mut st = stepper(1.0, 1.0, true, (2.0, 1.0));
        let (sx, sy, _, mask) = st.padded_u();
        let ones: Vec<f32> = mask.iter().map(|&m| m as f32).collect();
        for s in 0..2 {
            let l = st.apply_diffusion(s, &ones);
            assert!(l.iter().all(|x| x.abs() < 1e-5));
        }
        // pure diffusion from a random start: mass is constant, energy never increases
        let x = random_padded(&st, 7);
        st.set_padded_u(&x);
        st.set_dt(0.9 * st.stability_limit()).unwrap();
        let mass0: f64 = x.iter().map(|&v| v as f64).sum();
        let mut e_prev = dot(&x, &x);
        for _ in 0..200 {
            st.run(1, false);
            let (_, _, u, _) = st.padded_u();
            let mass: f64 = u.iter().map(|&v| v as f64).sum();
            assert!((mass - mass0).abs() < 1e-3, "mass drift {}", mass - mass0);
            let e = dot(&u, &u);
            assert!(e <= e_prev * (1.0 + 1e-6), "energy grew");
            e_prev = e;
            // inactive cells stay zero
            assert!(u.iter().zip(&mask).all(|(v, m)| *m != 0 || *v == 0.0));
        }
        assert_eq!(sx * sy, x.len());
    }

    #[test]
    fn stability_bound_is_an_upper_bound() {
        let st = stepper(0.0, 1.0, false, (2.0, 1.0));
        // power iteration on the U operator
        let mut x = random_padded(&st, 3);
        let mut rho = 0.0;
        for _ in 0..300 {
            let y = st.apply_diffusion(0, &x);
            let n = dot(&y, &y).sqrt();
            rho = n / dot(&x, &x).sqrt();
            x = y.iter().map(|v| (*v as f64 / n) as f32).collect();
        }
        let bound = st.rho[0];
        assert!(rho <= bound * (1.0 + 1e-4), "rho {rho} > bound {bound}");
        assert!(rho > 0.8 * bound, "bound is loose: {rho} vs {bound}");
        let mut st = st;
        let lim = st.stability_limit();
        assert!(st.set_dt(lim).is_err() && st.set_dt(1.01 * lim).is_err() && st.set_dt(0.99 * lim).is_ok());
    }

    #[test]
    fn thread_count_does_not_change_the_result() {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let (nx, ny) = (300, 90);
                let mut st = Stepper::new(
                    nx,
                    ny,
                    1.0,
                    1.0,
                    |_, _| true,
                    |i, _| Tensor2::from_angle(i as f64 * 0.01, 1.0),
                    KondoParams::default().diffusivities(1.2),
                    KondoParams::default(),
                );
                let mut r = SplitMix64::new(5);
                let noise: Vec<f32> = (0..nx * ny).map(|_| r.next_signed() as f32).collect();
                st.set_state(|i, j| (3.8 * (1.0 + 0.05 * noise[j * nx + i]), 2.875));
                st.set_dt(0.5 * st.stability_limit()).unwrap();
                st.run(50, true);
                st.u_active()
            })
        };
        let (a, b) = (run(1), run(2));
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}
