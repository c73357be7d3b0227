//! Scenario parsing must never panic: any bytes, as JSON and as RON, give a scenario or a
//! typed error; a parsed scenario reads back from what it writes, and builds (or fails to
//! build) with an error rather than a panic.
#![no_main]

use hyperguide_rapier::scenario::Scenario;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for parsed in [Scenario::from_json(text), Scenario::from_ron(text)] {
        if let Ok(scenario) = parsed {
            // What we write, we can read back.
            assert!(Scenario::from_json(&scenario.to_json()).is_ok());
            assert!(Scenario::from_ron(&scenario.to_ron()).is_ok());
            if scenario.bodies.len() + scenario.obstacles.len() <= 64 {
                let _ = scenario.build();
            }
        }
    }
});
