//! Small helpers shared by the XML importers (WireX, CASPR, URDF line look-ups).
//!
//! Every error they make carries the file, the element and its 1-based line, taken from
//! `roxmltree`'s byte ranges.

use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

use nalgebra::Vector3;
use roxmltree::{Document, Node, ParsingOptions};

use crate::error::{ErrorKind, ModelError, Result};
use crate::limits::{MAX_ENTITY_EXPANSION_BYTES, MAX_XML_DEPTH};

/// How deep entity references nest before the parser gives up (roxmltree stops at 10
/// levels); sizes are counted one level further, so that the estimate stays an upper
/// bound of what the parser would build.
const ENTITY_DEPTH: usize = 12;

/// What the entity references of a document add to it, as [`entity_expansion`] counts.
#[derive(Debug, Default, PartialEq)]
struct Expansion<'a> {
    /// The bytes of replacement text that all references outside the DTD insert.
    bytes: u64,
    /// The entity whose references insert the most, and how much.
    largest_name: &'a str,
    largest_bytes: u64,
}

/// The `&name;` references in `text`, by name (character references `&#..;` excluded).
fn references(text: &str) -> impl Iterator<Item = &str> {
    text.split('&').skip(1).filter_map(|rest| {
        let name = &rest[..rest.find(';')?];
        let plain = !name.is_empty()
            && !name.starts_with('#')
            && !name.contains(|c: char| c.is_whitespace() || c == '<' || c == '>');
        plain.then_some(name)
    })
}

/// The internal entity declarations `(name, value)` of the document's DTD, in order, and
/// where the document after the DTD starts; `None` without an internal DTD subset, or
/// when the DTD cannot be read (the parser refuses such a DTD before it expands
/// anything).
fn entity_declarations(text: &str) -> Option<(Vec<(&str, &str)>, usize)> {
    let bytes = text.as_bytes();
    // The DTD comes before the root element, after the XML declaration, comments and
    // processing instructions (a `<!DOCTYPE` inside a comment is no DTD).
    let mut pos = text.len() - text.trim_start_matches('\u{feff}').len();
    loop {
        pos += text[pos..].len() - text[pos..].trim_start().len();
        let rest = &text[pos..];
        if rest.starts_with("<?") {
            pos += rest.find("?>")? + 2;
        } else if rest.starts_with("<!--") {
            pos += rest.find("-->")? + 3;
        } else if rest.starts_with("<!DOCTYPE") {
            break;
        } else {
            return None;
        }
    }
    pos += "<!DOCTYPE".len();
    // The doctype's name and external id, to its internal subset `[` (quoted literals
    // may hold brackets).
    loop {
        match *bytes.get(pos)? {
            b'[' => break,
            b'>' => return None,
            q @ (b'"' | b'\'') => pos += 1 + text[pos + 1..].find(q as char)?,
            _ => {}
        }
        pos += 1;
    }
    pos += 1;
    let mut declarations = Vec::new();
    loop {
        while bytes.get(pos)?.is_ascii_whitespace() {
            pos += 1;
        }
        let rest = &text[pos..];
        if rest.starts_with(']') {
            let body = pos + rest.find('>')? + 1;
            return Some((declarations, body));
        } else if rest.starts_with("<!--") {
            pos += rest.find("-->")? + 3;
        } else if rest.starts_with("<?") {
            pos += rest.find("?>")? + 2;
        } else if rest.starts_with("<!") {
            if let Some(decl) = rest.strip_prefix("<!ENTITY") {
                let decl = decl.trim_start();
                let decl = decl.strip_prefix('%').unwrap_or(decl).trim_start();
                let name_end = decl.find(|c: char| c.is_whitespace())?;
                let definition = decl[name_end..].trim_start();
                if let Some(q) = definition.chars().next().filter(|&c| c == '"' || c == '\'') {
                    let value = &definition[1..];
                    declarations.push((&decl[..name_end], &value[..value.find(q)?]));
                }
            }
            // To the declaration's `>`, outside quoted literals.
            let mut quote = None;
            loop {
                let b = *bytes.get(pos)?;
                match quote {
                    Some(q) if b == q => quote = None,
                    Some(_) => {}
                    None if b == b'"' || b == b'\'' => quote = Some(b),
                    None if b == b'>' => break,
                    None => {}
                }
                pos += 1;
            }
            pos += 1;
        } else {
            return None;
        }
    }
}

/// An upper bound of the text that the entity references of `text` insert when it is
/// parsed: each entity's size is its value's length plus the sizes of the references in
/// it, to [`ENTITY_DEPTH`] levels (deeper nesting, including loops, is a parse error).
/// Linear in the length of the text, with no recursion.
fn entity_expansion(text: &str) -> Expansion<'_> {
    let Some((declarations, body)) = entity_declarations(text) else {
        return Expansion::default();
    };
    // The parser takes the first declaration of a name.
    let mut index = std::collections::BTreeMap::new();
    for (k, (name, _)) in declarations.iter().enumerate() {
        index.entry(*name).or_insert(k);
    }
    let inner: Vec<Vec<usize>> = declarations
        .iter()
        .map(|(_, value)| references(value).filter_map(|r| index.get(r).copied()).collect())
        .collect();
    let mut sizes: Vec<u64> = declarations.iter().map(|(_, v)| v.len() as u64).collect();
    for _ in 0..ENTITY_DEPTH {
        sizes = declarations
            .iter()
            .zip(&inner)
            .map(|((_, value), refs)| {
                refs.iter().fold(value.len() as u64, |sum, &r| sum.saturating_add(sizes[r]))
            })
            .collect();
    }
    let mut per_entity = std::vec![0u64; declarations.len()];
    for name in references(&text[body..]) {
        if let Some(&k) = index.get(name) {
            per_entity[k] = per_entity[k].saturating_add(sizes[k]);
        }
    }
    let mut expansion = Expansion::default();
    for (k, &bytes) in per_entity.iter().enumerate() {
        expansion.bytes = expansion.bytes.saturating_add(bytes);
        if bytes > expansion.largest_bytes {
            expansion.largest_bytes = bytes;
            expansion.largest_name = declarations[k].0;
        }
    }
    expansion
}

/// Parses `text`; DTDs are allowed because CASPR files declare one (it is not loaded).
/// A document whose entity references would expand to more than
/// [`MAX_ENTITY_EXPANSION_BYTES`] is refused before it is parsed.
pub(crate) fn parse_document<'a>(text: &'a str, source: &str) -> Result<Document<'a>> {
    let expansion = entity_expansion(text);
    if expansion.bytes > MAX_ENTITY_EXPANSION_BYTES {
        return Err(ModelError::new(ErrorKind::TooLarge).with_file(source).with_detail(format!(
            "its XML entity references expand to {} bytes or more (`&{};` alone to {} bytes), \
             more than the limit of {MAX_ENTITY_EXPANSION_BYTES} bytes",
            expansion.bytes, expansion.largest_name, expansion.largest_bytes
        )));
    }
    let options = ParsingOptions { allow_dtd: true, ..ParsingOptions::default() };
    let doc = Document::parse_with_options(text, options).map_err(|e| {
        ModelError::new(ErrorKind::Parse)
            .with_file(source)
            .with_line(e.pos().row as usize)
            .with_detail(format!("not well-formed XML: {e}"))
    })?;
    // urdf-rs reads the text again with a recursive parser, which a deep enough nesting
    // sends past the end of the stack; no robot file nests more than a few levels.
    // Counting at most MAX_XML_DEPTH + 1 ancestors per element keeps this linear.
    let too_deep = doc.descendants().find(|n| {
        n.is_element()
            && n.ancestors().filter(Node::is_element).take(MAX_XML_DEPTH + 1).count()
                > MAX_XML_DEPTH
    });
    if let Some(node) = too_deep {
        return Err(ModelError::new(ErrorKind::TooLarge)
            .with_file(source)
            .with_line(line_of(node))
            .with_detail(format!(
                "its elements nest more than {MAX_XML_DEPTH} levels deep, the limit"
            )));
    }
    Ok(doc)
}

/// The 1-based line where `node` starts.
pub(crate) fn line_of(node: Node<'_, '_>) -> usize {
    node.document().text_pos_at(node.range().start).row as usize
}

/// A `Parse` error located at `node`.
pub(crate) fn error_at(node: Node<'_, '_>, source: &str, detail: impl Into<String>) -> ModelError {
    ModelError::new(ErrorKind::Parse)
        .with_file(source)
        .with_line(line_of(node))
        .with_detail(detail.into())
}

/// The element children of `node`.
pub(crate) fn elements<'a, 'i>(node: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(Node::is_element)
}

/// The first child element named `name`.
pub(crate) fn child<'a, 'i>(node: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
    elements(node).find(|c| c.tag_name().name() == name)
}

/// The first child element named `name`, or an error naming the parent and its line.
pub(crate) fn required_child<'a, 'i>(
    node: Node<'a, 'i>,
    name: &str,
    source: &str,
) -> Result<Node<'a, 'i>> {
    child(node, name).ok_or_else(|| {
        error_at(
            node,
            source,
            format!("element <{}> has no child <{name}>", node.tag_name().name()),
        )
        .with_field(name)
    })
}

/// Parses one number; `what` names it in errors. Non-finite values are rejected here,
/// where the line is still known.
fn number(text: &str, node: Node<'_, '_>, source: &str, what: &str) -> Result<f64> {
    let v: f64 = text.trim().parse().map_err(|_| {
        error_at(node, source, format!("`{what}` is not a number: {:?}", text.trim()))
            .with_field(what)
    })?;
    if !v.is_finite() {
        return Err(ModelError::new(ErrorKind::NonFinite)
            .with_file(source)
            .with_line(line_of(node))
            .with_field(what)
            .with_value(v));
    }
    Ok(v)
}

/// An optional numeric attribute.
pub(crate) fn attr_f64(node: Node<'_, '_>, name: &str, source: &str) -> Result<Option<f64>> {
    let what = format!("{}.{name}", node.tag_name().name());
    node.attribute(name).map(|t| number(t, node, source, &what)).transpose()
}

/// A required numeric attribute.
pub(crate) fn required_attr_f64(node: Node<'_, '_>, name: &str, source: &str) -> Result<f64> {
    attr_f64(node, name, source)?.ok_or_else(|| {
        let element = node.tag_name().name();
        error_at(node, source, format!("element <{element}> has no attribute `{name}`"))
            .with_field(format!("{element}.{name}"))
    })
}

/// A point from the attributes `x`, `y`, `z`, all required.
pub(crate) fn attr_point(node: Node<'_, '_>, source: &str) -> Result<Vector3<f64>> {
    Ok(Vector3::new(
        required_attr_f64(node, "x", source)?,
        required_attr_f64(node, "y", source)?,
        required_attr_f64(node, "z", source)?,
    ))
}

/// The text of an element as a number.
pub(crate) fn text_f64(node: Node<'_, '_>, source: &str) -> Result<f64> {
    let name = node.tag_name().name().to_string();
    number(node.text().unwrap_or(""), node, source, &name)
}

/// The text of an element as exactly `N` whitespace-separated numbers.
pub(crate) fn text_numbers<const N: usize>(node: Node<'_, '_>, source: &str) -> Result<[f64; N]> {
    let name = node.tag_name().name().to_string();
    let parts: Vec<&str> = node.text().unwrap_or("").split_whitespace().collect();
    if parts.len() != N {
        return Err(error_at(
            node,
            source,
            format!("<{name}> needs {N} numbers, found {}: {:?}", parts.len(), parts.join(" ")),
        )
        .with_field(name));
    }
    let mut out = [0.0; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = number(p, node, source, &name)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_entity_referenced_many_times_is_counted_in_full() {
        let value = "x".repeat(1000);
        let body = "&big;".repeat(2000);
        let text = format!("<!DOCTYPE r [<!ENTITY big \"{value}\">]><r a='&big;'>{body}</r>");
        let e = entity_expansion(&text);
        assert_eq!((e.bytes, e.largest_name, e.largest_bytes), (2_001_000, "big", 2_001_000));
    }

    #[test]
    fn nested_entities_multiply() {
        let text = "<!DOCTYPE r [\n<!-- a [comment] > -->\n<!ENTITY a 'abc'>\n\
                    <!ENTITY % p \"x\">\n<!ENTITY b \"&a;&a;&#38;\">\n\
                    <!ELEMENT r ANY>\n<!ENTITY a 'ignored, the first wins'>\n]>\n\
                    <r>&b;&b;&a;&#x41;&amp;</r>";
        // b: the 11 bytes of its value plus two a's of 3; two b's and one a.
        let bound = entity_expansion(text).bytes;
        assert_eq!(bound, 2 * (11 + 6) + 3);
        // What the parser builds ("abcabc&" twice, "abc", "A&") is within the bound.
        let doc = parse_document(text, "test").unwrap();
        assert_eq!(doc.root_element().text(), Some("abcabc&abcabc&abcA&"));
    }

    #[test]
    fn a_doctype_in_a_comment_does_not_hide_the_real_one() {
        let text = "<?xml version='1.0'?>\n<!-- <!DOCTYPE x> -->\n<?pi [?>\n\
                    <!DOCTYPE r [<!ENTITY e 'xyz'>]><r>&e;&e;</r>";
        assert_eq!(entity_expansion(text).bytes, 6);
    }

    #[test]
    fn loops_are_bounded() {
        let text = "<!DOCTYPE r [<!ENTITY a '&b;'><!ENTITY b '&a;'>]><r>&a;</r>";
        assert!(entity_expansion(text).bytes < 100);
    }

    #[test]
    fn documents_without_an_internal_subset_expand_nothing() {
        for text in [
            "<r>&amp;</r>",
            "<!DOCTYPE r SYSTEM 'r.dtd'><r/>",
            "<!DOCTYPE r SYSTEM '[x]'><r/>",
            "<!DOCTYPE r [<!ENTITY a 'x'",
            "<!DOCTYPE",
            "<r/><!DOCTYPE r [<!ENTITY a 'x'>]>",
        ] {
            assert_eq!(entity_expansion(text), Expansion::default(), "{text}");
        }
    }
}
