//! The pressurised inextensible elastica: the cross-section at mid length of a long pillow that
//! inflates by bending, an analytic reference for the shell model (tests/bending_cli.rs) and for
//! CalculiX (tests/calculix_cli.rs), solved by shooting independently of fspa.

/// The composite's plane-stress modulus along the fibres (eq 7 preset: Dyneema 8 GPa, 0.25 mm,
/// on TPU 10 MPa, 0.3 mm, half and half, rule of mixtures, carried by a shell of the TPU's
/// thickness), MPa.
pub fn fibre_modulus() -> f64 {
    let (ef, em, nu, vf) = ((8000.0 * 0.25 + 10.0 * 0.3) / 0.3, 10.0, 0.49, 0.5);
    let e1 = vf * ef + (1.0 - vf) * em;
    let e2 = 1.0 / (vf / ef + (1.0 - vf) / em);
    e1 / (1.0 - nu * nu * e2 / e1)
}

/// The one-face height (mm) of the inextensible elastica of length `s` mm and rigidity `d` N mm
/// under the pressure `p` MPa, hinged at both ends on a line they slide along: with the tangent
/// angle theta(arc), the internal force (p z, f0 - p y) and `d theta'' = -(cos theta F_z - sin
/// theta F_y)`, shot from theta'(0) = 0 for theta = 0 and F_z = 0 at the middle (symmetry).
pub fn elastica_height(d: f64, p: f64, s: f64) -> f64 {
    let n = 2000;
    let shoot = |th0: f64, f0: f64| -> ([f64; 2], f64) {
        let rhs = |u: [f64; 4]| {
            let [th, om, y, z] = u;
            let (fy, fz) = (p * z, f0 - p * y);
            [om, -(th.cos() * fz - th.sin() * fy) / d, th.cos(), th.sin()]
        };
        let h = 0.5 * s / n as f64;
        let mut u = [th0, 0.0, 0.0, 0.0];
        let add = |u: [f64; 4], k: [f64; 4], c: f64| std::array::from_fn::<f64, 4, _>(|i| u[i] + c * k[i]);
        for _ in 0..n {
            let k1 = rhs(u);
            let k2 = rhs(add(u, k1, 0.5 * h));
            let k3 = rhs(add(u, k2, 0.5 * h));
            let k4 = rhs(add(u, k3, h));
            u = std::array::from_fn(|i| u[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        ([u[0], f0 - p * u[2]], u[3])
    };
    let mut q = [0.3, 0.5 * p * s];
    for _ in 0..50 {
        let (r, _) = shoot(q[0], q[1]);
        if r[0].abs().max(r[1].abs() / (p * s)) < 1e-13 {
            break;
        }
        let mut j = [[0.0; 2]; 2];
        for k in 0..2 {
            let dq = 1e-7 * q[k].abs().max(1e-3);
            let mut qk = q;
            qk[k] += dq;
            let (rk, _) = shoot(qk[0], qk[1]);
            for i in 0..2 {
                j[i][k] = (rk[i] - r[i]) / dq;
            }
        }
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let step = [(-r[0] * j[1][1] + r[1] * j[0][1]) / det, (-r[1] * j[0][0] + r[0] * j[1][0]) / det];
        q = [q[0] + step[0], q[1] + step[1]];
    }
    shoot(q[0], q[1]).1
}
