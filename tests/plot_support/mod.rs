//! Checks shared by the figure tests: a minimal XML well-formedness check for the SVGs (with the
//! text of every element) and a PNG check (size from the header, and not blank).

#![allow(dead_code)]

use std::path::Path;

/// Parse `xml` and return the text content of every element, or the first well-formedness error.
/// Handles the XML declaration, comments, CDATA, attributes in single or double quotes, empty
/// elements and the five predefined entities plus numeric character references.
pub fn xml_texts(xml: &str) -> Result<Vec<String>, String> {
    let b = xml.as_bytes();
    let mut i = 0;
    let mut stack: Vec<String> = Vec::new();
    let mut texts = Vec::new();
    let mut roots = 0;
    let mut text = String::new();
    while i < b.len() {
        if b[i] != b'<' {
            let end = xml[i..].find('<').map_or(b.len(), |j| i + j);
            let raw = &xml[i..end];
            if stack.is_empty() && !raw.trim().is_empty() {
                return Err(format!("text outside the root element at byte {i}"));
            }
            text.push_str(&unescape(raw)?);
            i = end;
            continue;
        }
        let rest = &xml[i..];
        if rest.starts_with("<?") {
            i += rest.find("?>").ok_or("unterminated <?")? + 2;
        } else if rest.starts_with("<!--") {
            i += rest.find("-->").ok_or("unterminated comment")? + 3;
        } else if rest.starts_with("<![CDATA[") {
            let j = rest.find("]]>").ok_or("unterminated CDATA")?;
            text.push_str(&rest[9..j]);
            i += j + 3;
        } else if rest.starts_with("<!") {
            i += rest.find('>').ok_or("unterminated <!")? + 1;
        } else if let Some(r) = rest.strip_prefix("</") {
            let j = r.find('>').ok_or("unterminated end tag")?;
            let name = r[..j].trim();
            let open = stack
                .pop()
                .ok_or(format!("</{name}> without a start tag"))?;
            if open != name {
                return Err(format!("</{name}> closes <{open}>"));
            }
            texts.push(std::mem::take(&mut text).trim().to_string());
            i += j + 3;
        } else {
            // Start or empty-element tag: name, then attributes.
            let mut j = i + 1;
            let name_start = j;
            while j < b.len() && !b[j].is_ascii_whitespace() && b[j] != b'>' && b[j] != b'/' {
                j += 1;
            }
            let name = &xml[name_start..j];
            if name.is_empty() {
                return Err(format!("empty tag name at byte {i}"));
            }
            let mut attrs = Vec::new();
            loop {
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                if j >= b.len() {
                    return Err(format!("unterminated <{name}>"));
                }
                if b[j] == b'>' || (b[j] == b'/' && b.get(j + 1) == Some(&b'>')) {
                    break;
                }
                let a0 = j;
                while j < b.len() && b[j] != b'=' && !b[j].is_ascii_whitespace() {
                    j += 1;
                }
                let attr = xml[a0..j].to_string();
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                if b.get(j) != Some(&b'=') {
                    return Err(format!("attribute {attr} of <{name}> has no value"));
                }
                j += 1;
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                let q = *b.get(j).ok_or("unterminated attribute")?;
                if q != b'"' && q != b'\'' {
                    return Err(format!("unquoted attribute {attr} of <{name}>"));
                }
                let v0 = j + 1;
                let v1 = xml[v0..]
                    .find(q as char)
                    .ok_or(format!("unterminated value of {attr}"))?
                    + v0;
                if xml[v0..v1].contains('<') {
                    return Err(format!("'<' in attribute {attr} of <{name}>"));
                }
                unescape(&xml[v0..v1])?;
                if attrs.contains(&attr) {
                    return Err(format!("duplicate attribute {attr} of <{name}>"));
                }
                attrs.push(attr);
                j = v1 + 1;
            }
            if stack.is_empty() {
                roots += 1;
                if roots > 1 {
                    return Err("more than one root element".into());
                }
            }
            if b[j] == b'/' {
                texts.push(String::new());
                j += 2;
            } else {
                stack.push(name.to_string());
                text.clear();
                j += 1;
            }
            i = j;
        }
    }
    if let Some(open) = stack.pop() {
        return Err(format!("<{open}> is never closed"));
    }
    if roots == 0 {
        return Err("no root element".into());
    }
    Ok(texts)
}

fn unescape(s: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        let j = rest[i..]
            .find(';')
            .ok_or(format!("unterminated entity in {s:?}"))?
            + i;
        let ent = &rest[i + 1..j];
        let c = match ent {
            "lt" => '<',
            "gt" => '>',
            "amp" => '&',
            "quot" => '"',
            "apos" => '\'',
            _ if ent.starts_with("#x") => u32::from_str_radix(&ent[2..], 16)
                .ok()
                .and_then(char::from_u32)
                .ok_or(format!("bad reference &{ent};"))?,
            _ if ent.starts_with('#') => ent[1..]
                .parse::<u32>()
                .ok()
                .and_then(char::from_u32)
                .ok_or(format!("bad reference &{ent};"))?,
            _ => return Err(format!("unknown entity &{ent};")),
        };
        out.push(c);
        rest = &rest[j + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Check that the SVG file is well-formed XML and contains each of `texts` as an element's text.
pub fn check_svg(path: &Path, texts: &[&str]) {
    let xml = std::fs::read_to_string(path).unwrap();
    let found =
        xml_texts(&xml).unwrap_or_else(|e| panic!("{}: not well-formed: {e}", path.display()));
    for t in texts {
        assert!(
            found.iter().any(|f| f.contains(t)),
            "{}: no text {t:?}",
            path.display()
        );
    }
}

/// Decode the PNG at `path`; check its size and that it is not blank: at least `min_ink` of the
/// pixels differ from white and at least some are coloured (data lines, not only black text).
pub fn check_png(path: &Path, size: (u32, u32), min_ink: f64) {
    let file = std::fs::File::open(path).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    let mut reader = decoder.read_info().unwrap();
    let info = reader.info();
    assert_eq!((info.width, info.height), size, "{}: size", path.display());
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).unwrap();
    let bytes = &buf[..frame.buffer_size()];
    let channels = frame.color_type.samples();
    assert!(channels >= 3, "{}: not RGB", path.display());
    let mut ink = 0usize;
    let mut colour = 0usize;
    for px in bytes.chunks(channels) {
        let (r, g, b) = (px[0] as i32, px[1] as i32, px[2] as i32);
        if r < 250 || g < 250 || b < 250 {
            ink += 1;
        }
        if (r - g).abs().max((g - b).abs()).max((r - b).abs()) > 60 {
            colour += 1;
        }
    }
    let n = (size.0 * size.1) as f64;
    assert!(
        ink as f64 / n >= min_ink,
        "{}: only {ink} non-white pixels",
        path.display()
    );
    assert!(
        colour > 500,
        "{}: only {colour} coloured pixels",
        path.display()
    );
}

#[test]
fn xml_checker_accepts_and_rejects() {
    let ok = r#"<?xml version="1.0"?><svg a="1" b='2'><text x="0">A &amp; B</text><g/></svg>"#;
    assert_eq!(xml_texts(ok).unwrap()[0], "A & B");
    for bad in [
        "<svg><text></svg>",
        "<svg a=1></svg>",
        "<svg></svg><svg></svg>",
        "<svg>&nope;</svg>",
        "<svg a='1' a='2'></svg>",
        "<svg>",
    ] {
        assert!(xml_texts(bad).is_err(), "accepted {bad}");
    }
}
