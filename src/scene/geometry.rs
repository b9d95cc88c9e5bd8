//! What a sheet implies on the flat: the texture zone (inside the seal band) and the valve zone
//! cut out of it.

use crate::geom::RectMm;
use crate::outline::{RectSheet, SheetShape};

use super::{Sheet, ValveEnd};

impl Sheet {
    /// A rectangular sheet of `length_mm` x `width_mm` with a seal band and the default valve.
    pub fn rectangle(length_mm: f64, width_mm: f64, seal_band_mm: f64) -> Self {
        Sheet {
            length_mm,
            width_mm,
            outline: None,
            outline_units: None,
            outline_tolerance_mm: None,
            seal_band_mm,
            valve: Default::default(),
            assembly: Default::default(),
            fold_at_mm: None,
            tip_mm: None,
            axis: None,
        }
    }

    /// The shape of a sheet of `length_mm` x `width_mm` (an outline sheet's comes from its
    /// file, [`crate::outline::sheet_shape`]).
    pub fn rect_shape(&self) -> SheetShape {
        let r = RectSheet {
            length_mm: self.length_mm,
            width_mm: self.width_mm,
            zone: self.texture_zone(),
            valve: self.valve_zone(),
        };
        SheetShape::rectangle(r, self.valve.end != ValveEnd::End, self.assembly)
    }

    /// The texture zone: the sheet inside the seal band (the valve zone is cut out of it, see
    /// [`Sheet::valve_zone`]).
    pub fn texture_zone(&self) -> RectMm {
        let s = self.seal_band_mm;
        RectMm { x0: s, y0: s, x1: self.length_mm - s, y1: self.width_mm - s }
    }

    /// The valve zone inside the texture zone, if any.
    pub fn valve_zone(&self) -> Option<RectMm> {
        let t = self.texture_zone();
        let v = &self.valve;
        if v.end == ValveEnd::None || v.length_mm <= 0.0 || v.width_mm <= 0.0 {
            return None;
        }
        let yc = 0.5 * self.width_mm;
        let half = 0.5 * v.width_mm.min(t.height());
        let (x0, x1) = match v.end {
            ValveEnd::Start => (t.x0, t.x0 + v.length_mm),
            ValveEnd::End => (t.x1 - v.length_mm, t.x1),
            ValveEnd::None => unreachable!("handled above"),
        };
        Some(RectMm { x0, y0: yc - half, x1, y1: yc + half })
    }
}
