//! What each stage says on the console when it is done: one line per face, target or case, with
//! the numbers an operator checks first. `-v` adds the details (grids, steps, keys).

use crate::pipeline::verify::Verification;
use crate::pipeline::{
    CamOutcome, EmbroideryOutcome, FaceOutcome, LawOutcome, OptOutcome, Outcomes, Plan, Provenance, SimOutcome, Warning,
};

use super::console::Say;

/// Prints the warnings, one per line, with their remedy.
pub fn warnings(say: &Say, warnings: &[Warning]) {
    for w in warnings {
        say.info(format!("warning: {} ({})", w.message, w.remedy));
    }
}

/// Prints every stage's summary, in stage order.
pub fn outcomes(say: &Say, plan: &Plan, o: &Outcomes) {
    if let Some(h) = &o.homogenisation {
        homogenisation(say, h);
    }
    if let Some(opt) = &o.optimisation {
        optimisation(say, opt);
    }
    for p in &o.patterns {
        pattern(say, p);
    }
    if let Some(c) = &o.cam {
        cam(say, plan, c);
    }
    if let Some(e) = &o.embroidery {
        embroidery(say, plan, e);
    }
    if let Some(s) = &o.simulation {
        simulation(say, s);
    }
    if let Some((v, p)) = &o.verification {
        verification(say, v, *p);
    }
    if !o.patterns.is_empty() {
        say.info(format!(
            "sheet    jobsheet.html: {} (one page to open in a browser or print on A4)",
            crate::export::jobsheet::section_ids(o).join(", ")
        ));
    }
}

fn homogenisation(say: &Say, o: &LawOutcome) {
    let r = &o.state.report;
    let at = |s: f64| r.strengths.iter().find(|x| (x.strength - s).abs() < 1e-12);
    let along = |s: f64| at(s).map_or("-".into(), |x| format!("{:.0}", x.q[0][0]));
    say.info(format!(
        "law      texture: {} strengths on a {:.0} mm cell, {}: Q11 along the fibres {} MPa at strength 1 (rule of mixtures {:.0}), {} at 0.5, {} at 0",
        r.strengths.len(),
        r.cell_mm,
        o.provenance,
        along(1.0),
        r.rule_of_mixtures[0],
        along(0.5),
        along(0.0),
    ));
    if let Some(c) = &r.calibration {
        let list: Vec<String> = c.angles.iter().map(|a| format!("{:.0} deg {:.3}", a.angle_deg, a.eta)).collect();
        say.info(format!(
            "         fibre efficiency on {:.0} x {:.0} mm textured pillows at {:.0} kPa: {}",
            c.length_mm,
            c.width_mm,
            c.pressure_kpa,
            list.join(", ")
        ));
        for a in &c.angles {
            say.detail(format!(
                "         {:.0} deg ({}): texture {:.3}, cell law {:.3}, calibrated {:.3}{}; {} textured dofs",
                a.angle_deg,
                match a.measure {
                    crate::homogenise::calibrate::CalibrationMeasure::Twist => "twist, deg",
                    crate::homogenise::calibrate::CalibrationMeasure::Shortening => "shortening, mm",
                },
                a.textured,
                a.law,
                a.calibrated,
                if a.bracketed { "" } else { " (NOT bracketed: the closest efficiency kept)" },
                a.textured_dofs
            ));
        }
    }
    for x in &r.strengths {
        say.detail(format!(
            "         strength {:.2}: Q11 {:.1}, Q22 {:.2}, Q12 {:.2}, Q66 {:.2} MPa; stiff share {:.3}; {} dofs{}",
            x.strength,
            x.q[0][0],
            x.q[1][1],
            x.q[0][1],
            x.q[2][2],
            x.stiff_share,
            x.dofs,
            if x.settled { "" } else { "; a texture NOT settled (time cap)" }
        ));
    }
}

fn optimisation(say: &Say, o: &OptOutcome) {
    let r = &o.state.result;
    let rep = &r.report;
    say.info(format!(
        "optimise {}: {} variables, {}: {} iterations ({}), objective {:.4e} -> {:.4e} ({:.1} %)",
        o.settings.objective.name(),
        rep.variables,
        o.provenance,
        rep.iterations,
        if rep.converged { "converged" } else { "iteration limit" },
        rep.initial_objective,
        rep.final_objective,
        100.0 * rep.final_objective / rep.initial_objective.max(1e-300)
    ));
    say.detail(format!(
        "         {} forward solves ({} cold), {:.2} s forward, {:.2} s adjoint",
        rep.forward_solves, rep.cold_restarts, rep.forward_seconds, rep.adjoint_seconds
    ));
    for (name, w) in [
        (format!("warm-started ({} from the design before the last)", rep.earlier_starts), &rep.warm),
        ("from the flat sheet".to_string(), &rep.cold),
    ] {
        say.detail(format!(
            "         {name}: {} Newton iterations, {:.2} s (assembly {:.2}, factorisations {:.2}, trial points {:.2})",
            w.newton_iterations, w.total_seconds, w.assemble_seconds, w.factor_seconds, w.trial_seconds
        ));
    }
    if rep.starts.len() > 1 {
        let list: Vec<String> = rep
            .starts
            .iter()
            .map(|st| {
                let j = st.objective.map(|j| format!("{j:.4e}")).unwrap_or_else(|| "did not converge".into());
                format!("[{:.0}, {:.0}] deg at {:.2}: J {j}", st.angles_deg[0], st.angles_deg[1], st.strength)
            })
            .collect();
        say.info(format!(
            "         started from the best of {} starts ({}): {}",
            rep.starts.len(),
            rep.start + 1,
            list.join("; ")
        ));
    }
    if rep.flat_restarts > 0 || !rep.from_flat {
        say.info(format!(
            "         inflated again from the flat sheet: another equilibrium, optimised on from it {} time(s); the optimum {} the one inflation reaches",
            rep.flat_restarts,
            if rep.from_flat { "is" } else { "is still not" }
        ));
    }
    for sm in &o.state.space_mapping {
        say.info(format!(
            "         space mapping round {}: target {:+.1} deg, continuous {:+.2}, texture {:+.2} deg ({} dofs, {} Newton iterations)",
            sm.round, sm.target_deg, sm.continuous_deg, sm.texture_deg, sm.texture_dofs, sm.texture_newton_iterations
        ));
    }
    if let (Some(first), Some(m)) = (r.history.first(), o.measures.last()) {
        let f = &first.measures;
        let angle = |v: Option<f64>| v.map(|v| format!("{v:+.1} deg")).unwrap_or_else(|| "-".into());
        say.info(format!(
            "         at {:.1} kPa: end distance {:.2} -> {:.2} mm, bend {:+.1} -> {:+.1} deg, twist {:+.2} -> {:+.2} deg, inflection angle {} -> {}",
            m.p_kpa,
            f.end_distance_mm,
            m.end_distance_mm,
            f.bend_angle_deg,
            m.bend_angle_deg,
            f.twist_deg,
            m.twist_deg,
            angle(f.inflection_angle_deg),
            angle(m.inflection_angle_deg),
        ));
    }
}

fn pattern(say: &Say, o: &FaceOutcome) {
    let p = &o.pattern;
    let m = &p.metrics;
    let fmt_opt = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map(f).unwrap_or_else(|| "-".into());
    say.info(format!(
        "pattern  {:6} {:8} {:28} stiff {:.3}, period {} ({}), orientation error {}",
        p.face.name(),
        p.method,
        o.provenance.to_string(),
        m.stiff_fraction,
        fmt_opt(m.period_mm, &|v| format!("{v:.2} mm")),
        fmt_opt(m.period_error, &|v| format!("{:+.1} %", 100.0 * v)),
        fmt_opt(m.orientation_error_deg, &|v| format!("{v:.1} deg")),
    ));
    say.detail(format!(
        "         grid {} x {} cells of {:.3} x {:.3} mm at ({:.1}, {:.1}); key {}",
        p.grid.nx, p.grid.ny, p.grid.hx, p.grid.hy, p.grid.x0, p.grid.y0, p.key
    ));
    if let Some(r) = &p.run {
        say.detail(format!(
            "         w = {:.4} mm, dt = {:.4} (limit {:.4}), {} steps to t = {:.0}, {}",
            r.w_mm,
            r.dt,
            r.stability_limit,
            r.steps,
            r.simulated_time,
            if r.settled { "settled" } else { "NOT settled (time cap)" }
        ));
    }
}

fn cam(say: &Say, plan: &Plan, c: &CamOutcome) {
    let stem = crate::export::outputs::file_stem(&plan.name);
    for f in &c.faces {
        let r = &f.report;
        say.info(format!(
            "cam      {:6} {} patches, {} holes; {} islands removed, {} necks cut, {} holes filled; stiff {:.3} of the zone; narrowest {}",
            f.face.name(),
            r.patches,
            r.holes,
            r.islands_removed,
            r.split_at_necks,
            r.holes_filled,
            r.final_fraction,
            r.narrowest_feature_mm.map(|w| format!("{w:.2} mm")).unwrap_or_else(|| "-".into())
        ));
    }
    if let Some(l) = &c.laser {
        let j = &l.job;
        let inner = j.cuts.iter().filter(|c| c.inner).count();
        say.info(format!(
            "laser    laser/{stem}-cut.dxf: {} cuts ({inner} inner first), {:.0} mm of cut, travel {:.0} mm (unordered {:.0} mm), kerf {} mm",
            j.cuts.len(),
            j.cut_length_mm,
            j.travel_mm,
            j.naive_travel_mm,
            j.kerf_mm
        ));
    }
    if let Some(pr) = &c.press {
        say.info(format!(
            "press    heatpress/{stem}-layout.dxf/.svg: {} patches placed, press {} C / {} kPa / {} s, seal {} C / {} s",
            pr.record.patches.len(),
            pr.record.heat_press.temperature_c,
            pr.record.heat_press.pressure_kpa,
            pr.record.heat_press.time_s,
            pr.record.seal.temperature_c,
            pr.record.seal.time_s
        ));
    }
}

fn embroidery(say: &Say, plan: &Plan, em: &EmbroideryOutcome) {
    let ws = &em.worksheet;
    say.info(format!(
        "embroidery embroidery/{}.dst/.exp: {} regions, {} stitches, {} jumps, {} trims, {:.0} x {:.0} mm (field {:.0} x {:.0}), {:.0} min at {:.0} spm, thread {:.1} m + {:.1} m",
        crate::export::outputs::file_stem(&plan.name),
        ws.regions,
        ws.stitches,
        ws.jumps,
        ws.trims,
        ws.extents_mm[0],
        ws.extents_mm[1],
        ws.field_mm[0],
        ws.field_mm[1],
        ws.run_time_min,
        ws.speed_spm,
        ws.needle_thread_m,
        ws.bobbin_thread_m
    ));
}

fn simulation(say: &Say, sim: &SimOutcome) {
    let r = &sim.state.report;
    say.info(format!(
        "simulate {}: {} dofs, {}: {} increments ({} cut back), {} Newton iterations, {} factorisations",
        crate::export::outputs::simulation::design_name(sim.design),
        r.dofs,
        sim.provenance,
        r.steps.len(),
        r.cutbacks,
        r.newton_iterations,
        r.factorizations
    ));
    if r.coarse_dofs > 0 {
        say.info(format!(
            "         started from coarser meshes: {} dofs, {} Newton iterations",
            r.coarse_dofs, r.coarse_newton_iterations
        ));
    }
    if r.local_solves > 0 {
        say.info(format!(
            "         nonlinear elimination: {} local solves, {} Newton iterations on them",
            r.local_solves, r.local_iterations
        ));
    }
    for m in &sim.measures {
        say.info(format!(
            "         {:6.1} kPa: end distance {:7.2} mm, twist {:+7.2} deg, inflection angle {}, height {:6.2} mm",
            m.p_kpa,
            m.end_distance_mm,
            m.twist_deg,
            m.inflection_angle_deg.map(|v| format!("{v:+.2} deg")).unwrap_or_else(|| "-".into()),
            m.inflation_height_mm
        ));
    }
}

fn verification(say: &Say, v: &Verification, provenance: Provenance) {
    let baseline = match v.baseline {
        crate::scene::Baseline::CBend => "C-bend stripes baseline",
        crate::scene::Baseline::Twist => "+-45 deg stripes baseline",
        _ => "no baseline",
    };
    let law = match v.design_law {
        crate::material::Micromechanics::RuleOfMixtures => "design by eq 7",
        crate::material::Micromechanics::HalpinTsai => "design by Halpin-Tsai",
        crate::material::Micromechanics::Texture => "design by the texture law",
    };
    say.info(format!("verify   {provenance}; {} against pressure ({baseline}; {law}):", v.performance.label()));
    let head: String = v.pressures_kpa.iter().map(|p| format!("{:>10}", format!("{p} kPa"))).collect();
    say.info(format!(
        "         {:40} {:>7} {:>7} {:>7} {:>6} {:>7} {head}",
        "case", "mesh mm", "edge mm", "dofs", "stiff", "s"
    ));
    for c in &v.cases {
        let vals: String = v
            .pressures_kpa
            .iter()
            .map(|p| {
                let k = c.measures.iter().position(|m| (m.p_kpa - p).abs() < 1e-9);
                format!("{:>10}", k.map(|k| format!("{:.2}", c.performance[k])).unwrap_or_else(|| "failed".into()))
            })
            .collect();
        let stiff = c.stiff_area_share.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
        let secs = match provenance {
            Provenance::Computed { .. } => format!("{:.1}", c.seconds),
            _ => "-".into(),
        };
        let edge = c.edge_mesh_mm.map(|e| e.to_string()).unwrap_or_else(|| "-".into());
        say.info(format!(
            "         {:40} {:>7} {edge:>7} {:>7} {stiff:>6} {secs:>7} {vals}",
            c.label, c.mesh_mm, c.dofs
        ));
    }
    let pct = |xs: &[f64]| xs.iter().map(|r| format!("{:.0} %", 100.0 * r)).collect::<Vec<_>>().join(", ");
    if v.retention.is_empty() {
        say.info("         texture keeps: no figure (the continuous design did not inflate; its failure is in verify/verification.json)");
    } else {
        say.info(format!("         texture keeps {} of the continuous design's performance", pct(&v.retention)));
    }
    if !v.baseline_ratio.is_empty() {
        say.info(format!("         stripes reach {} of it", pct(&v.baseline_ratio)));
    }
    let errors: Vec<String> = v
        .mesh_error
        .iter()
        .map(|e| {
            let order = e.order.map(|p| format!("order {p:.2}")).unwrap_or_else(|| "no order".into());
            let ext = e.extrapolated.map(|x| format!(", extrapolated {x:.2}")).unwrap_or_default();
            format!("{} kPa +-{:.2} ({:.0} %; {order}{ext})", e.p_kpa, e.error, 100.0 * e.relative_error)
        })
        .collect();
    say.info(format!("         texture mesh error (three meshes): {}", errors.join("; ")));
}
