//! The examples, headless: each runs to the end and its `summary.json` meets the issue's
//! targets. `cargo test` builds the examples next to this test binary.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

pub(crate) fn example(name: &str) -> PathBuf {
    let deps = std::env::current_exe().unwrap();
    let profile_dir = deps.parent().unwrap().parent().unwrap();
    profile_dir
        .join("examples")
        .join(format!("{name}{}", std::env::consts::EXE_SUFFIX))
}

/// Runs `name --headless` and returns its summary.
fn summary(name: &str) -> Value {
    let binary = example(name);
    assert!(
        binary.exists(),
        "{} is missing: run through `cargo test`",
        binary.display()
    );
    let out = std::env::temp_dir().join(format!("hyperguide-{name}-{}", std::process::id()));
    let output = Command::new(&binary)
        .args(["--headless", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&output.stdout) + String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "{name} exited with {}:\n{log}",
        output.status
    );
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    eprintln!("{name}: {text}");
    serde_json::from_str(&text).unwrap()
}

/// Asserts that `pointer` in the summary is within `share` of the figure the README
/// quotes for it.
fn quoted(summary: &Value, pointer: &str, readme: f64, share: f64) {
    let value = number(summary, pointer);
    assert!(
        (value - readme).abs() <= share * readme.abs(),
        "{pointer} = {value}, the README quotes {readme} (within {share}): {summary}"
    );
}

fn number(summary: &Value, pointer: &str) -> f64 {
    summary
        .pointer(pointer)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("{pointer} is not a number in {summary}"))
}

#[test]
fn follow_tracks_a_figure_eight_within_a_centimetre_with_feed_forward() {
    let s = summary("follow");
    assert!(number(&s, "/feed_forward/max_error_m") <= 0.01, "{s}");
    // Without it the follower lags by metres: the feed-forward is what does it.
    assert!(number(&s, "/no_feed_forward/median_error_m") > 0.1, "{s}");
    assert_eq!(number(&s, "/contact_steps"), 0.0, "{s}");
    // The README's figures (its examples table), to their last digit.
    quoted(&s, "/feed_forward/median_error_m", 2.1e-3, 0.05);
    quoted(&s, "/feed_forward/max_error_m", 3.8e-3, 0.05);
    quoted(&s, "/no_feed_forward/median_error_m", 2.4, 0.05);
    quoted(&s, "/no_feed_forward/max_error_m", 4.7, 0.05);
}

/// The truss demo, as the README quotes it: assembled at 208.0 s (within 5 %), closest
/// pass 0.242 m (at least 0.2 m), `W` never rising, no contact.
#[test]
fn the_truss_demo_assembles_as_the_readme_says() {
    let s = summary("truss");
    assert_eq!(s["assembled"], Value::Bool(true), "{s}");
    quoted(&s, "/time_to_assemble_s", 208.0, 0.05);
    assert!(number(&s, "/min_separation_m") >= 0.2, "{s}");
    quoted(&s, "/min_separation_m", 0.242, 0.05);
    assert_eq!(number(&s, "/max_w_rise"), 0.0, "{s}");
    assert_eq!(number(&s, "/contacts/steps"), 0.0, "{s}");
}

#[test]
fn formation_holds_and_reforms_without_a_pair_within_the_margin() {
    let s = summary("formation");
    let closest = s["closest_pair_m"].as_f64().unwrap_or(f64::INFINITY);
    assert!(closest > number(&s, "/safety_margin_m"), "{s}");
    assert_eq!(number(&s, "/contact_steps"), 0.0, "{s}");
    assert!(number(&s, "/v_worst_station_error_m") <= 0.01, "{s}");
    assert!(number(&s, "/ring_worst_station_error_m") <= 0.01, "{s}");
    quoted(&s, "/v_worst_station_error_m", 1.1e-3, 0.1);
    quoted(&s, "/ring_worst_station_error_m", 1.2e-3, 0.1);
    quoted(&s, "/closest_pair_m", 0.105, 0.05);
}

#[test]
fn docking_meets_the_arrival_criteria_on_a_turning_station() {
    let s = summary("docking");
    assert_eq!(s["docked"], Value::Bool(true), "{s}");
    assert_eq!(s["phase"], "Docked", "{s}");
    assert!(number(&s, "/relative_speed_m_s") <= 0.01, "{s}");
    assert!(number(&s, "/lateral_error_m") <= 0.01, "{s}");
    assert!(number(&s, "/attitude_error_deg") <= 0.5, "{s}");
    assert_eq!(
        number(&s, "/contact_steps"),
        0.0,
        "no contact but the faces: {s}"
    );
    assert!(
        number(&s, "/face_contact_steps") > 0.0,
        "the faces met: {s}"
    );
    assert!(number(&s, "/station_spin_rad_s") >= 0.05, "{s}");
    quoted(&s, "/docked_at_s", 102.0, 0.05);
    quoted(&s, "/closest_unplanned_pair_m", 0.146, 0.05);
}

#[test]
fn swarm_reports_its_frame_rate_and_guidance_share() {
    let s = summary("swarm");
    assert_eq!(number(&s, "/bodies"), 1000.0, "{s}");
    assert!(number(&s, "/timed_frames") >= 1000.0, "{s}");
    let share = number(&s, "/median_guidance_share");
    assert!(share > 0.0 && share < 1.0, "{s}");
    assert!(number(&s, "/frames_per_second") > 0.0, "{s}");
    assert_eq!(number(&s, "/contact_steps"), 0.0, "{s}");
}

#[test]
fn patrol_goes_round_the_room_without_stopping_at_a_corner() {
    let s = summary("patrol");
    let cruise = number(&s, "/cruise_m_s");
    for guard in 0..2 {
        assert!(number(&s, &format!("/laps/{guard}")) >= 5.0, "{s}");
    }
    assert!(number(&s, "/slowest_corner_m_s") > 0.5 * cruise, "{s}");
    assert_eq!(number(&s, "/contact_steps"), 0.0, "{s}");
}
