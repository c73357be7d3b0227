//! Bodies without a force limit (issue 21, SPEC §11 "Unlimited braking"): 128 balls
//! swapping places through the centre of a circle, as trapbench's `circle-128` has them.
//!
//! Seed 0 (exactly symmetric) touched while the filter counted on unlimited braking and
//! guarded nothing: the barrier alone let the balls through, at 5 × 10⁵ times the effort
//! they need alone. Seed 26 (jittered) touched after that was fixed, while two strained
//! bodies without force limits each took the whole of their pair: the commands rang from
//! 4 to 8 × 10⁷ m/s² in ten steps.

use hyperguide_testing::traps::{CONTACT, Variant, run_guided, scene};

#[test]
fn a_crowd_without_force_limits_swaps_through_the_centre_without_contact() {
    for seed in [0, 26] {
        let outcome = run_guided(&scene("circle-128", seed), Variant::Full, None);
        eprintln!(
            "seed {seed}: arrived {}, closest {} m, effort {:.0}",
            outcome.arrived, outcome.min_separation, outcome.effort
        );
        assert!(
            outcome.arrived && !outcome.contact && outcome.min_separation > CONTACT,
            "seed {seed}: {outcome:?}"
        );
        assert!(!outcome.within_margin, "seed {seed}: within the margin");
    }
}
