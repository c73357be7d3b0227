//! Settings at run time: `GuidanceSettings` handed to the guidance when it changes, and
//! the colliders of `IgnoredByGuidance` entities left out.

use bevy::prelude::*;
use bevy_rapier3d::prelude::RapierColliderHandle;

use crate::components::IgnoredByGuidance;
use crate::state::{GuidanceSettings, GuidanceState};

/// Hands changed settings to the guidance; a refused one is logged and put back.
pub(crate) fn apply_settings(
    mut state: ResMut<GuidanceState>,
    mut settings: ResMut<GuidanceSettings>,
) {
    if !settings.is_changed() || settings.is_added() {
        return;
    }
    let guidance = &mut state.guidance;
    let wanted = *settings;
    let results = [
        ("safety", guidance.set_safety(wanted.safety)),
        ("escape", guidance.set_escape(wanted.escape)),
        ("deflection", guidance.set_deflection(wanted.deflection)),
        ("tolerances", guidance.set_tolerances(wanted.tolerances)),
    ];
    for (part, result) in results {
        if let Err(error) = result {
            warn!("GuidanceSettings.{part} refused: {error}; it keeps its last value");
        }
    }
    // What the guidance now runs with, without counting as a change.
    *settings.bypass_change_detection() = GuidanceSettings::of(guidance.config());
}

/// An `IgnoredByGuidance` entity whose collider is new, or is newly ignored.
type NewlyIgnored = (
    With<IgnoredByGuidance>,
    Or<(Added<IgnoredByGuidance>, Changed<RapierColliderHandle>)>,
);

/// Keeps the guidance's set of ignored colliders in step with the `IgnoredByGuidance`
/// entities and their colliders.
pub(crate) fn ignore_colliders(
    mut state: ResMut<GuidanceState>,
    changed: Query<(), NewlyIgnored>,
    mut removed: RemovedComponents<IgnoredByGuidance>,
    ignored: Query<&RapierColliderHandle, With<IgnoredByGuidance>>,
) {
    if changed.is_empty() && removed.read().next().is_none() {
        return;
    }
    let handles = ignored.iter().map(|handle| handle.0).collect();
    if handles != state.ignored {
        state.ignored = handles;
        state.apply_filter();
    }
}
