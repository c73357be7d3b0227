//! Settings at run time: `GuidanceSettings` handed to the guidance when it changes, and
//! the colliders of `IgnoredByGuidance` entities left out.

use bevy::prelude::*;
use bevy_rapier3d::prelude::RapierColliderHandle;
use hyperguide_rapier::GuidanceError;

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
    let (wanted, running) = (*settings, GuidanceSettings::of(guidance.config()));
    // Only the parts that changed: setting the escape drops every route under way, and the
    // safety filter or the deflection rebuilds the neighbour list.
    let refused = |part: &str, error: GuidanceError| {
        warn!("GuidanceSettings.{part} refused: {error}; it keeps its last value");
    };
    if wanted.safety != running.safety
        && let Err(error) = guidance.set_safety(wanted.safety)
    {
        refused("safety", error);
    }
    if wanted.escape != running.escape
        && let Err(error) = guidance.set_escape(wanted.escape)
    {
        refused("escape", error);
    }
    if wanted.deflection != running.deflection
        && let Err(error) = guidance.set_deflection(wanted.deflection)
    {
        refused("deflection", error);
    }
    if wanted.tolerances != running.tolerances
        && let Err(error) = guidance.set_tolerances(wanted.tolerances)
    {
        refused("tolerances", error);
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
    // Read every removal, so that none is left for the next run.
    let removed_any = removed.read().count() > 0;
    if changed.is_empty() && !removed_any {
        return;
    }
    let handles = ignored.iter().map(|handle| handle.0).collect();
    if handles != state.ignored {
        state.ignored = handles;
        state.apply_filter();
    }
}
