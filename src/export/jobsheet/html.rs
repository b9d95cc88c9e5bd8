//! The few HTML pieces the job sheet is made of: escaped text, numbers that never print `NaN`,
//! tables, fact lists and images inlined as data URIs.

use std::borrow::Cow;

use base64::Engine;
use base64::engine::general_purpose::STANDARD;

/// The files the stages wrote in this run, so the page inlines their bytes instead of encoding
/// the same pictures again.
pub struct Written<'a>(pub &'a [(String, Vec<u8>)]);

impl Written<'_> {
    /// The bytes of the stage file `rel`, or `make()` when the run did not write it.
    pub fn get(&self, rel: &str, make: impl FnOnce() -> Vec<u8>) -> Cow<'_, [u8]> {
        match self.0.iter().find(|(r, _)| r == rel) {
            Some((_, b)) => Cow::Borrowed(b.as_slice()),
            None => Cow::Owned(make()),
        }
    }
}

/// Text escaped for HTML element content and attribute values.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// A number with `digits` decimals, or an en dash when it is not finite (no `NaN` on the page).
pub fn num(x: f64, digits: usize) -> String {
    if x.is_finite() { format!("{x:.digits$}") } else { "\u{2013}".into() }
}

/// An optional number, an en dash when absent.
pub fn opt(x: Option<f64>, digits: usize) -> String {
    x.map(|v| num(v, digits)).unwrap_or_else(|| "\u{2013}".into())
}

/// A table: a header row and body rows of cells that are already HTML.
pub fn table(class: &str, head: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!("<table class=\"{class}\"><thead><tr>");
    for h in head {
        s += &format!("<th>{}</th>", esc(h));
    }
    s += "</tr></thead><tbody>";
    for r in rows {
        s += "<tr>";
        for c in r {
            s += &format!("<td>{c}</td>");
        }
        s += "</tr>";
    }
    s += "</tbody></table>";
    s
}

/// A list of facts: (label, value as HTML) pairs, as a two-column definition list.
pub fn facts(items: &[(&str, String)]) -> String {
    let mut s = String::from("<dl class=\"facts\">");
    for (k, v) in items {
        s += &format!("<dt>{}</dt><dd>{v}</dd>", esc(k));
    }
    s += "</dl>";
    s
}

/// An image inlined as a data URI, with its alternative text and inline style.
pub fn img(mime: &str, bytes: &[u8], alt: &str, style: &str) -> String {
    format!("<img alt=\"{}\" style=\"{}\" src=\"data:{mime};base64,{}\">", esc(alt), esc(style), STANDARD.encode(bytes))
}

/// A figure: an image (HTML) and its caption (HTML).
pub fn figure(image: &str, caption: &str) -> String {
    format!("<figure>{image}<figcaption>{caption}</figcaption></figure>")
}

/// The text with its first letter in upper case.
pub fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

/// A monospaced file name.
pub fn file(name: &str) -> String {
    format!("<code>{}</code>", esc(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_numbers_never_print_nan() {
        assert_eq!(esc("a<b & \"c\" 'd'>"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;");
        assert_eq!(num(1.25, 1), "1.2");
        assert_eq!(num(f64::NAN, 2), "\u{2013}");
        assert_eq!(num(f64::INFINITY, 0), "\u{2013}");
        assert_eq!(opt(None, 1), "\u{2013}");
    }

    #[test]
    fn images_are_data_uris() {
        let s = img("image/png", &[1, 2, 3], "a \"b\"", "width:1mm");
        assert_eq!(s, "<img alt=\"a &quot;b&quot;\" style=\"width:1mm\" src=\"data:image/png;base64,AQID\">");
    }
}
