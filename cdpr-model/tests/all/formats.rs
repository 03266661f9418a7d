//! Model files: the native format, WireX, CASPR and URDF, on the fixtures shipped with
//! the crate (written for these tests).

use std::path::PathBuf;

use crate::common::{assert_same_robot, close, fixture};
use cdpr_model::io::{self, caspr, urdf, wirex};
use cdpr_model::{DefaultedField, ErrorKind, MotionPattern, Robot, RobotModel, Shape, presets};
use nalgebra::{Matrix3, SVector, Vector3};

fn example_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/robot.toml")
}

fn assert_lossless(model: &RobotModel) {
    let toml = io::to_toml_string(model).unwrap();
    assert_eq!(&io::from_toml_str(&toml).unwrap(), model, "TOML round trip of {}", model.name);
    let json = io::to_json_string(model).unwrap();
    assert_eq!(&io::from_json_str(&json).unwrap(), model, "JSON round trip of {}", model.name);
    // And a second write gives the same text.
    assert_eq!(io::to_toml_string(&io::from_toml_str(&toml).unwrap()).unwrap(), toml);
}

#[test]
fn commented_example_loads_and_round_trips() {
    let model = io::load(&example_path()).unwrap();
    assert_eq!(model.name, "example");
    assert_eq!((model.dof(), model.cable_count()), (6, 8));
    assert_eq!(model.cables[0].pulley.unwrap().radius, 0.03);
    assert_eq!(model.cables[1].pulley.unwrap().frame[(0, 1)], -1.0);
    assert!(model.cables[2].pulley.is_none());
    assert_eq!(model.winch.gear_ratio, 10.0);
    assert_eq!(model.platform.com, Vector3::new(0.0, 0.0, 0.02));
    // Cables 7 and 8 share an attachment point: legal.
    assert_eq!(model.cables[6].attachment, model.cables[7].attachment);
    Robot::<6, 8>::new(model.clone()).unwrap();
    assert_lossless(&model);
}

#[test]
fn presets_round_trip_losslessly() {
    for name in presets::NAMES {
        assert_lossless(&presets::by_name(name).unwrap());
    }
}

/// `tests/fixtures/written/` holds files written by `cdpr model convert` before the
/// platform shape and the obstacles became one `Shape` type (a box and a convex hull, a
/// planar robot, a URDF import): they must still load and write back byte for byte.
#[test]
fn files_written_by_earlier_versions_write_back_byte_for_byte() {
    let dir = fixture("written");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let model = io::load(&path).unwrap();
        // Those files predate the motor's acceleration limit and inertia: they read with
        // the defaults, and the writer adds them after the speed limit.
        let speed = "628.3185307179587";
        let (written, expected) = match path.extension().and_then(|e| e.to_str()) {
            Some("toml") => (
                io::to_toml_string(&model).unwrap(),
                text.replace(
                    &format!("motor_speed_limit = {speed}\n"),
                    &format!(
                        "motor_speed_limit = {speed}\nmotor_acceleration_limit = 20000.0\n\
                         motor_inertia = 0.001527\n"
                    ),
                ),
            ),
            Some("json") => (
                io::to_json_string(&model).unwrap(),
                text.replace(
                    &format!("\"motor_speed_limit\": {speed}\n"),
                    &format!(
                        "\"motor_speed_limit\": {speed},\n    \"motor_acceleration_limit\": \
                         20000.0,\n    \"motor_inertia\": 0.001527\n"
                    ),
                ),
            ),
            _ => continue,
        };
        assert_ne!(expected, text, "{}: the winch lines", path.display());
        assert_eq!(
            model.defaulted,
            [DefaultedField::MotorAccelerationLimit, DefaultedField::MotorInertia],
            "{}",
            path.display()
        );
        assert_eq!(written, expected, "{}", path.display());
        seen += 1;
    }
    assert_eq!(seen, 5, "the fixtures of {}", dir.display());
    let hull = io::load(&dir.join("hull.json")).unwrap();
    assert!(
        matches!(&hull.platform.shape, Some(Shape::ConvexHull { points }) if points.len() == 4)
    );
    let boxed = io::load(&dir.join("hrpcable.toml")).unwrap();
    let half_extents = Vector3::new(0.2503, 0.2749, 0.26085);
    assert_eq!(
        boxed.platform.shape,
        Some(Shape::Box { center: Vector3::new(0.0, 0.0, -0.03785), half_extents })
    );
}

#[test]
fn a_ball_platform_round_trips_and_bad_shapes_name_the_field() {
    let mut model = presets::hrpcable();
    model.platform.shape = Some(Shape::Ball { center: Vector3::new(0.0, 0.0, 0.1), radius: 0.3 });
    assert_lossless(&model);
    let toml = io::to_toml_string(&model).unwrap();
    assert!(
        toml.contains(
            "[platform.shape]\ntype = \"ball\"\ncenter = [0.0, 0.0, 0.1]\nradius = 0.3\n"
        )
    );
    for (shape, kind, field) in [
        (
            Shape::Ball { center: Vector3::zeros(), radius: 0.0 },
            ErrorKind::InvalidShape,
            "platform.shape.radius",
        ),
        (
            Shape::Ball { center: Vector3::new(0.0, f64::NAN, 0.0), radius: 1.0 },
            ErrorKind::NonFinite,
            "platform.shape.center.y",
        ),
        (
            Shape::cuboid(Vector3::new(0.1, -0.1, 0.1)),
            ErrorKind::InvalidShape,
            "platform.shape.half_extents",
        ),
        (
            Shape::ConvexHull { points: vec![Vector3::zeros(); 3] },
            ErrorKind::InvalidShape,
            "platform.shape.points",
        ),
        (
            Shape::ConvexHull {
                points: vec![
                    Vector3::zeros(),
                    Vector3::x(),
                    Vector3::new(0.0, f64::INFINITY, 0.0),
                    Vector3::z(),
                ],
            },
            ErrorKind::NonFinite,
            "platform.shape.points[2]",
        ),
    ] {
        model.platform.shape = Some(shape);
        let err = model.validate().unwrap_err();
        assert_eq!((err.kind(), err.field()), (kind, Some(field)), "{err}");
    }
    // An unknown shape type is a parse error, as before.
    let text = io::to_toml_string(&presets::hrpcable())
        .unwrap()
        .replace("type = \"box\"", "type = \"cone\"");
    assert_eq!(io::from_toml_str(&text).unwrap_err().kind(), ErrorKind::Parse);
}

#[test]
fn save_and_load_through_files() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cdpr-model-formats");
    std::fs::create_dir_all(&dir).unwrap();
    let model = presets::ipanema1();
    for ext in ["toml", "json"] {
        let path = dir.join(format!("ipanema1.{ext}"));
        io::save(&model, &path).unwrap();
        assert_eq!(io::load(&path).unwrap(), model);
    }
    let err = io::save(&model, &dir.join("ipanema1.yaml")).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Unsupported);
}

#[test]
fn native_errors_name_the_line_and_field() {
    let text = std::fs::read_to_string(fixture("box.toml")).unwrap();
    // Line of the first cable's tension_max, made a string.
    let line = text.lines().position(|l| l.starts_with("tension_max")).unwrap() + 1;
    let broken = text.replacen("tension_max = 800.0", "tension_max = \"lots\"", 1);
    let err = io::from_toml_str(&broken).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Parse);
    assert_eq!(err.line(), Some(line), "{err}");
    // A validation error names the cable and field.
    let broken = text.replacen("tension_min = 5.0", "tension_min = -1.0", 1);
    let err = io::from_toml_str(&broken).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::InvalidTensionLimits);
    assert_eq!((err.cable(), err.field()), (Some(0), Some("tension_min")));
    assert!(err.to_string().contains("cable 1"), "{err}");
    // Unknown fields are refused in the native format (it is ours: typos are errors).
    let broken = text.replacen("name = \"box\"", "name = \"box\"\ncolour = \"red\"", 1);
    assert_eq!(io::from_toml_str(&broken).unwrap_err().kind(), ErrorKind::Parse);
    // A wrong version.
    let broken = text.replacen("format = 1", "format = 2", 1);
    assert_eq!(io::from_toml_str(&broken).unwrap_err().kind(), ErrorKind::Unsupported);
    // Planar robots take 2-vectors.
    let planar = io::to_toml_string(&presets::planar4()).unwrap();
    let broken = planar.replacen("anchor = [-1.12, -1.05]", "anchor = [-1.12, -1.05, 0.0]", 1);
    assert_ne!(broken, planar);
    let err = io::from_toml_str(&broken).unwrap_err();
    assert_eq!((err.kind(), err.cable()), (ErrorKind::DimensionMismatch, Some(0)));
}

/// The box robot is written four times, by hand, in four formats.
#[test]
fn the_box_robot_is_the_same_in_every_format() {
    let native = io::load(&fixture("box.toml")).unwrap();
    let wcrfx = io::load(&fixture("box.wcrfx")).unwrap();
    let caspr = io::load(&fixture("caspr_box")).unwrap();
    let options = urdf::UrdfSettings::default().tension_min(5.0);
    let urdf = urdf::load_with(&fixture("box.urdf"), &options).unwrap();
    for other in [&wcrfx, &caspr, &urdf] {
        assert_same_robot(&native, other, 1e-12);
        assert!(other.cables.iter().all(|c| c.pulley.is_none()));
    }
    // WireX also carries the winch and the rope.
    assert_eq!(wcrfx.winch.drum_radius, native.winch.drum_radius); // the named winch, not the first
    assert_eq!(wcrfx.winch.gear_ratio, native.winch.gear_ratio);
    assert!(close(wcrfx.winch.motor_speed_limit, native.winch.motor_speed_limit, 1e-12));
    // <motor inertia="0.0004" angular_acceleration="1500">, as box.toml writes them.
    assert_eq!(wcrfx.winch.motor_inertia, 0.0004);
    assert_eq!(wcrfx.winch.motor_acceleration_limit, 1500.0);
    assert_eq!(wcrfx.winch, native.winch);
    let (a, b) = (&wcrfx.cable_properties, &native.cable_properties);
    assert!(close(a.axial_stiffness, b.axial_stiffness, 1e-12));
    assert!(close(a.damping, b.damping, 1e-9));
    assert_eq!((a.mass_per_metre, a.diameter), (b.mass_per_metre, b.diameter));
    // URDF's collision box is the platform shape.
    assert_eq!(urdf.platform.shape, native.platform.shape);
    assert_eq!(caspr.name, "box");
}

#[test]
fn caspr_pair_in_either_order_and_single_files() {
    let dir = fixture("caspr_box");
    let (b, c) = (dir.join("box_bodies.xml"), dir.join("box_cables.xml"));
    let forward = caspr::load_pair(&b, &c).unwrap();
    let backward = caspr::load_pair(&c, &b).unwrap();
    assert_eq!(forward, backward);
    let spec = format!("{},{}", c.display(), b.display());
    assert_eq!(io::load_spec(&spec).unwrap(), forward);
    let err = io::load(&b).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Unsupported);
    assert!(err.to_string().contains("two files"), "{err}");
}

fn caspr_texts() -> (String, String) {
    let dir = fixture("caspr_box");
    (
        std::fs::read_to_string(dir.join("box_bodies.xml")).unwrap(),
        std::fs::read_to_string(dir.join("box_cables.xml")).unwrap(),
    )
}

#[test]
fn caspr_attachment_reference_and_inertia_reference() {
    let (bodies, cables) = caspr_texts();
    let com_ref = caspr::parse(&bodies, "b", &cables, "c").unwrap();
    // The same locations read as joint-relative are not shifted by the centre of mass.
    let joint_cables =
        cables.replace("attachment_reference=\"com\"", "attachment_reference=\"joint\"");
    let joint_ref = caspr::parse(&bodies, "b", &joint_cables, "c").unwrap();
    let com = com_ref.platform.com;
    for (a, b) in com_ref.cables.iter().zip(&joint_ref.cables) {
        assert!((a.attachment - (b.attachment + com)).norm() < 1e-12);
        assert_eq!(a.anchor, b.anchor, "base locations are absolute");
    }
    // Inertia about the joint: I_O = I_G + m (|c|^2 I - c c^T), so reading I_O with
    // ref="joint" must give back I_G.
    let m = com_ref.platform.mass;
    let i_g = com_ref.platform.inertia;
    let i_o = i_g + m * (Matrix3::identity() * com.norm_squared() - com * com.transpose());
    let mut joint_bodies = bodies.replace("<inertia ref=\"com\">", "<inertia ref=\"joint\">");
    for (tag, v) in [
        ("Ixx", i_o[(0, 0)]),
        ("Iyy", i_o[(1, 1)]),
        ("Izz", i_o[(2, 2)]),
        ("Ixy", i_o[(0, 1)]),
        ("Iyz", i_o[(1, 2)]),
    ] {
        let start = joint_bodies.find(&format!("<{tag}>")).unwrap();
        let end = joint_bodies.find(&format!("</{tag}>")).unwrap();
        joint_bodies.replace_range(start..end, &format!("<{tag}>{v:?}"));
    }
    let joint_bodies =
        joint_bodies.replace("</Iyz>", &format!("</Iyz><Ixz>{:?}</Ixz>", i_o[(0, 2)]));
    let from_joint = caspr::parse(&joint_bodies, "b", &cables, "c").unwrap();
    assert!((from_joint.platform.inertia - i_g).amax() < 1e-12, "{}", from_joint.platform.inertia);
}

#[test]
fn caspr_cable_sets() {
    let (bodies, cables) = caspr_texts();
    let err = caspr::parse_with_cable_set(&bodies, "b", &cables, "c", Some("other")).unwrap_err();
    // The decoy set has one cable: too few for a spatial robot.
    assert_eq!(err.kind(), ErrorKind::TooFewCables);
    let err = caspr::parse_with_cable_set(&bodies, "b", &cables, "c", Some("missing")).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Parse);
    assert!(err.to_string().contains("missing"), "{err}");
}

/// The 1-based line of the first line of `text` that contains `needle`.
fn line_containing(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn caspr_is_strict_about_what_it_needs() {
    let (bodies, cables) = caspr_texts();
    // A location with two coordinates.
    let broken =
        cables.replacen("<location>1.5 -1.2 2.5</location>", "<location>1.5 -1.2</location>", 1);
    assert_ne!(broken, cables);
    let err = caspr::parse(&bodies, "b.xml", &broken, "c.xml").unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Parse);
    assert_eq!(err.file(), Some("c.xml"));
    assert_eq!(err.line(), Some(line_containing(&broken, "<location>1.5 -1.2</location>")));
    assert_eq!(err.cable(), Some(1));
    assert_eq!(err.field(), Some("location"));
    // A missing mass.
    let broken = bodies.replace("<mass> 12.5 </mass>", "");
    let err = caspr::parse(&broken, "b.xml", &cables, "c.xml").unwrap_err();
    assert_eq!(
        (err.kind(), err.file(), err.field()),
        (ErrorKind::Parse, Some("b.xml"), Some("mass"))
    );
    assert_eq!(err.line(), Some(line_containing(&broken, "<physical>")));
    // A number that is not one.
    let broken = cables.replacen("<force_max>800</force_max>", "<force_max>8OO</force_max>", 1);
    let err = caspr::parse(&bodies, "b.xml", &broken, "c.xml").unwrap_err();
    assert_eq!((err.kind(), err.cable()), (ErrorKind::Parse, Some(0)));
    assert_eq!(err.line(), Some(line_containing(&broken, "8OO")));
    // Unsupported joints are named.
    let broken = bodies.replace("SPATIAL_EULER_XYZ", "R_X");
    let err = caspr::parse(&broken, "b.xml", &cables, "c.xml").unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Unsupported);
    assert!(err.to_string().contains("R_X"), "{err}");
    // Not XML at all.
    let err = caspr::parse("<bodies_system>", "b.xml", &cables, "c.xml").unwrap_err();
    assert_eq!((err.kind(), err.file()), (ErrorKind::Parse, Some("b.xml")));
}

#[test]
fn caspr_planar_joint() {
    let (bodies, _) = caspr_texts();
    let bodies = bodies.replace("SPATIAL_EULER_XYZ", "PLANAR_XY").replace(
        "<com_location>0.01 -0.02\n          0.03</com_location>",
        "<com_location>0.01 -0.02 0.0</com_location>",
    );
    let cables = r#"<cables default_cable_set="s"><cable_set id="s">
      <cable_ideal name="1" attachment_reference="joint"><properties><force_min>1</force_min><force_max>50</force_max></properties>
        <attachments><attachment><link>0</link><location>-1 -1 0.2</location></attachment>
        <attachment><link>1</link><location>-0.1 0 0.2</location></attachment></attachments></cable_ideal>
      <cable_ideal name="2" attachment_reference="joint"><properties><force_min>1</force_min><force_max>50</force_max></properties>
        <attachments><attachment><link>0</link><location>1 -1 0.2</location></attachment>
        <attachment><link>1</link><location>0.1 0 0.2</location></attachment></attachments></cable_ideal>
      <cable_ideal name="3" attachment_reference="joint"><properties><force_min>1</force_min><force_max>50</force_max></properties>
        <attachments><attachment><link>0</link><location>0 1 0.2</location></attachment>
        <attachment><link>1</link><location>0 0.1 0.2</location></attachment></attachments></cable_ideal>
    </cable_set></cables>"#;
    let model = caspr::parse(&bodies, "b", cables, "c").unwrap();
    assert_eq!(model.motion_pattern, MotionPattern::Planar);
    assert!(model.cables.iter().all(|c| c.anchor.z == 0.0 && c.attachment.z == 0.0));
    assert_eq!(model.cables[1].anchor, Vector3::new(1.0, -1.0, 0.0));
    Robot::<3, 3>::new(model).unwrap();
    let tilted = cables.replacen("<location>0 1 0.2</location>", "<location>0 1 0.3</location>", 1);
    assert_eq!(caspr::parse(&bodies, "b", &tilted, "c").unwrap_err().kind(), ErrorKind::Parse);
}

#[test]
fn wirex_tolerance_and_defaults() {
    // planar.wcrfx: says 3R3T, every point at z = 0.5, no <winch>, <cable> or limits.
    let model = io::load(&fixture("planar.wcrfx")).unwrap();
    assert_eq!(model.motion_pattern, MotionPattern::Planar);
    assert_eq!(model.cable_count(), 4);
    assert_eq!(model.cables[0].anchor, Vector3::new(-2.0, -1.0, 0.0));
    assert_eq!(model.cables[0].attachment, Vector3::new(-0.2, -0.1, 0.0));
    assert_eq!(model.platform.com, Vector3::new(0.01, 0.02, 0.0), "z of the cog dropped");
    assert_eq!(model.winch, cdpr_model::Winch::default());
    assert_eq!(model.cable_properties, cdpr_model::CableProperties::default());
    assert!(
        model
            .cables
            .iter()
            .all(|c| c.tension_min == 0.0 && c.tension_max == wirex::DEFAULT_TENSION_MAX)
    );
    // a_ij is row i, column j: chain 1 turns +90 degrees about z (x_pulley -> y_base).
    let frame = model.cables[0].pulley.unwrap().frame;
    assert!((frame * Vector3::x() - Vector3::y()).norm() < 1e-15);
    assert_eq!(model.cables[0].pulley.unwrap().radius, 0.03);
    assert!(model.cables[2].pulley.is_none());
    Robot::<3, 4>::new(model.clone()).unwrap();
    assert_lossless(&model);
}

#[test]
fn wirex_limits_zero_means_not_set() {
    let text = std::fs::read_to_string(fixture("box.wcrfx")).unwrap();
    // box.wcrfx: f_max="0" (not set), so <application max_cable_load="800"> applies.
    let model = wirex::parse(&text, "box.wcrfx", "box").unwrap();
    assert!(model.cables.iter().all(|c| c.tension_max == 800.0 && c.tension_min == 5.0));
    // A set f_max below the application's maximum is the tighter limit.
    let tighter = text.replace("f_max=\"0\"", "f_max=\"600\"");
    let model = wirex::parse(&tighter, "box.wcrfx", "box").unwrap();
    assert!(model.cables.iter().all(|c| c.tension_max == 600.0));
    // Without the application element, the default maximum.
    let start = text.find("<application").unwrap();
    let end = start + text[start..].find("/>").unwrap() + 2;
    let mut bare = text.clone();
    bare.replace_range(start..end, "");
    let model = wirex::parse(&bare, "box.wcrfx", "box").unwrap();
    assert!(
        model
            .cables
            .iter()
            .all(|c| c.tension_max == wirex::DEFAULT_TENSION_MAX && c.tension_min == 0.0)
    );
    // r_drum="0" keeps the default drum.
    let model = wirex::parse(&text.replace("r_drum=\"0.05\"", "r_drum=\"0\""), "f", "b").unwrap();
    assert_eq!(model.winch.drum_radius, cdpr_model::Winch::default().drum_radius);
}

#[test]
fn wirex_is_strict_about_what_it_needs() {
    let err = io::load(&fixture("missing_z.wcrfx")).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Parse);
    assert_eq!(err.line(), Some(9));
    assert_eq!(err.cable(), Some(1));
    assert_eq!(err.field(), Some("base.z"));
    assert!(err.file().unwrap().ends_with("missing_z.wcrfx"));
    let message = err.to_string();
    assert!(message.contains("missing_z.wcrfx:9") && message.contains("<base>"), "{message}");

    let text = std::fs::read_to_string(fixture("box.wcrfx")).unwrap();
    let cases = [
        ("mass=\"12.5\"", "", "platform.mass"),
        ("y=\"-1.2\" z=\"2.5\"/>", "y=\"-1.2\"/>", "base.z"),
        ("Iyy=\"0.6\" Izz=\"0.7\"", "Iyy=\"0.6\"", "inertiatensor"),
        ("Iyx=\"0.01\"", "Iyx=\"0.02\"", "inertiatensor.Ixy"),
        ("<platform x=\"0.1\" y=\"-0.08\"", "<platform x=\"0.1\" y=\"-0.O8\"", "platform.y"),
    ];
    for (from, to, field) in cases {
        let broken = text.replacen(from, to, 1);
        assert_ne!(broken, text, "{from}");
        let err = wirex::parse(&broken, "box.wcrfx", "box").unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Parse, "{from}: {err}");
        assert_eq!(err.field(), Some(field), "{from}: {err}");
        assert!(err.line().is_some(), "{from}: {err}");
        assert_eq!(err.file(), Some("box.wcrfx"));
    }
    // The line is the element's line.
    let broken = text.replacen("y=\"-1.2\" z=\"2.5\"/>", "y=\"-1.2\"/>", 1);
    let err = wirex::parse(&broken, "box.wcrfx", "box").unwrap_err();
    assert_eq!(err.line(), Some(line_containing(&broken, "y=\"-1.2\"/>")));
    // Non-finite numbers are caught where the line is known.
    let broken = text.replacen("mass=\"12.5\"", "mass=\"NaN\"", 1);
    let err = wirex::parse(&broken, "box.wcrfx", "box").unwrap_err();
    assert_eq!(
        (err.kind(), err.line()),
        (ErrorKind::NonFinite, Some(line_containing(&broken, "NaN")))
    );
    // Unsupported motion patterns are named.
    let broken = text.replacen("3R3T", "2R3T", 1);
    assert_eq!(wirex::parse(&broken, "f", "b").unwrap_err().kind(), ErrorKind::Unsupported);
    // A declared planar robot must be flat.
    let broken = text.replacen("3R3T", "1R2T", 1);
    assert_eq!(wirex::parse(&broken, "f", "b").unwrap_err().kind(), ErrorKind::Parse);
}

#[test]
fn wirex_isotropic_inertia_from_ixx_alone() {
    let text = std::fs::read_to_string(fixture("box.wcrfx")).unwrap();
    let start = text.find("<inertiatensor").unwrap();
    let end = start + text[start..].find("/>").unwrap() + 2;
    let mut iso = text.clone();
    iso.replace_range(start..end, "<inertiatensor Ixx=\"14\" />");
    let model = wirex::parse(&iso, "f", "b").unwrap();
    assert_eq!(model.platform.inertia, Matrix3::from_diagonal_element(14.0));
}

#[test]
fn urdf_naming_convention() {
    let err = urdf::load(&fixture("planar.urdf"), None).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Parse);
    assert!(err.to_string().contains("\"platform\""), "{err}");
    let model = urdf::load(&fixture("planar.urdf"), Some("plate")).unwrap();
    assert_eq!(model.motion_pattern, MotionPattern::Planar);
    assert_eq!(model.name, "planar3");
    assert_eq!(model.cable_count(), 3);
    assert_eq!(model.cables[2].anchor, Vector3::new(0.0, 1.5, 0.0));
    assert_eq!(model.cables[1].attachment, model.cables[2].attachment, "shared point");
    assert_eq!(
        model.cables.iter().map(|c| c.tension_max).collect::<Vec<_>>(),
        [100.0, 100.0, 150.0]
    );
    // The inertia is given in a frame turned 90 degrees about z: Ixx and Iyy swap.
    let expected = Matrix3::from_diagonal(&Vector3::new(0.3, 0.1, 0.5));
    assert!((model.platform.inertia - expected).amax() < 1e-12, "{}", model.platform.inertia);
    assert_eq!(model.platform.com, Vector3::new(0.01, -0.02, 0.0));
    let robot = Robot::<3, 3>::new(model).unwrap();
    assert!(robot.wrench_matrix(&SVector::zeros()).iter().all(|v| v.is_finite()));
    // A planar joint about another axis is not a 2T1R robot in the xy plane.
    let text = std::fs::read_to_string(fixture("planar.urdf")).unwrap();
    let opts = urdf::UrdfSettings::default().platform_link("plate");
    for axis in ["1 0 0", "0 0 0"] {
        let tilted = text.replace("<axis xyz=\"0 0 1\"/>", &format!("<axis xyz=\"{axis}\"/>"));
        assert_ne!(tilted, text);
        let err = urdf::parse(&tilted, "planar.urdf", &opts).unwrap_err();
        assert_eq!(
            (err.kind(), err.field()),
            (ErrorKind::Unsupported, Some("platform_joint.axis"))
        );
        assert_eq!(err.line(), Some(line_containing(&tilted, "type=\"planar\"")));
    }
}

fn box_urdf() -> String {
    std::fs::read_to_string(fixture("box.urdf")).unwrap()
}

#[test]
fn urdf_missing_inertial_is_an_error_not_a_zero_mass() {
    let text = box_urdf();
    let start = text.find("<inertial>").unwrap();
    let end = text.find("</inertial>").unwrap() + "</inertial>".len();
    let mut broken = text.clone();
    broken.replace_range(start..end, "");
    let err = urdf::parse(&broken, "box.urdf", &Default::default()).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Parse);
    assert_eq!(err.field(), Some("platform.inertial"));
    assert_eq!(err.line(), Some(line_containing(&broken, "<link name=\"platform\">")));
    // An explicit zero mass is a validation error.
    let zero = text.replace("<mass value=\"12.5\"/>", "<mass value=\"0\"/>");
    let err = urdf::parse(&zero, "box.urdf", &Default::default()).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::NonPositiveMass);
    assert_eq!(err.file(), Some("box.urdf"));
}

#[test]
fn urdf_convention_errors() {
    let text = box_urdf();
    let opts = urdf::UrdfSettings::default();
    // An attachment without its anchor.
    let broken = text.replace("<child link=\"anchor_8\"/>", "<child link=\"anchor_9\"/>");
    let err = urdf::parse(&broken, "u", &opts).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Parse);
    assert!(err.to_string().contains("same indices"), "{err}");
    // No tension maximum on an anchor and no default.
    let broken = text.replacen("<limit effort=\"800\" velocity=\"0\"/>", "", 1);
    let err = urdf::parse(&broken, "u", &opts).unwrap_err();
    assert_eq!(
        (err.kind(), err.cable(), err.field()),
        (ErrorKind::Parse, Some(0), Some("tension_max"))
    );
    let with_default = urdf::UrdfSettings::default().tension_max(300.0);
    let model = urdf::parse(&broken, "u", &with_default).unwrap();
    assert_eq!((model.cables[0].tension_max, model.cables[1].tension_max), (300.0, 800.0));
    // An attachment hanging from the world.
    let broken = text.replacen(
        "<parent link=\"platform\"/>\n    <child link=\"attachment_1\"/>",
        "<parent link=\"world\"/>\n    <child link=\"attachment_1\"/>",
        1,
    );
    assert_ne!(broken, text);
    let err = urdf::parse(&broken, "u", &opts).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Parse);
    assert_eq!(err.line(), Some(line_containing(&broken, "name=\"attachment_1_joint\"")));
    // A revolute platform joint is not a cable robot.
    let broken = text.replace("type=\"floating\"", "type=\"revolute\"");
    assert!(urdf::parse(&broken, "u", &opts).is_err());
}

/// Every importer lists the numbers it filled in with defaults, and only those: the
/// fixtures say which parts they leave out.
#[test]
fn imported_models_say_what_was_defaulted() {
    use cdpr_model::{CableProperties, DefaultedField as D, Winch};
    let winch_and_cable: Vec<D> = D::WINCH.into_iter().chain(D::CABLE_PROPERTIES).collect();
    // CASPR and URDF have no winch and no cable material at all.
    let caspr = io::load(&fixture("caspr_box")).unwrap();
    assert_eq!(caspr.defaulted, winch_and_cable);
    let urdf = io::load(&fixture("box.urdf")).unwrap();
    assert_eq!(urdf.defaulted, winch_and_cable);
    for model in [&caspr, &urdf] {
        assert_eq!(
            (model.winch, model.cable_properties),
            (Winch::default(), CableProperties::default())
        );
    }
    // A WireX file without <winch>, <cable> or limits: everything, the maximum tension too.
    let planar = io::load(&fixture("planar.wcrfx")).unwrap();
    let mut everything = winch_and_cable.clone();
    everything.push(D::TensionMax);
    assert_eq!(planar.defaulted, everything);
    assert_eq!(D::TensionMax.value(&planar), wirex::DEFAULT_TENSION_MAX);
    // The box file gives its winch, rope and limits; only the damping ratio is ours.
    let wcrfx = io::load(&fixture("box.wcrfx")).unwrap();
    assert_eq!(wcrfx.defaulted, [D::Damping]);
    assert_eq!(wcrfx.winch.gear_ratio, 10.0);
    // A native file without [winch] and [cable_properties].
    let native = io::load(&fixture("no_winch.toml")).unwrap();
    assert_eq!(native.defaulted, winch_and_cable);
    assert_eq!(D::DrumRadius.value(&native), Winch::default().drum_radius);
    assert_eq!(D::DrumRadius.name(), "winch.drum_radius");
    // Files that give everything, and the presets, have nothing defaulted.
    assert_eq!(io::load(&fixture("box.toml")).unwrap().defaulted, []);
    // Files from before the motor's acceleration and inertia: those two only.
    for path in ["written/hull.toml", "written/box_urdf.toml"] {
        assert_eq!(
            io::load(&fixture(path)).unwrap().defaulted,
            [D::MotorAccelerationLimit, D::MotorInertia],
            "{path}"
        );
    }
    for name in presets::NAMES {
        assert_eq!(presets::by_name(name).unwrap().defaulted, [], "{name}");
    }
    // The native copy writes every number: it is the same robot, with nothing defaulted.
    let copy = io::from_toml_str(&io::to_toml_string(&caspr).unwrap()).unwrap();
    assert_eq!(copy, caspr);
    assert_eq!(copy.defaulted, []);
    // Setting the limits replaces a defaulted maximum.
    let mut limited = planar.clone();
    limited.set_tension_limits(1.0, 50.0);
    assert_eq!(limited.defaulted, winch_and_cable);
}
