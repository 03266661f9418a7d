//! Every model parser on hostile text (issue 17): random byte strings, random mutations
//! of the fixtures, and deep nesting. Each must return a typed error or a model that
//! passes validation; a panic fails the case, a stack overflow the binary.

use cdpr_model::io::{self, caspr, urdf, wirex};
use cdpr_model::{ModelError, RobotModel};
use proptest::prelude::*;

use crate::common::fixture;

fn fixture_text(name: &str) -> String {
    std::fs::read_to_string(fixture(name)).unwrap()
}

/// A parser's answer is acceptable: a valid model (whose geometry can be examined), or an
/// error that says something.
fn acceptable(result: Result<RobotModel, ModelError>) -> Result<(), TestCaseError> {
    match result {
        Ok(model) => {
            prop_assert!(model.validate().is_ok(), "{:?}", model.validate());
            let _ = model.geometry_issues();
        }
        Err(e) => prop_assert!(!e.to_string().is_empty()),
    }
    Ok(())
}

/// Every parser on `text` (CASPR: as the bodies and as the cables file).
fn all_parsers(text: &str, bodies: &str, cables: &str) -> Result<(), TestCaseError> {
    acceptable(io::from_toml_str(text))?;
    acceptable(io::from_json_str(text))?;
    acceptable(wirex::parse(text, "fuzz.wcrfx", "fuzz"))?;
    acceptable(urdf::parse(text, "fuzz.urdf", &urdf::UrdfSettings::default()))?;
    acceptable(caspr::parse(text, "fuzz_bodies.xml", cables, "box_cables.xml"))?;
    acceptable(caspr::parse(bodies, "box_bodies.xml", text, "fuzz_cables.xml"))?;
    Ok(())
}

/// Pieces that steer a mutation towards the parsers' special cases.
const TOKENS: &[&str] = &[
    "<",
    ">",
    "/>",
    "&",
    "&amp;",
    "&#0;",
    "\"",
    "'",
    "=",
    "[",
    "]",
    "{",
    "}",
    ",",
    "\n",
    "-",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "0",
    "1e-320",
    "<!ENTITY e 'x'>",
    "<!DOCTYPE r [",
    "]>",
    "&e;",
    "<![CDATA[",
    "]]>",
    "<!--",
    "-->",
    "[[cables]]",
    "null",
    "true",
    "\u{0}",
    "é",
];

/// One edit of a mutation: at a position (as a fraction of the length), delete, insert a
/// token, or duplicate a slice.
#[derive(Debug, Clone)]
enum Edit {
    Delete(f64, usize),
    Insert(f64, usize),
    Duplicate(f64, usize),
    Byte(f64, u8),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (0.0..1.0, 1usize..40).prop_map(|(at, n)| Edit::Delete(at, n)),
        (0.0..1.0, 0..TOKENS.len()).prop_map(|(at, k)| Edit::Insert(at, k)),
        (0.0..1.0, 1usize..200).prop_map(|(at, n)| Edit::Duplicate(at, n)),
        (0.0..1.0, any::<u8>()).prop_map(|(at, b)| Edit::Byte(at, b)),
    ]
}

fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for e in edits {
        let at = |f: f64, len: usize| ((f * len as f64) as usize).min(len);
        match *e {
            Edit::Delete(f, n) => {
                let i = at(f, bytes.len());
                bytes.drain(i..(i + n).min(bytes.len()));
            }
            Edit::Insert(f, k) => {
                let i = at(f, bytes.len());
                bytes.splice(i..i, TOKENS[k].bytes());
            }
            Edit::Duplicate(f, n) => {
                let i = at(f, bytes.len());
                let piece = bytes[i..(i + n).min(bytes.len())].to_vec();
                bytes.splice(i..i, piece);
            }
            Edit::Byte(f, b) => {
                let i = at(f, bytes.len());
                if i < bytes.len() {
                    bytes[i] = b;
                }
            }
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_bytes_are_errors(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let (bodies, cables) = (fixture_text("caspr_box/box_bodies.xml"), fixture_text("caspr_box/box_cables.xml"));
        all_parsers(&text, &bodies, &cables)?;
    }

    #[test]
    fn mutated_native_files_load_or_fail_cleanly(
        edits in prop::collection::vec(edit(), 1..8),
        json in any::<bool>(),
    ) {
        if json {
            acceptable(io::from_json_str(&mutate(&fixture_text("written/planar4.json"), &edits)))?;
        } else {
            acceptable(io::from_toml_str(&mutate(&fixture_text("box.toml"), &edits)))?;
        }
    }

    #[test]
    fn mutated_wirex_files_load_or_fail_cleanly(edits in prop::collection::vec(edit(), 1..8)) {
        acceptable(wirex::parse(&mutate(&fixture_text("box.wcrfx"), &edits), "box.wcrfx", "box"))?;
    }

    #[test]
    fn mutated_urdf_files_load_or_fail_cleanly(edits in prop::collection::vec(edit(), 1..8)) {
        let settings = urdf::UrdfSettings::default();
        acceptable(urdf::parse(&mutate(&fixture_text("box.urdf"), &edits), "box.urdf", &settings))?;
    }

    #[test]
    fn mutated_caspr_files_load_or_fail_cleanly(
        edits in prop::collection::vec(edit(), 1..8),
        bodies_file in any::<bool>(),
    ) {
        let (mut bodies, mut cables) =
            (fixture_text("caspr_box/box_bodies.xml"), fixture_text("caspr_box/box_cables.xml"));
        if bodies_file {
            bodies = mutate(&bodies, &edits);
        } else {
            cables = mutate(&cables, &edits);
        }
        acceptable(caspr::parse(&bodies, "box_bodies.xml", &cables, "box_cables.xml"))?;
    }
}

/// Nesting this deep, which a recursive parser would answer with a stack overflow.
const DEPTH: usize = 100_000;

fn deep_xml() -> String {
    format!("<robot name=\"r\">{}{}</robot>", "<a>".repeat(DEPTH), "</a>".repeat(DEPTH))
}

#[test]
fn deep_toml_is_an_error() {
    let toml = format!("format = 1\nname = {}{}", "[".repeat(DEPTH), "]".repeat(DEPTH));
    assert!(io::from_toml_str(&toml).is_err());
}

#[test]
fn deep_json_is_an_error() {
    let json = format!("{{\"format\": {}{}}}", "[".repeat(DEPTH), "]".repeat(DEPTH));
    assert!(io::from_json_str(&json).is_err());
}

#[test]
fn deep_wirex_is_an_error() {
    assert!(wirex::parse(&deep_xml(), "deep.wcrfx", "deep").is_err());
}

#[test]
fn deep_urdf_is_an_error() {
    let err = urdf::parse(&deep_xml(), "deep.urdf", &urdf::UrdfSettings::default()).unwrap_err();
    assert_eq!(err.kind(), cdpr_model::ErrorKind::TooLarge, "{err}");
    assert!(err.to_string().contains("nest more than 64 levels"), "{err}");
}

#[test]
fn deep_caspr_is_an_error() {
    let (bodies, cables) =
        (fixture_text("caspr_box/box_bodies.xml"), fixture_text("caspr_box/box_cables.xml"));
    let xml = deep_xml();
    assert!(caspr::parse(&xml, "deep_bodies.xml", &cables, "box_cables.xml").is_err());
    assert!(caspr::parse(&bodies, "box_bodies.xml", &xml, "deep_cables.xml").is_err());
}
