//! Hostile and careless input to the loaders (issue 17, the model-file half): every case
//! runs the binary under a memory limit and a timeout ([`run_limited`]) and checks the
//! exit code and the message. The inputs are built here, in a temporary folder: entity
//! bombs, files over the size limit (sparse, so they cost no disk), FIFOs, degenerate
//! robots, an overflowing mass, a file name with a comma.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use cdpr::model::{io, presets};
use nalgebra::Vector3;

use crate::limits::run_limited;

/// The address space a refused input may use: far below the gigabytes the expansions
/// and allocations asked for before they were capped.
const MEMORY: u64 = 512 << 20;
/// Far longer than any refusal takes; a FIFO blocked forever before.
const TIMEOUT: Duration = Duration::from_secs(60);

fn dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("hostile_model");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("cdpr-model/tests/fixtures").join(name)
}

fn write(name: &str, text: &str) -> String {
    let path = dir().join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

/// Runs `cdpr args` under the limits; asserts the exit code and that the output (stdout
/// for 0, stderr otherwise) holds every one of `needles`; returns that output.
fn expect(args: &[&str], code: i32, needles: &[&str]) -> String {
    let out = run_limited(args, MEMORY, TIMEOUT);
    let (stdout, stderr) =
        (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(code), "cdpr {args:?}: {}\n{stdout}\n{stderr}", out.status);
    let text = if code == 0 { stdout } else { stderr };
    for needle in needles {
        assert!(text.contains(needle), "cdpr {args:?}: no {needle:?} in\n{text}");
    }
    text.into_owned()
}

/// The text of `fixture` with a DTD declaring one entity of `entity_bytes` bytes, and
/// `references` references to it in an element before the root's end tag `close`.
fn entity_bomb(fixture_name: &str, close: &str, entity_bytes: usize, references: usize) -> String {
    let text = std::fs::read_to_string(fixture(fixture_name)).unwrap();
    let body = text.trim_start_matches("<?xml version=\"1.0\"?>");
    let end = body.rfind(close).unwrap();
    format!(
        "<?xml version=\"1.0\"?>\n<!DOCTYPE r [<!ENTITY e \"{}\">]>{}<pad>{}</pad>{}",
        "x".repeat(entity_bytes),
        &body[..end],
        "&e;".repeat(references),
        &body[end..]
    )
}

/// A 160 KB file expanding a 100 KB entity 20,000 times (2 GB): refused, naming the
/// file, the size and the limit.
fn refuses_entity_bomb(name: &str, fixture_name: &str, close: &str) {
    let bomb = entity_bomb(fixture_name, close, 100_000, 20_000);
    assert!(bomb.len() < 170_000, "{}", bomb.len());
    let path = write(name, &bomb);
    expect(
        &["model", "validate", &path],
        2,
        &[&path, "input too large", "2000000000 bytes", "`&e;`", "limit of 1048576 bytes"],
    );
}

#[test]
fn wirex_entity_expansion_is_capped() {
    refuses_entity_bomb("bomb.wcrfx", "box.wcrfx", "</models>");
}

#[test]
fn urdf_entity_expansion_is_capped() {
    refuses_entity_bomb("bomb.urdf", "box.urdf", "</robot>");
}

#[test]
fn caspr_entity_expansion_is_capped() {
    let caspr = dir().join("bomb_caspr");
    std::fs::create_dir_all(&caspr).unwrap();
    let cables = std::fs::read_to_string(fixture("caspr_box/box_cables.xml")).unwrap();
    std::fs::write(caspr.join("box_cables.xml"), cables).unwrap();
    let bodies = std::fs::read_to_string(fixture("caspr_box/box_bodies.xml")).unwrap();
    let bodies = bodies.replace(
        "<!DOCTYPE bodies_system SYSTEM \"../../templates/bodies.dtd\">",
        &format!("<!DOCTYPE bodies_system [<!ENTITY e \"{}\">]>", "x".repeat(100_000)),
    );
    let end = bodies.rfind("</bodies_system>").unwrap();
    let bodies = format!("{}<pad>{}</pad>{}", &bodies[..end], "&e;".repeat(20_000), &bodies[end..]);
    std::fs::write(caspr.join("box_bodies.xml"), bodies).unwrap();
    let spec = caspr.display().to_string();
    expect(&["model", "validate", &spec], 2, &["box_bodies.xml", "input too large", "limit of"]);
}

#[test]
fn billion_laughs_is_refused() {
    let mut dtd = String::from("<!ENTITY l0 \"lol\">");
    for k in 1..=9 {
        dtd.push_str(&format!("<!ENTITY l{k} \"{}\">", format!("&l{};", k - 1).repeat(10)));
    }
    let text = std::fs::read_to_string(fixture("box.wcrfx")).unwrap();
    let body = text.trim_start_matches("<?xml version=\"1.0\"?>");
    let path = write(
        "laughs.wcrfx",
        &format!("<!DOCTYPE r [{dtd}]>{}", body.replace("<models", "<models a=\"&l9;\"")),
    );
    expect(&["model", "validate", &path], 2, &["input too large", "(`&l9;` alone to"]);
}

#[test]
fn a_few_small_entities_still_load() {
    let text = std::fs::read_to_string(fixture("box.wcrfx")).unwrap();
    let body = text.trim_start_matches("<?xml version=\"1.0\"?>");
    let path = write(
        "small_entity.wcrfx",
        &format!(
            "<!DOCTYPE r [<!ENTITY note \"written for the tests\">]>{}",
            body.replace("</models>", "<pad>&note; &note;</pad></models>",)
        ),
    );
    expect(&["model", "validate", &path], 0, &["ok: "]);
}

/// A sparse file of `MAX_INPUT_BYTES + 1` bytes named `name`.
fn oversized(name: &str) -> String {
    let path = dir().join(name);
    let file = std::fs::File::create(&path).unwrap();
    file.set_len(cdpr::model::limits::MAX_INPUT_BYTES + 1).unwrap();
    path.display().to_string()
}

const TOO_LARGE: [&str; 2] = ["16777217 bytes", "limit of 16777216 bytes"];

#[test]
fn oversized_model_files_are_refused_before_reading() {
    for name in ["big.toml", "big.json", "big.wcrfx", "big.urdf"] {
        let path = oversized(name);
        let out = expect(&["model", "validate", &path], 2, &TOO_LARGE);
        assert!(out.contains(&path) && out.contains("input too large"), "{out}");
    }
}

#[test]
fn oversized_scenario_and_qp_files_are_refused_before_reading() {
    let path = oversized("big_scenario.toml");
    expect(
        &["simulate", "--scenario", &path, "--out", &dir().display().to_string()],
        2,
        &TOO_LARGE,
    );
    let path = oversized("big_qp.json");
    expect(&["qp", "--input", &path], 2, &[&path, TOO_LARGE[0], TOO_LARGE[1]]);
}

fn fifo(name: &str) -> String {
    let path = dir().join(name);
    let _ = std::fs::remove_file(&path);
    let status = Command::new("mkfifo").arg(&path).status().expect("mkfifo");
    assert!(status.success());
    path.display().to_string()
}

#[test]
fn fifos_are_refused_without_blocking() {
    let model = fifo("pipe.toml");
    expect(&["model", "validate", &model], 2, &[&model, "FIFO", "not a regular file"]);
    expect(&["ik", "--robot", &model, "--pose", "0,0,0,0,0,0"], 2, &["FIFO"]);
    let scenario = fifo("pipe_scenario.toml");
    let out = dir().display().to_string();
    expect(&["simulate", "--scenario", &scenario, "--out", &out], 2, &["FIFO"]);
    let qp = fifo("pipe_qp.json");
    expect(&["qp", "--input", &qp], 2, &[&qp, "FIFO"]);
}

#[test]
fn directories_are_not_problem_files() {
    let d = dir().display().to_string();
    expect(&["qp", "--input", &d], 2, &["a directory, not a regular file"]);
    expect(&["simulate", "--scenario", &d, "--out", &d], 2, &["a directory"]);
}

fn save(name: &str, model: &cdpr::model::RobotModel) -> String {
    let path = dir().join(name);
    io::save(model, &path).unwrap();
    path.display().to_string()
}

#[test]
fn coincident_anchors_are_a_rank_error() {
    let mut model = presets::hrpcable();
    for c in &mut model.cables {
        c.anchor = Vector3::new(1.0, 2.0, 3.0);
    }
    let path = save("one_anchor.toml", &model);
    expect(&["model", "validate", &path], 2, &["degenerate geometry", "has rank 3, below n = 6"]);
}

#[test]
fn a_zero_length_cable_is_an_error_naming_it() {
    let mut model = presets::planar4();
    model.cables[2].anchor = model.cables[2].attachment;
    let path = save("zero_length.toml", &model);
    expect(&["model", "validate", &path], 2, &["degenerate geometry", "cable 3 has zero length"]);
}

#[test]
fn a_shared_anchor_is_a_warning() {
    let mut model = presets::hrpcable();
    model.cables[1].anchor = model.cables[0].anchor;
    let path = save("shared_anchor.toml", &model);
    expect(
        &["model", "validate", &path],
        0,
        &["ok: ", "warning: ", "cables 1, 2 share one anchor point"],
    );
}

#[test]
fn an_overflowing_weight_names_the_mass() {
    let text = std::fs::read_to_string(fixture("box.toml")).unwrap();
    let path = write("heavy.toml", &text.replace("mass = 12.5", "mass = 1e308"));
    for args in [
        vec!["model", "validate", &path],
        vec![
            "td",
            "--robot",
            &path,
            "--pose",
            "0,0,1,0,0,0",
            "--method",
            "qp",
            "--tension-min",
            "0",
            "--tension-max",
            "100",
        ],
    ] {
        let err =
            expect(&args, 2, &["field `platform.mass`", "value 1e308", "weight m g", "overflows"]);
        assert!(!err.contains("inf"), "{err}");
    }
}

#[test]
fn a_file_name_with_a_comma_loads() {
    let text = std::fs::read_to_string(fixture("box.toml")).unwrap();
    let path = write("box,copy.toml", &text);
    expect(&["model", "validate", &path], 0, &["ok: box"]);
}

#[test]
fn the_wrench_count_is_named_once() {
    let err = expect(
        &[
            "td",
            "--robot",
            "hrpcable",
            "--pose",
            "0,0,1,0,0,0",
            "--method",
            "qp",
            "--tension-min",
            "0",
            "--tension-max",
            "1000",
            "--wrench",
            "1,2,3",
        ],
        2,
        &["--wrench", "expected 6 values (fx,fy,fz,mx,my,mz), got 3"],
    );
    assert!(!err.contains("or 6"), "{err}");
    expect(
        &[
            "td",
            "--robot",
            "planar4",
            "--pose",
            "0,0,0",
            "--method",
            "qp",
            "--tension-min",
            "0",
            "--tension-max",
            "1000",
            "--wrench",
            "1,2",
        ],
        2,
        &["expected 6 values (fx,fy,fz,mx,my,mz) or 3 (the robot's own wrench), got 2"],
    );
}

#[test]
fn deeply_nested_xml_is_refused() {
    let text = std::fs::read_to_string(fixture("box.urdf")).unwrap();
    let depth = 100_000;
    let nested = format!("{}{}</robot>", "<a>".repeat(depth), "</a>".repeat(depth));
    let path = write("deep.urdf", &text.replace("</robot>", &nested));
    expect(
        &["model", "validate", &path],
        2,
        &[&path, "input too large", "nest more than 64 levels"],
    );
}
