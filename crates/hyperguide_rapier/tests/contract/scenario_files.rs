//! Scenario files: JSON and RON round trips, and errors that name the file, the line, the
//! column and the field.

use hyperguide_field::AngularDamping;
use hyperguide_rapier::scenario::{FORMAT_VERSION, GainsSpec, Scenario, ScenarioError, truss};

const MINIMAL: &str = r#"{
  "name": "two balls",
  "dt": 0.016666668,
  "duration": 60.0,
  "gains": { "tuning": { "max_accel": 0.5, "coast_speed": 0.5, "smoothing_length": 2.0,
             "max_angular_accel": 1.0, "coast_angular_speed": 0.5,
             "reference_specific_inertia": null } },
  "barrier": { "firas": { "strength": 0.01, "influence": 0.5 } },
  "bodies": [
    { "name": "a", "shape": { "ball": { "radius": 0.3 } }, "mass": { "total": 1.0 },
      "start": { "position": [-3, 0, 0] }, "goal": { "position": [3, 0, 0] } },
    { "name": "b", "shape": { "ball": { "radius": 0.3 } }, "mass": { "density": 1000.0 },
      "start": { "position": [3, 0.1, 0] }, "goal": { "position": [-3, 0, 0] } }
  ]
}"#;

fn parse_error(text: &str) -> (usize, usize, String, String) {
    match Scenario::from_json(text) {
        Err(ScenarioError::Parse {
            line,
            column,
            field,
            message,
            ..
        }) => (line, column, field, message),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn truss_round_trips_through_json_and_ron() {
    let scenario = truss();
    assert_eq!(Scenario::from_json(&scenario.to_json()).unwrap(), scenario);
    assert_eq!(Scenario::from_ron(&scenario.to_ron()).unwrap(), scenario);
}

#[test]
fn minimal_file_parses_builds_and_runs() {
    let scenario = Scenario::from_json(MINIMAL).unwrap();
    let mut world = scenario.build().unwrap();
    let run = world.run();
    assert_eq!(run.reports.len(), 3600);
    assert_eq!(run.trajectory.len(), 2 * 3600);
    assert!(run.reports.iter().all(|r| r.min_separation > 0.0));
    assert!(run.reports.last().unwrap().converged);
}

#[test]
fn unknown_field_is_rejected_with_its_position() {
    let text = MINIMAL.replace(
        r#""radius": 0.3 } }, "mass": { "total""#,
        r#""radius": 0.3, "colour": 1 } }, "mass": { "total""#,
    );
    let (line, column, field, message) = parse_error(&text);
    assert_eq!(line, 10);
    assert!(column > 30, "column {column}");
    assert_eq!(field, "bodies[0].shape.ball.colour");
    assert!(message.contains("unknown field `colour`"), "{message}");
}

#[test]
fn wrong_type_missing_field_and_bad_value_name_the_field() {
    let (line, _, field, message) =
        parse_error(&MINIMAL.replace(r#""dt": 0.016666668"#, r#""dt": "fast""#));
    assert_eq!((line, field.as_str()), (3, "dt"));
    assert!(message.contains("invalid type"), "{message}");

    let (_, _, field, message) = parse_error(&MINIMAL.replace(r#""duration": 60.0,"#, ""));
    assert_eq!(field, ".");
    assert!(message.contains("missing field `duration`"), "{message}");

    let (line, _, field, message) = parse_error(&MINIMAL.replace(
        r#""radius": 0.3 } }, "mass": { "density""#,
        r#""radius": -0.3 } }, "mass": { "density""#,
    ));
    assert_eq!((line, field.as_str()), (12, "bodies[1].shape.ball.radius"));
    assert!(
        message.contains("must be finite and > 0, got -0.3"),
        "{message}"
    );

    let (_, _, field, message) =
        parse_error(&MINIMAL.replace(r#""coast_speed": 0.5"#, r#""coast_speed": 0.0"#));
    assert_eq!(field, "gains");
    assert!(
        message.contains("`coast_speed` must be > 0, got 0"),
        "{message}"
    );
}

#[test]
fn duplicate_names_and_malformed_text_are_rejected() {
    let (_, _, field, message) = parse_error(&MINIMAL.replace(r#""name": "b""#, r#""name": "a""#));
    assert_eq!(field, "bodies");
    assert!(message.contains("duplicate body name `a`"), "{message}");
    let (line, column, _, message) = parse_error("{\n  \"name\": \"x\",,\n}");
    assert_eq!((line, column), (2, 15));
    assert!(message.contains("key must be a string"), "{message}");
}

#[test]
fn errors_name_the_file() {
    let dir = std::env::temp_dir().join(format!("hyperguide-scenario-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("broken.json");
    std::fs::write(
        &json,
        MINIMAL.replace(r#""dt": 0.016666668"#, r#""dt": -1"#),
    )
    .unwrap();
    let error = Scenario::from_path(&json).unwrap_err().to_string();
    assert!(
        error.starts_with(&format!("{}:3:", json.display())),
        "{error}"
    );
    assert!(error.contains("field `dt`"), "{error}");

    let ron = dir.join("broken.ron");
    let text = truss().to_ron().replace("duration:", "duraton:");
    std::fs::write(&ron, text).unwrap();
    let error = Scenario::from_path(&ron).unwrap_err().to_string();
    assert!(error.starts_with(&ron.display().to_string()), "{error}");
    assert!(error.contains("duraton"), "{error}");

    let good = dir.join("truss.ron");
    std::fs::write(&good, truss().to_ron()).unwrap();
    assert_eq!(Scenario::from_path(&good).unwrap(), truss());
    let unknown = dir.join("truss.yaml");
    std::fs::write(&unknown, "name: truss").unwrap();
    assert!(matches!(
        Scenario::from_path(&unknown),
        Err(ScenarioError::UnknownFormat { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Degenerate shapes: a zero half-extent, an empty hull and a flat hull are rejected with
/// the field.
#[test]
fn degenerate_shapes_are_rejected() {
    let cuboid = r#""shape": { "cuboid": { "half_extents": [0.5, 0.0, 0.5] } }"#;
    let (_, _, field, message) =
        parse_error(&MINIMAL.replacen(r#""shape": { "ball": { "radius": 0.3 } }"#, cuboid, 1));
    assert_eq!(field, "bodies[0].shape.cuboid.half_extents");
    assert!(message.contains("> 0"), "{message}");
    for points in ["[]", "[[0,0,0],[1,0,0],[0,1,0],[1,1,0]]"] {
        let hull = format!(r#""shape": {{ "convex_hull": {{ "points": {points} }} }}"#);
        let (_, _, field, message) =
            parse_error(&MINIMAL.replacen(r#""shape": { "ball": { "radius": 0.3 } }"#, &hull, 1));
        assert_eq!(field, "bodies[0].shape.convex_hull.points");
        assert!(message.contains("not all in one plane"), "{message}");
    }
}

/// The truss as the last release wrote it (`truss().to_json()` at 2089473): no `version`,
/// and `angular_damping` as a bare number. It still loads, as `uniform`, and builds.
#[test]
fn last_release_files_still_load() {
    let text = include_str!("data/truss-0.1-last-release.json");
    let scenario = Scenario::from_json(text).unwrap();
    assert_eq!(scenario.version, 1);
    match scenario.gains {
        GainsSpec::Raw(gains) => assert_eq!(gains.angular_damping, AngularDamping::Uniform(0.12)),
        other => panic!("expected raw gains, got {other:?}"),
    }
    assert_eq!(scenario.bodies.len(), 7);
    scenario.build().unwrap();
    // Written again, it is this release's format, and reads back the same.
    let written = scenario.to_json();
    assert!(
        written.contains(&format!("\"version\": {FORMAT_VERSION}")),
        "{written}"
    );
    let again = Scenario::from_json(&written).unwrap();
    assert_eq!(
        Scenario {
            version: scenario.version,
            ..again
        },
        scenario
    );
}

/// A wrong form of an enum field says which forms there are; a version from the future is
/// refused, naming the versions this build reads.
#[test]
fn enum_errors_name_the_accepted_forms_and_versions_are_checked() {
    let text = include_str!("data/truss-0.1-last-release.json")
        .replace(r#""angular_damping": 0.12"#, r#""angular_damping": "fast""#);
    let (_, _, field, message) = parse_error(&text);
    assert_eq!(field, "gains.raw.angular_damping");
    for form in ["uniform", "ratio", "bare number"] {
        assert!(message.contains(form), "{message}");
    }
    let future = MINIMAL.replace(
        r#""name": "two balls","#,
        r#""version": 99, "name": "two balls","#,
    );
    let (_, _, field, message) = parse_error(&future);
    assert_eq!(field, "version");
    assert!(message.contains("format version 99"), "{message}");
    let current = MINIMAL.replace(
        r#""name": "two balls","#,
        &format!(r#""version": {FORMAT_VERSION}, "name": "two balls","#),
    );
    assert_eq!(
        Scenario::from_json(&current).unwrap().version,
        FORMAT_VERSION
    );
}
