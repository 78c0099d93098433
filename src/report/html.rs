//! The HTML building blocks of the report pages: escaping, the page skeleton (inline CSS and
//! JavaScript from `assets/`), tables, embedded JSON and inline SVG figures. Everything is
//! written into the one file: no external URL, no network access.

use std::fmt::Write;
use std::path::Path;

/// The page's style sheet.
const CSS: &str = include_str!("assets/report.css");
/// The evaluations table: sort, filter and pages (vanilla JavaScript).
const JS: &str = include_str!("assets/report.js");

/// Escape text for HTML content and attribute values.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// JSON safe inside a `<script>` element: `<`, `>` and `&` (which JSON only holds inside
/// strings) as `\u` escapes, so no text can close the element.
pub fn script_json(value: &serde_json::Value) -> String {
    serde_json::to_string(value)
        .expect("JSON serialises")
        .replace('<', "\\u003c")
        .replace('>', "\\u003e")
        .replace('&', "\\u0026")
}

/// A number for reading: 5 significant digits (scientific outside [1e-3, 1e6)), the full value
/// on hover.
pub fn num(v: f64) -> String {
    if v.is_nan() {
        return "<span class=\"na\">—</span>".into();
    }
    let a = v.abs();
    let short = if v == v.trunc() && a < 1e15 {
        format!("{v}")
    } else if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:.3e}")
    } else {
        let digits = (4 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    format!("<span title=\"{v}\">{}</span>", esc(&short))
}

/// A page under construction.
pub struct Page {
    title: String,
    body: String,
}

impl Page {
    /// A page titled `title`.
    pub fn new(title: &str) -> Self {
        Page {
            title: title.to_string(),
            body: String::new(),
        }
    }

    /// Append raw HTML.
    pub fn raw(&mut self, html: &str) -> &mut Self {
        self.body.push_str(html);
        self
    }

    /// Open a section with a heading (`id` for in-page links).
    pub fn section(&mut self, id: &str, heading: &str) -> &mut Self {
        if !self.body.is_empty() {
            self.body.push_str("</section>\n");
        }
        let _ = writeln!(
            self.body,
            "<section id=\"{}\"><h2>{}</h2>",
            esc(id),
            esc(heading)
        );
        self
    }

    /// A paragraph of plain text.
    pub fn para(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<p>{}</p>", esc(text));
        self
    }

    /// Preformatted text (a command, a study file).
    pub fn pre(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<pre>{}</pre>", esc(text));
        self
    }

    /// JSON data for the script, in a `<script type="application/json">` element.
    pub fn json(&mut self, id: &str, value: &serde_json::Value) -> &mut Self {
        let _ = writeln!(
            self.body,
            "<script type=\"application/json\" id=\"{}\">{}</script>",
            esc(id),
            script_json(value)
        );
        self
    }

    /// The finished document.
    pub fn finish(mut self) -> String {
        if self.body.contains("<section") {
            self.body.push_str("</section>\n");
        }
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; \
             style-src 'unsafe-inline'; script-src 'unsafe-inline'; img-src data:\">\n\
             <title>{}</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n<main>\n<h1>{}</h1>\n{}\
             </main>\n<script>\n{JS}</script>\n</body>\n</html>\n",
            esc(&self.title),
            esc(&self.title),
            self.body
        )
    }
}

/// A table with a header row; cells are HTML (escape text with [`esc`], numbers with [`num`]).
pub fn table(class: &str, header: &[String], rows: &[Vec<String>]) -> String {
    let mut s = format!(
        "<div class=\"scroll\"><table class=\"{}\">\n<thead><tr>",
        esc(class)
    );
    for h in header {
        let _ = write!(s, "<th scope=\"col\">{}</th>", esc(h));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for r in rows {
        s.push_str("<tr>");
        for c in r {
            let _ = write!(s, "<td>{c}</td>");
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody></table></div>\n");
    s
}

/// Key–value rows (`<dl>`); values are HTML.
pub fn facts(items: &[(String, String)]) -> String {
    let mut s = String::from("<dl class=\"facts\">\n");
    for (k, v) in items {
        let _ = writeln!(s, "<dt>{}</dt><dd>{v}</dd>", esc(k));
    }
    s.push_str("</dl>\n");
    s
}

/// An SVG file as an inline figure with its caption; the alt text is the figure's own title
/// (its first text element) and the caption. A file that is not a plain drawing (scripts,
/// links, embedded documents) is not inlined.
pub fn figure(path: &Path, caption: &str) -> anyhow::Result<String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("reading {}: {e}", path.display()))?;
    let start = text
        .find("<svg")
        .ok_or_else(|| anyhow::anyhow!("{}: not an SVG file", path.display()))?;
    let svg = &text[start..];
    let lower = svg.to_ascii_lowercase();
    let bad = [
        "<script",
        "href",
        "<foreignobject",
        "<iframe",
        "<image",
        "url(",
    ]
    .into_iter()
    .find(|b| lower.contains(b))
    .or(event_attribute(&lower).then_some("on…="));
    if let Some(bad) = bad {
        anyhow::bail!(
            "{}: holds `{bad}`, not inlined (only plain drawings are)",
            path.display()
        );
    }
    let title = svg_title(svg).unwrap_or_default();
    let alt = if title.is_empty() {
        caption.to_string()
    } else {
        format!("{title}. {caption}")
    };
    let name = path
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    let open_end = svg.find('>').map_or(4, |i| i);
    let (open, rest) = svg.split_at(open_end);
    Ok(format!(
        "<figure>\n{open} role=\"img\" aria-label=\"{}\"><title>{}</title>{}\n\
         <figcaption><b>{}</b> — {}</figcaption>\n</figure>\n",
        esc(&alt),
        esc(&alt),
        &rest[1..],
        esc(&title_or(&title, &name)),
        esc(caption)
    ))
}

/// Does the (lower-cased) markup hold an event-handler attribute (` onload=`, ` onclick =`, …)?
fn event_attribute(lower: &str) -> bool {
    lower.match_indices(" on").any(|(i, _)| {
        let in_tag = lower[..i].rfind('<') > lower[..i].rfind('>');
        let rest = lower[i + 3..].trim_start_matches(|c: char| c.is_ascii_alphabetic());
        in_tag && rest.len() < lower.len() - i - 3 && rest.trim_start().starts_with('=')
    })
}

fn title_or(title: &str, name: &str) -> String {
    if title.is_empty() {
        name.to_string()
    } else {
        title.to_string()
    }
}

/// The text of the first `<text>` element of an SVG (its figure title), entities kept.
fn svg_title(svg: &str) -> Option<String> {
    let i = svg.find("<text")?;
    let body = &svg[i..];
    let a = body.find('>')? + 1;
    let b = body.find("</text>")?;
    let t = body.get(a..b)?.trim();
    Some(
        t.replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&amp;", "&"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_numbers() {
        assert_eq!(
            esc("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
        let j = script_json(&serde_json::json!({"t": "</script><b>&"}));
        assert!(!j.contains('<') && !j.contains('>') && !j.contains('&'));
        let back: serde_json::Value = serde_json::from_str(&j).unwrap();
        assert_eq!(back["t"], "</script><b>&");
        assert_eq!(num(3.0), "<span title=\"3\">3</span>");
        assert_eq!(
            num(0.123456789),
            "<span title=\"0.123456789\">0.12346</span>"
        );
        assert_eq!(num(1.5e-7), "<span title=\"0.00000015\">1.500e-7</span>");
        assert!(num(f64::NAN).contains('—'));
    }

    #[test]
    fn figures_inline_plain_drawings_only() {
        let dir = std::env::temp_dir().join(format!("rehabtune-html-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let plain = dir.join("plain.svg");
        std::fs::write(
            &plain,
            "<svg width=\"10\" height=\"10\" xmlns=\"http://www.w3.org/2000/svg\">\n\
             <text x=\"1\" y=\"1\">A &amp; B</text>\n<text>one = 1</text><rect fill=\"none\"/></svg>",
        )
        .unwrap();
        let f = figure(&plain, "the caption").unwrap();
        assert!(f.contains("role=\"img\" aria-label=\"A &amp; B. the caption\""));
        assert!(f.contains("<title>A &amp; B. the caption</title>"));
        assert!(f.contains("<figcaption><b>A &amp; B</b> — the caption</figcaption>"));
        for bad in [
            "<svg><script>alert(1)</script></svg>",
            "<svg><rect onload=\"alert(1)\"/></svg>",
            "<svg><image href=\"https://example.com/x.png\"/></svg>",
        ] {
            let p = dir.join("bad.svg");
            std::fs::write(&p, bad).unwrap();
            assert!(figure(&p, "c").is_err(), "{bad}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
