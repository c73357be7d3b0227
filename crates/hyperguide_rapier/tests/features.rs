//! The `parallel` switch follows the cargo feature: accepted with it, a typed error without
//! it (never a silent serial run). The workspace build turns the feature on; `cargo test -p
//! hyperguide_rapier` runs the other case.

use hyperguide_rapier::{Guidance, GuidanceConfig};

#[cfg(not(feature = "parallel"))]
#[test]
fn parallel_without_the_feature_is_a_typed_error() {
    use hyperguide_rapier::GuidanceError;
    let config = GuidanceConfig {
        parallel: true,
        ..GuidanceConfig::default()
    };
    assert!(matches!(
        Guidance::new(config),
        Err(GuidanceError::ParallelUnavailable)
    ));
    let mut guidance = Guidance::new(GuidanceConfig::default()).unwrap();
    assert_eq!(
        guidance.set_parallel(true),
        Err(GuidanceError::ParallelUnavailable)
    );
    assert!(!guidance.config().parallel);
}

#[cfg(feature = "parallel")]
#[test]
fn parallel_with_the_feature_is_accepted() {
    let config = GuidanceConfig {
        parallel: true,
        ..GuidanceConfig::default()
    };
    let mut guidance = Guidance::new(config).unwrap();
    assert!(guidance.config().parallel);
    guidance.set_parallel(false).unwrap();
    assert!(!guidance.config().parallel);
}
