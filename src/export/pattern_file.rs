//! The pattern container (`*.fspat`): a lossless, self-describing file of one face's texture.
//!
//! Layout (documented in docs/formats.md):
//!
//! ```text
//! FSPA-PATTERN 1\n
//! <one line of JSON: the header>\n
//! <the arrays, back to back, little-endian, in the order the header lists them>
//! ```
//!
//! The header holds the face, the cache key, the method, the grid (`nx`, `ny`, `hx`, `hy`,
//! `x0`, `y0` in mm), the threshold, the metrics and run summary, and the array table
//! (`name`, numpy `dtype`, `shape` = [ny, nx], byte `offset` from the start of the array block).
//! Arrays: `u` (f32), `stiff` (u8), `active` (u8), `a11`, `a12`, `a22` (f64). Python reads it with
//! `json.loads` on the second line and `numpy.frombuffer` on the rest.

use serde::{Deserialize, Serialize};

use crate::field::{Face, Tensor2};
use crate::pattern::{FacePattern, GridSpec, RunSummary, TextureMetrics};

const MAGIC: &str = "FSPA-PATTERN 1\n";

#[derive(Debug, Serialize, Deserialize)]
struct ArrayEntry {
    name: String,
    dtype: String,
    shape: [usize; 2],
    offset: usize,
    bytes: usize,
}

#[derive(Debug, Serialize, Deserialize)]
struct Header {
    format: String,
    version: u32,
    face: Face,
    key: String,
    method: String,
    grid: GridSpec,
    threshold: f32,
    metrics: TextureMetrics,
    run: Option<RunSummary>,
    arrays: Vec<ArrayEntry>,
}

/// Encodes a face pattern.
pub fn encode(p: &FacePattern) -> Vec<u8> {
    let n = p.grid.cells();
    let shape = [p.grid.ny, p.grid.nx];
    let mut arrays = Vec::new();
    let mut offset = 0;
    for (name, dtype, size) in [
        ("u", "<f4", 4),
        ("stiff", "|u1", 1),
        ("active", "|u1", 1),
        ("a11", "<f8", 8),
        ("a12", "<f8", 8),
        ("a22", "<f8", 8),
    ] {
        arrays.push(ArrayEntry { name: name.into(), dtype: dtype.into(), shape, offset, bytes: n * size });
        offset += n * size;
    }
    let header = Header {
        format: "fspa-pattern".into(),
        version: 1,
        face: p.face,
        key: p.key.clone(),
        method: p.method.clone(),
        grid: p.grid,
        threshold: p.threshold,
        metrics: p.metrics.clone(),
        run: p.run.clone(),
        arrays,
    };
    let mut out = Vec::with_capacity(offset + 4096);
    out.extend_from_slice(MAGIC.as_bytes());
    out.extend_from_slice(serde_json::to_string(&header).expect("header serialises").as_bytes());
    out.push(b'\n');
    for v in &p.u {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&p.stiff);
    out.extend_from_slice(&p.active);
    for get in [|t: &Tensor2| t.a11, |t: &Tensor2| t.a12, |t: &Tensor2| t.a22] {
        for t in &p.orientation {
            out.extend_from_slice(&get(t).to_le_bytes());
        }
    }
    out
}

/// Decodes a pattern container; the error says what is wrong with the file.
pub fn decode(bytes: &[u8]) -> Result<FacePattern, String> {
    let rest = bytes
        .strip_prefix(MAGIC.as_bytes())
        .ok_or("not an fspa pattern file (the first line is not `FSPA-PATTERN 1`)")?;
    let nl = rest.iter().position(|&b| b == b'\n').ok_or("the header line is not terminated")?;
    let header: Header = serde_json::from_slice(&rest[..nl]).map_err(|e| format!("the header is not valid: {e}"))?;
    let data = &rest[nl + 1..];
    let n = header.grid.nx.checked_mul(header.grid.ny).ok_or("the grid size overflows")?;
    if n == 0 {
        return Err("the grid is empty".into());
    }
    let arr = |name: &str, size: usize| -> Result<&[u8], String> {
        let e = header.arrays.iter().find(|a| a.name == name).ok_or(format!("array `{name}` is missing"))?;
        if n.checked_mul(size) != Some(e.bytes) || e.offset.checked_add(e.bytes).is_none_or(|end| end > data.len()) {
            return Err(format!("array `{name}` does not fit the file"));
        }
        Ok(&data[e.offset..e.offset + e.bytes])
    };
    let f64s = |b: &[u8]| -> Vec<f64> {
        b.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect()
    };
    let u: Vec<f32> =
        arr("u", 4)?.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes"))).collect();
    if u.iter().any(|v| !v.is_finite()) {
        return Err("array `u` holds non-finite values".into());
    }
    let (a11, a12, a22) = (f64s(arr("a11", 8)?), f64s(arr("a12", 8)?), f64s(arr("a22", 8)?));
    Ok(FacePattern {
        face: header.face,
        key: header.key,
        method: header.method,
        grid: header.grid,
        u,
        threshold: header.threshold,
        stiff: arr("stiff", 1)?.to_vec(),
        active: arr("active", 1)?.to_vec(),
        orientation: (0..n).map(|k| Tensor2 { a11: a11[k], a12: a12[k], a22: a22[k] }).collect(),
        metrics: header.metrics,
        run: header.run,
    })
}

/// Reads only the cache key of an encoded pattern (cheap check before a full decode).
pub fn peek_key(bytes: &[u8]) -> Option<String> {
    let rest = bytes.strip_prefix(MAGIC.as_bytes())?;
    let nl = rest.iter().position(|&b| b == b'\n')?;
    #[derive(Deserialize)]
    struct K {
        key: String,
    }
    serde_json::from_slice::<K>(&rest[..nl]).ok().map(|k| k.key)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::FaceField;
    use crate::geom::RectMm;
    use crate::pattern::PatternSettings;
    use crate::pattern::Settle;
    use crate::pattern::{FaceJob, TextureSource, generate};
    use crate::progress::Silent;

    #[test]
    fn roundtrip_is_lossless() {
        let settings =
            PatternSettings { settle: Settle { max_time: 100.0, ..Default::default() }, ..Default::default() };
        let src = TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(0.2, 0.9)));
        let job = FaceJob {
            face: Face::Bottom,
            source: &src,
            zone: RectMm { x0: 0.0, y0: 0.0, x1: 60.0, y1: 40.0 },
            valve: None,
            mask: None,
            settings: &settings,
        };
        let (p, _) = generate(&job, "abc", &Silent).unwrap();
        let bytes = encode(&p);
        assert_eq!(peek_key(&bytes).as_deref(), Some("abc"));
        assert_eq!(decode(&bytes).unwrap(), p);
        assert!(decode(&bytes[..bytes.len() - 1]).is_err());
        assert!(decode(b"hello").is_err());
    }
}
