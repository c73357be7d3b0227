//! The seven-beam truss (SPEC §7) in pure rapier: it assembles, never touches, keeps `W`
//! non-increasing and keeps its commands within the configured bound.

use hyperguide_testing as common;

use hyperguide::rapier::scenario::truss;

#[test]
fn truss_assembles_without_contact() {
    let scenario = truss();
    let mut world = scenario.build().unwrap();
    let bound = scenario.limits.max_force.unwrap() / 10.0;
    let (mut min_all_pairs, mut max_contacts) = (f32::INFINITY, 0);
    let (mut previous_w, mut max_w_rise, mut w0) = (None::<f64>, 0.0f64, 0.0);
    let (mut max_accel, mut min_guided, mut assembled_at) = (0.0f32, f32::INFINITY, None);
    let mut last = None;
    world.run_with(|this, report| {
        let (d, _) = common::min_distance_over_all_pairs(&this.world);
        min_all_pairs = min_all_pairs.min(d);
        max_contacts = max_contacts.max(common::active_contacts(&this.world));
        if let Some(previous) = previous_w {
            max_w_rise = max_w_rise.max((report.w - previous) / w0);
        } else {
            w0 = report.w;
        }
        previous_w = Some(report.w);
        max_accel = max_accel.max(report.max_accel);
        min_guided = min_guided.min(report.min_separation);
        if report.converged && assembled_at.is_none() {
            assembled_at = Some(report.time);
        }
        last = Some(report.clone());
    });
    let last = last.unwrap();
    eprintln!(
        "truss: assembled at {assembled_at:?} s, min separation {min_all_pairs} m (guidance saw {min_guided}), \
         peak accel {max_accel} m/s², max W rise {max_w_rise:e} of W(0) = {w0}, final errors {} m / {}°",
        last.max_position_error(),
        last.max_attitude_error_deg()
    );
    assert!(min_all_pairs > 0.0, "contact: {min_all_pairs} m");
    assert_eq!(max_contacts, 0, "rapier reported active contacts");
    assert!(
        max_accel <= bound * (1.0 + 1e-5),
        "peak accel {max_accel} > {bound}"
    );
    assert!(max_w_rise <= 1e-4, "W rose by {max_w_rise:e} of W(0)");
    assert!(last.converged, "not assembled by 300 s");
    assert!(last.max_position_error() < 0.01 && last.max_attitude_error_deg() < 0.5);
}
