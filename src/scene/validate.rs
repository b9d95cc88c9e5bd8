//! Value checks of a parsed scene: finite, in range, consistent with each other. Every check
//! pushes a [`Problem`](crate::problem::Problem) naming the field and the fix, and all of them
//! run, so the user sees every problem at once.

use crate::fem::limits::{MAX_SIM_CELLS, SIM_MEMORY_BUDGET, sim_bytes};
use crate::problem::{Problems, check_range};

use super::*;

/// A list of pressures: not empty (`empty_fix` says what to give), each finite and in
/// 1e-3..2000 kPa.
fn check_pressures(p: &mut Problems, field: &str, list: &[f64], empty_fix: &str) {
    if list.is_empty() {
        p.push(field, "is empty", empty_fix);
    }
    for (i, v) in list.iter().enumerate() {
        check_range(
            p,
            &format!("{field}[{i}]"),
            *v,
            1e-3,
            2000.0,
            " kPa",
            "give pressures in kPa (the paper uses 27-62)",
        );
    }
}

impl Scene {
    /// Checks every value; returns all problems found (empty when the scene is valid).
    pub fn validate(&self) -> Problems {
        let mut p = Problems::default();
        if let Some(n) = &self.name
            && n.trim().is_empty()
        {
            p.push("name", "is empty", "give a short name such as \"c-bend\", or leave `name` out");
        }
        self.validate_sheet(&mut p);
        self.validate_materials(&mut p);
        self.validate_orientation(&mut p);
        self.validate_pattern(&mut p);
        self.validate_cam(&mut p);
        self.validate_embroidery(&mut p);
        if let Some(sim) = &self.simulation {
            self.validate_simulation(sim, &mut p);
        }
        self.validate_optimisation(&mut p);
        self.validate_verify(&mut p);
        p
    }

    /// Checks the verification's edge refinement, defaults included (`fspa verify` of a scene
    /// without a `[verify]` section runs with them).
    pub fn validate_verify_edges(&self, p: &mut Problems) {
        let (h, e) = self.verify_meshes();
        let given = self.verify.as_ref().and_then(|v| v.texture_edge_mm);
        if given.is_some() || e < h {
            self.validate_edge_size(p, "verify.texture_edge_mm", h, given.unwrap_or(e));
        }
    }

    fn validate_verify(&self, p: &mut Problems) {
        let Some(v) = &self.verify else { return };
        if let Some(ps) = &v.pressures_kpa {
            check_pressures(p, "verify.pressures_kpa", ps, "list pressures in kPa, e.g. [27, 41, 55], or leave it out");
        }
        if let Some(h) = v.texture_mesh_mm {
            let small = self.sheet.length_mm.min(self.sheet.width_mm);
            if check_range(p, "verify.texture_mesh_mm", h, 0.2, 1000.0, " mm", "give the triangle size in mm, e.g. 2.5")
                && 4.0 * h > 0.5 * small
            {
                p.push(
                    "verify.texture_mesh_mm",
                    format!(
                        "({h} mm): the check mesh of four times that leaves fewer than two cells across the {small} mm sheet"
                    ),
                    format!("use at most {:.2} mm", 0.125 * small),
                );
            }
            let cells = (self.sheet.length_mm / h) * (self.sheet.width_mm / h);
            if cells > MAX_SIM_CELLS {
                p.push(
                    "verify.texture_mesh_mm",
                    format!(
                        "({h} mm) gives about {cells:.0} cells, about {:.1} GB to solve, more than the {MAX_SIM_CELLS:.0} ({:.0} GB) fspa simulates",
                        sim_bytes(cells) / 1e9,
                        SIM_MEMORY_BUDGET / 1e9
                    ),
                    "use a coarser mesh or a larger pitch",
                );
            }
        }
        self.validate_verify_edges(p);
        check_range(p, "verify.min_retention", v.min_retention, 0.0, 1.0, "", "give a share between 0 and 1, e.g. 0.8");
        check_range(
            p,
            "verify.max_mesh_error",
            v.max_mesh_error,
            1e-6,
            1.0,
            "",
            "give a share between 0 and 1, e.g. 0.1",
        );
    }

    fn validate_optimisation(&self, p: &mut Problems) {
        let Some(o) = &self.optimisation else {
            if self.optimises() {
                p.push(
                    "optimisation",
                    "is missing, but a face's orientation is `optimise`",
                    "add an [optimisation] section with at least `objective = \"c-bend\"` (or s-bend, twist, targets)",
                );
            }
            return;
        };
        if !self.optimises() {
            p.push(
                "orientation.top.kind",
                "is not `optimise`, so the [optimisation] section would not be used",
                "set `kind = \"optimise\"` for the faces to design, or remove the [optimisation] section",
            );
        }
        check_pressures(
            p,
            "optimisation.pressures_kpa",
            &o.pressures_kpa,
            "give the design pressure in kPa, e.g. [41]",
        );
        if let Some(d) = o.deflection_mm {
            check_range(p, "optimisation.deflection_mm", d, 1e-3, 1e4, " mm", "give the wanted deflection in mm");
        }
        check_range(
            p,
            "optimisation.twist_deg",
            o.twist_deg,
            -720.0,
            720.0,
            " deg",
            "give the wanted twist in degrees",
        );
        if o.twist_deg.abs() < 1e-6 && o.objective == ObjectiveKind::Twist {
            p.push("optimisation.twist_deg", "is 0", "give the wanted twist of the free end in degrees, e.g. 90");
        }
        check_range(
            p,
            "optimisation.bend_deg",
            o.bend_deg,
            -299.0,
            299.0,
            " deg",
            "give the wanted bend in degrees, up to 299 either way (the measure's chords turn by 0.6 of it and \
             wrap at 180), e.g. 90",
        );
        if o.objective == ObjectiveKind::Bend {
            if o.bend_deg.abs() < 1e-6 {
                p.push("optimisation.bend_deg", "is 0", "give the wanted bend in degrees, e.g. 90");
            }
            if o.bend_axis == crate::scene::Axis::X {
                p.push(
                    "optimisation.bend_axis",
                    "is `x`, the pillow's own axis: a turn about it is a twist",
                    "bend about `y` (out of the sheet's plane) or `z` (in it), or use objective = \"twist\"",
                );
            }
        }
        if o.objective == ObjectiveKind::Targets && o.targets.is_empty() {
            p.push(
                "optimisation.targets",
                "is empty, but the objective is `targets`",
                "add [[optimisation.targets]] entries with `at_mm` and `displacement_mm`",
            );
        }
        for (i, t) in o.targets.iter().enumerate() {
            let f = |k: &str| format!("optimisation.targets[{i}].{k}");
            let (l, w) = (self.sheet.length_mm, self.sheet.width_mm);
            if !(0.0..=l).contains(&t.at_mm[0]) || !(0.0..=w).contains(&t.at_mm[1]) {
                p.push(
                    f("at_mm"),
                    format!("({}, {}) is off the {l} x {w} mm sheet", t.at_mm[0], t.at_mm[1]),
                    "give a point on the sheet, mm from its corner",
                );
            }
            if t.displacement_mm.iter().chain(&t.weights).any(|v| !v.is_finite()) {
                p.push(f("displacement_mm"), "has a value that is not a finite number", "give finite numbers");
            }
            if t.weights.iter().any(|v| *v < 0.0) || t.weights.iter().all(|v| *v == 0.0) {
                p.push(f("weights"), format!("is {:?}", t.weights), "give weights >= 0, not all zero");
            }
        }
        if let Some(r) = o.filter_radius_mm {
            check_range(p, "optimisation.filter_radius_mm", r, 0.0, 1e4, " mm", "use about the texture pitch, e.g. 10");
        }
        if let Some(h) = o.design_spacing_mm {
            let small = self.sheet.length_mm.min(self.sheet.width_mm);
            if check_range(p, "optimisation.design_spacing_mm", h, 0.2, 1e4, " mm", "use about the mesh size, e.g. 5")
                && h > 0.5 * small
            {
                p.push(
                    "optimisation.design_spacing_mm",
                    format!("({h} mm) leaves fewer than two design points across the {small} mm sheet"),
                    format!("use at most {:.1} mm", 0.25 * small),
                );
            }
        }
        if let Some(a) = o.initial_angle_deg {
            for (i, v) in a.iter().enumerate() {
                check_range(
                    p,
                    &format!("optimisation.initial_angle_deg[{i}]"),
                    *v,
                    -360.0,
                    360.0,
                    " deg",
                    "give angles in degrees",
                );
            }
        }
        check_range(
            p,
            "optimisation.initial_strength",
            o.initial_strength,
            0.01,
            0.99,
            "",
            "use about 0.5 (the optimiser needs room to move both ways)",
        );
        if !(1..=10_000).contains(&o.max_iterations) {
            p.push("optimisation.max_iterations", format!("is {}", o.max_iterations), "use 20-100");
        }
        check_range(p, "optimisation.move_limit", o.move_limit, 1e-4, 1.0, "", "use about 0.1");
        check_range(p, "optimisation.tolerance", o.tolerance, 1e-9, 0.5, "", "use about 1e-3");
        if o.space_mapping_rounds > 5 {
            p.push(
                "optimisation.space_mapping_rounds",
                format!("is {}", o.space_mapping_rounds),
                "use 1-3 (each round solves the textured pillow once more)",
            );
        }
        let mapped = matches!(o.objective, ObjectiveKind::Twist)
            || (o.objective == ObjectiveKind::Bend && o.bend_axis == crate::scene::Axis::Y);
        if o.space_mapping_rounds > 0 && !mapped {
            p.push(
                "optimisation.space_mapping_rounds",
                format!("is {} for the `{}` objective", o.space_mapping_rounds, o.objective.name()),
                "space mapping shifts an angle target: use it with `objective = \"bend\"` (about y) or `\"twist\"`, or leave it out",
            );
        }
        if let Some(e) = o.space_mapping_edge_mm {
            let h = self.simulation.as_ref().map_or(SimulationSettings::default().mesh_size_mm, |s| s.mesh_size_mm);
            self.validate_edge_size(p, "optimisation.space_mapping_edge_mm", h, e);
        }
    }

    /// A texture edge size `e` on a mesh of `h`: in range, below `h`, and not too many cells.
    fn validate_edge_size(&self, p: &mut Problems, field: &str, h: f64, e: f64) {
        if !check_range(p, field, e, 0.02, 1000.0, " mm", "give the triangle size in mm, e.g. 0.25") {
            return;
        }
        if e > h {
            p.push(
                field,
                format!("({e} mm) is larger than the texture mesh ({h} mm): there is nothing to refine"),
                format!("use a size below {h} mm, or leave it out"),
            );
        }
        // a texture has about 2 / pitch of edge per unit area, refined into about 5 / e cells per
        // unit length (+-45 degree stripes at 8 mm, 0.25 mm: 13 700 cells per face, estimated
        // 15 100)
        let area = self.sheet.length_mm * self.sheet.width_mm;
        let cells = area * (1.0 / (h * h) + 10.0 / (self.pattern.pitch_mm * e));
        if cells > MAX_SIM_CELLS {
            p.push(
                field,
                format!(
                    "({e} mm) gives about {cells:.0} cells per face along the texture's edges, about {:.1} GB to solve, more than the {MAX_SIM_CELLS:.0} ({:.0} GB) fspa simulates",
                    sim_bytes(cells) / 1e9,
                    SIM_MEMORY_BUDGET / 1e9
                ),
                format!(
                    "use at least {:.2} mm",
                    10.0 / (self.pattern.pitch_mm * (MAX_SIM_CELLS / area - 1.0 / (h * h)).max(1e-9))
                ),
            );
        }
    }

    fn validate_simulation(&self, s: &SimulationSettings, p: &mut Problems) {
        let small = self.sheet.length_mm.min(self.sheet.width_mm);
        if self.sheet.outline.is_some() && !s.diagonals.is_union_jack() {
            p.push(
                "simulation.diagonals",
                format!(
                    "is \"{}\", but the sheet has an outline, whose mesh is a constrained Delaunay triangulation without cells",
                    s.diagonals.name()
                ),
                "leave diagonals out (it splits the cells of a rectangle's mesh)",
            );
        }
        if let Some(e) = s.texture_edge_mm {
            if s.design != SimDesign::Texture {
                p.push(
                    "simulation.texture_edge_mm",
                    "refines a textured pillow, but `simulation.design` is \"continuous\"",
                    "set `design = \"texture\"` or leave texture_edge_mm out",
                );
            }
            self.validate_edge_size(p, "simulation.texture_edge_mm", s.mesh_size_mm, e);
        }
        if check_range(
            p,
            "simulation.mesh_size_mm",
            s.mesh_size_mm,
            0.2,
            1000.0,
            " mm",
            "give the triangle size in mm, e.g. 5",
        ) && s.mesh_size_mm > 0.5 * small
        {
            p.push(
                "simulation.mesh_size_mm",
                format!("({} mm) leaves fewer than two cells across the {small} mm sheet", s.mesh_size_mm),
                format!("use at most {:.1} mm", 0.25 * small),
            );
        }
        check_pressures(
            p,
            "simulation.pressures_kpa",
            &s.pressures_kpa,
            "list the pressures to report in kPa, e.g. [27, 41, 55]",
        );
        check_range(p, "simulation.tolerance", s.tolerance, 1e-14, 1e-2, "", "use about 1e-8");
        check_range(p, "simulation.initial_step_kpa", s.initial_step_kpa, 1e-4, 1000.0, " kPa", "use about 1 kPa");
        check_range(p, "simulation.max_step_kpa", s.max_step_kpa, 1e-3, 1000.0, " kPa", "use about 5 kPa");
        if !(5..=10_000).contains(&s.max_iterations) {
            p.push("simulation.max_iterations", format!("is {}", s.max_iterations), "use 50-500");
        }
        let cells = (self.sheet.length_mm / s.mesh_size_mm) * (self.sheet.width_mm / s.mesh_size_mm);
        if cells > MAX_SIM_CELLS {
            p.push(
                "simulation.mesh_size_mm",
                format!(
                    "({} mm) gives about {:.0} cells per face, about {:.1} GB to solve; the solver takes at most {MAX_SIM_CELLS:.0} ({:.0} GB)",
                    s.mesh_size_mm,
                    cells,
                    sim_bytes(cells) / 1e9,
                    SIM_MEMORY_BUDGET / 1e9
                ),
                format!("use a mesh size of at least {:.2} mm", ((self.sheet.length_mm * self.sheet.width_mm) / MAX_SIM_CELLS).sqrt()),
            );
        }
    }

    fn validate_embroidery(&self, p: &mut Problems) {
        let e = &self.embroidery;
        if let Some(a) = e.fill_angle_deg {
            check_range(
                p,
                "embroidery.fill_angle_deg",
                a,
                -360.0,
                360.0,
                " deg",
                "give the fill angle in degrees, or leave it out to follow the field",
            );
        }
        if !(1..=16).contains(&e.staggers) {
            p.push("embroidery.staggers", format!("is {}", e.staggers), "use 1-16 (4 is usual)");
        }
        check_range(p, "embroidery.underlay_spacing_factor", e.underlay_spacing_factor, 1.0, 10.0, "", "use 2-4");
        check_range(p, "embroidery.underlay_inset_mm", e.underlay_inset_mm, 0.0, 5.0, " mm", "use about 0.5 mm");
        check_range(p, "embroidery.pull_compensation_mm", e.pull_compensation_mm, 0.0, 2.0, " mm", "use 0-0.4 mm");
        if e.tie_stitches > 10 {
            p.push("embroidery.tie_stitches", format!("is {}", e.tie_stitches), "use 0-10 (3 is usual)");
        }
        check_range(p, "embroidery.tie_length_mm", e.tie_length_mm, 0.1, 3.0, " mm", "use about 0.8 mm");
        check_range(p, "embroidery.trim_distance_mm", e.trim_distance_mm, 0.0, 1000.0, " mm", "use about 10 mm");
        check_range(p, "embroidery.running_stitch_mm", e.running_stitch_mm, 0.5, 12.1, " mm", "use 2-3 mm");
        check_range(p, "embroidery.min_stitch_mm", e.min_stitch_mm, 0.05, 3.0, " mm", "use about 0.5 mm");
    }

    fn validate_cam(&self, p: &mut Problems) {
        let c = &self.cam;
        check_range(p, "cam.chord_tolerance_mm", c.chord_tolerance_mm, 1e-4, 1.0, " mm", "use 0.01-0.05 mm");
        let ok_m = check_range(
            p,
            "cam.sheet_margin_mm",
            c.sheet_margin_mm,
            0.0,
            500.0,
            " mm",
            "give the sheet margin in mm, e.g. 15",
        );
        let ok_k =
            check_range(p, "cam.mark_size_mm", c.mark_size_mm, 0.5, 50.0, " mm", "give the mark size in mm, e.g. 4");
        if ok_m && ok_k && c.sheet_margin_mm < c.mark_size_mm + 2.0 {
            p.push(
                "cam.sheet_margin_mm",
                format!("({} mm) leaves no room for the {} mm registration marks", c.sheet_margin_mm, c.mark_size_mm),
                format!("use a margin of at least {} mm", c.mark_size_mm + 2.0),
            );
        }
        if let Some(a) = c.min_patch_area_mm2 {
            check_range(
                p,
                "cam.min_patch_area_mm2",
                a,
                0.0,
                1e5,
                " mm^2",
                "give the smallest patch area in mm^2, or leave it out",
            );
        }
    }

    fn validate_sheet(&self, p: &mut Problems) {
        let s = &self.sheet;
        if s.outline.is_none() {
            if s.valve.at_mm.is_some() {
                p.push(
                    "sheet.valve.at_mm",
                    "is given for a sheet of length_mm x width_mm",
                    "place a rectangle's valve by sheet.valve.end (\"start\", \"end\" or \"none\"), or give sheet.outline",
                );
            }
            if s.fold_at_mm.is_some() {
                p.push(
                    "sheet.fold_at_mm",
                    "is given for a sheet of length_mm x width_mm, which folds along its far long edge (y = width)",
                    "leave it out, or give sheet.outline",
                );
            }
            for (field, given) in [("sheet.tip_mm", s.tip_mm.is_some()), ("sheet.axis", s.axis.is_some())] {
                if given {
                    p.push(
                        field,
                        "is given for a sheet of length_mm x width_mm, whose axis is x from the valve's end",
                        "leave it out, or give sheet.outline",
                    );
                }
            }
            for (field, v, what) in
                [("sheet.length_mm", s.length_mm, "length"), ("sheet.width_mm", s.width_mm, "width")]
            {
                if v.is_nan() {
                    p.push(
                        field,
                        "is missing",
                        format!("give the sheet's {what} in mm, or its outline (sheet.outline = \"finger.svg\")"),
                    );
                    return;
                }
            }
        }
        let ok_l = check_range(
            p,
            "sheet.length_mm",
            s.length_mm,
            20.0,
            5000.0,
            " mm",
            "give the length in millimetres (300 for a 0.3 m actuator)",
        );
        let ok_w = check_range(
            p,
            "sheet.width_mm",
            s.width_mm,
            5.0,
            2000.0,
            " mm",
            "give the flat width in millimetres (40 for a 4 cm actuator)",
        );
        let ok_s = check_range(
            p,
            "sheet.seal_band_mm",
            s.seal_band_mm,
            0.0,
            100.0,
            " mm",
            "give the seal band width in mm, typically 5-10",
        );
        check_range(
            p,
            "sheet.valve.length_mm",
            s.valve.length_mm,
            0.0,
            1000.0,
            " mm",
            "give the valve zone length in mm, e.g. 15",
        );
        check_range(
            p,
            "sheet.valve.width_mm",
            s.valve.width_mm,
            0.0,
            1000.0,
            " mm",
            "give the valve zone width in mm, e.g. 12",
        );
        if ok_l && ok_w && ok_s {
            let t = s.texture_zone();
            let valve_len = match s.valve.end {
                ValveEnd::None => 0.0,
                _ => s.valve.length_mm,
            };
            if t.width() - valve_len < self.pattern.pitch_mm.max(1.0) || t.height() < self.pattern.pitch_mm.max(1.0) {
                p.push(
                    "sheet.seal_band_mm",
                    format!(
                        "leaves a texture zone of {:.1} x {:.1} mm (valve zone {:.1} mm), smaller than one texture pitch",
                        t.width(),
                        t.height(),
                        valve_len
                    ),
                    "use a larger sheet, a narrower seal band, a shorter valve zone or a smaller `pattern.pitch_mm`",
                );
            }
        }
    }

    fn validate_materials(&self, p: &mut Problems) {
        let m = &self.materials;
        check_range(
            p,
            "materials.stiff_fraction",
            m.stiff_fraction,
            0.01,
            0.99,
            "",
            "give the stiff volume fraction as a number between 0 and 1 (the paper uses 0.5)",
        );
        let pair = m.resolve();
        for (which, mat) in [("stiff", &pair.stiff), ("soft", &pair.soft)] {
            check_range(
                p,
                &format!("materials.{which}.youngs_modulus_mpa"),
                mat.youngs_modulus_mpa,
                1e-3,
                1e7,
                " MPa",
                "give Young's modulus in MPa (8 GPa = 8000)",
            );
            check_range(
                p,
                &format!("materials.{which}.poisson_ratio"),
                mat.poisson_ratio,
                0.0,
                0.4999,
                "",
                "give a Poisson's ratio in [0, 0.5); the paper uses 0.49",
            );
            check_range(
                p,
                &format!("materials.{which}.thickness_mm"),
                mat.thickness_mm,
                1e-4,
                20.0,
                " mm",
                "give the thickness in millimetres (0.25 for a 250 um film)",
            );
            if let Some(d) = mat.bending_rigidity_nmm {
                check_range(
                    p,
                    &format!("materials.{which}.bending_rigidity_nmm"),
                    d,
                    1e-9,
                    1e4,
                    " N mm",
                    "give the bending rigidity per unit width in N mm (woven fabrics: 1e-3 to 1e-1; docs/scene.md)",
                );
            }
        }
        if pair.stiff.youngs_modulus_mpa.is_finite()
            && pair.soft.youngs_modulus_mpa.is_finite()
            && pair.stiff.youngs_modulus_mpa <= pair.soft.youngs_modulus_mpa
        {
            p.push(
                "materials.stiff.youngs_modulus_mpa",
                format!(
                    "({} MPa) is not larger than the soft material's ({} MPa)",
                    pair.stiff.youngs_modulus_mpa, pair.soft.youngs_modulus_mpa
                ),
                "swap `stiff` and `soft`, or correct the moduli",
            );
        }
        self.validate_texture_law(p);
    }

    /// The texture law's own settings, and whether the scene can use one: the grown textures are
    /// half stiff, and a law of an unbounded texture says nothing of a zone a pitch or two wide.
    fn validate_texture_law(&self, p: &mut Problems) {
        if let Some(Err(crate::homogenise::HomogeniseError::Settings { field, why })) =
            self.homogenise.as_ref().map(|c| c.check())
        {
            p.push(format!("homogenise.{field}"), why, "leave `[homogenise]` out for the defaults (docs/scene.md)");
        }
        let calibration = self.homogenise.as_ref().and_then(|c| c.calibration.as_ref());
        if self.materials.micromechanics != crate::material::Micromechanics::Texture {
            if calibration.is_some() {
                p.push(
                    "homogenise.calibration",
                    "is given, but `materials.micromechanics` is not \"texture\": the fibre efficiency corrects the texture law",
                    "set `micromechanics = \"texture\"`, or leave `[homogenise.calibration]` out",
                );
            }
            return;
        }
        if let Some(c) = calibration {
            let pitch = self.pattern.pitch_mm;
            let along = c.length_mm.min(self.sheet.length_mm) - 2.0 * self.sheet.seal_band_mm;
            if self.sheet.outline.is_some() {
                p.push(
                    "homogenise.calibration",
                    "is given for a sheet of an outline: its pillows are rectangles of the sheet's width",
                    "leave `[homogenise.calibration]` out on outline sheets",
                );
            } else if c.length_mm.is_finite() && pitch.is_finite() && pitch > 0.0 && along < 4.0 * pitch {
                p.push(
                    "homogenise.calibration.length_mm",
                    format!("leaves a chamber {along:.1} mm long, under 4 pitches: its pillows would be all ends"),
                    format!(
                        "use a length of at least {:.0} mm (and a sheet as long)",
                        4.0 * pitch + 2.0 * self.sheet.seal_band_mm
                    ),
                );
            }
        }
        if (self.materials.stiff_fraction - 0.5).abs() > 1e-9 {
            p.push(
                "materials.stiff_fraction",
                format!("is {} with `micromechanics = \"texture\"`", self.materials.stiff_fraction),
                "use 0.5 (the grown textures are half stiff), or another `micromechanics`",
            );
        }
        let seal = self.sheet.seal_band_mm;
        let across = (self.sheet.width_mm - 2.0 * seal).min(self.sheet.length_mm - 2.0 * seal);
        let pitch = self.pattern.pitch_mm;
        if across.is_finite() && pitch.is_finite() && pitch > 0.0 && across < 2.0 * pitch {
            p.push(
                "materials.micromechanics",
                format!(
                    "is \"texture\", but the texture zone is {across:.1} mm across, {:.1} pitches: a law measured on an unbounded texture does not describe a zone under 2 pitches wide",
                    across / pitch
                ),
                format!("use a pitch of at most {:.1} mm (`pattern.pitch_mm`), or `micromechanics = \"rule-of-mixtures\"`", across / 2.0),
            );
        }
    }

    fn validate_orientation(&self, p: &mut Problems) {
        if self.orientation.top == FaceSource::SameAsTop {
            p.push(
                "orientation.top.kind",
                "is `same-as-top`",
                "give the top face its own source (uniform, stripes, file, optimise or bare)",
            );
        }
        for (face, src) in [("top", &self.orientation.top), ("bottom", &self.orientation.bottom)] {
            let f = |k: &str| format!("orientation.{face}.{k}");
            match src {
                FaceSource::Uniform { angle_deg, strength } => {
                    check_range(
                        p,
                        &f("angle_deg"),
                        *angle_deg,
                        -360.0,
                        360.0,
                        " deg",
                        "give the fibre angle in degrees from the actuator axis",
                    );
                    check_range(
                        p,
                        &f("strength"),
                        *strength,
                        0.0,
                        1.0,
                        "",
                        "give the alignment between 0 (isotropic) and 1 (fully aligned)",
                    );
                }
                FaceSource::Stripes { angle_deg, pitch_mm, duty, phase_mm } => {
                    check_range(
                        p,
                        &f("angle_deg"),
                        *angle_deg,
                        -360.0,
                        360.0,
                        " deg",
                        "give the stripe direction in degrees (90 = transverse)",
                    );
                    if let Some(pm) = pitch_mm {
                        check_range(
                            p,
                            &f("pitch_mm"),
                            *pm,
                            0.5,
                            1000.0,
                            " mm",
                            "give the stripe period in mm, e.g. 10",
                        );
                    }
                    check_range(p, &f("duty"), *duty, 0.05, 0.95, "", "give the stiff share of each period, e.g. 0.5");
                    check_range(
                        p,
                        &f("phase_mm"),
                        *phase_mm,
                        -1e4,
                        1e4,
                        " mm",
                        "give the stripe offset in mm, or leave it out",
                    );
                }
                FaceSource::File { path, .. } => {
                    if path.as_os_str().is_empty() {
                        p.push(
                            f("path"),
                            "is empty",
                            "give the path of an orientation file (CSV or JSON), relative to the scene",
                        );
                    }
                }
                FaceSource::Optimise | FaceSource::SameAsTop | FaceSource::Bare => {}
            }
        }
    }

    fn validate_pattern(&self, p: &mut Problems) {
        let s = &self.pattern;
        check_range(
            p,
            "pattern.pitch_mm",
            s.pitch_mm,
            0.5,
            200.0,
            " mm",
            "give the texture period in millimetres, typically 6-12",
        );
        check_range(
            p,
            "pattern.cells_per_pitch",
            s.cells_per_pitch,
            4.0,
            64.0,
            "",
            "use 6-16 cells per pitch (10 is the default; below 4 the texture is not resolved)",
        );
        if s.cfl.is_finite() && s.cfl >= 1.0 {
            p.push(
                "pattern.cfl",
                format!(
                    "is {}, at or past the explicit stability limit (1.0): the reaction-diffusion run would blow up",
                    s.cfl
                ),
                "use a value in (0, 1), e.g. 0.5",
            );
        } else {
            check_range(p, "pattern.cfl", s.cfl, 1e-3, 0.999, "", "use a value in (0, 1), e.g. 0.5");
        }
        check_range(p, "pattern.noise", s.noise, 1e-4, 0.5, "", "use a relative noise amplitude such as 0.05");
        let st = &s.settle;
        check_range(
            p,
            "pattern.settle.flip_tolerance",
            st.flip_tolerance,
            1e-6,
            0.5,
            "",
            "use e.g. 0.002 (0.2 % of cells per 100 time units)",
        );
        check_range(p, "pattern.settle.check_every", st.check_every, 1.0, 1e4, "", "use e.g. 50 time units");
        let a = check_range(p, "pattern.settle.min_time", st.min_time, 0.0, 1e6, "", "use e.g. 300 time units");
        let b = check_range(p, "pattern.settle.max_time", st.max_time, 10.0, 1e6, "", "use e.g. 3000 time units");
        if a && b && st.min_time > st.max_time {
            p.push(
                "pattern.settle.min_time",
                format!("({}) exceeds `max_time` ({})", st.min_time, st.max_time),
                "make `min_time` <= `max_time`",
            );
        }
        s.model.validate("pattern.model", p);
    }
}
