//! Writing HTML: escaping, tables, numbers.

use std::fmt::Write;

/// `s` with `& < > " '` escaped, for text and attribute values.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// Text for the inside of a `<script>` element: `</` written `<\/` so that no `</script>`
/// inside ends it early (the same string to JavaScript and JSON).
pub fn script_text(s: &str) -> String {
    s.replace("</", "<\\/")
}

/// A number for a table: 5 significant digits, exponent form for very large or small ones.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "–".into()
        } else {
            format!("{v}")
        };
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.4e}")
    } else {
        let digits = if a == 0.0 {
            0
        } else {
            (4 - a.log10().floor() as i32).clamp(0, 8) as usize
        };
        format!("{v:.digits$}")
    }
}

/// A number of a JSON value (`–` when it is not one).
pub fn jnum(v: &serde_json::Value) -> String {
    v.as_f64().map(num).unwrap_or_else(|| "–".into())
}

/// An HTML table of already escaped cells; `class` on the table.
pub struct Table {
    head: Vec<String>,
    rows: Vec<Vec<String>>,
    class: &'static str,
}

impl Table {
    pub fn new(head: &[&str]) -> Self {
        Self {
            head: head.iter().map(|h| esc(h)).collect(),
            rows: Vec::new(),
            class: "td-table",
        }
    }

    /// A row of plain text cells (escaped here).
    pub fn row(&mut self, cells: &[String]) -> &mut Self {
        self.rows.push(cells.iter().map(|c| esc(c)).collect());
        self
    }

    /// A row of HTML cells (the caller escaped them).
    pub fn row_html(&mut self, cells: Vec<String>) -> &mut Self {
        self.rows.push(cells);
        self
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    pub fn html(&self) -> String {
        let mut s = format!("<table class=\"{}\">", self.class);
        if self.head.iter().any(|h| !h.is_empty()) {
            s.push_str("<thead><tr>");
            for h in &self.head {
                let _ = write!(s, "<th>{h}</th>");
            }
            s.push_str("</tr></thead>");
        }
        s.push_str("<tbody>");
        for r in &self.rows {
            s.push_str("<tr>");
            for c in r {
                let _ = write!(s, "<td>{c}</td>");
            }
            s.push_str("</tr>");
        }
        s.push_str("</tbody></table>");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_numbers() {
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(script_text("x = '</script>';"), "x = '<\\/script>';");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.5104), "1.5104");
        assert_eq!(num(14.3126), "14.313");
        assert_eq!(num(2.79407e-2), "0.027941");
        assert_eq!(num(1.2e-5), "1.2000e-5");
        assert_eq!(num(f64::NAN), "–");
    }
}
