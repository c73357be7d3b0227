//! Debug gizmos: goal ghosts, commanded acceleration arrows (linear and angular), the closest pair, and
//! optionally the influence shells. Toggle at run time through `GizmoConfigStore`.

use bevy::gizmos::config::{GizmoConfigGroup, GizmoConfigStore};
use bevy::prelude::*;
use bevy_rapier3d::prelude::Collider;
use bevy_rapier3d::rapier::parry::shape::TypedShape;

use crate::components::GuidanceGoal;
use crate::state::GuidanceState;
use crate::telemetry::GuidanceTelemetry;

/// The gizmo group of the debug drawing, with its own settings. Enable or disable it with
/// `GizmoConfigStore::config_mut::<HyperguideGizmos>().0.enabled`.
#[derive(Reflect, GizmoConfigGroup, Clone, Copy, Debug, PartialEq)]
#[reflect(Default)]
pub struct HyperguideGizmos {
    /// Arrow length per m/s² of commanded linear acceleration, m (the arrows show
    /// accelerations, so bodies of any mass draw alike).
    pub accel_scale: f32,
    /// Arrow length per rad/s² of commanded angular acceleration, m.
    pub angular_accel_scale: f32,
    /// Draw a sphere of radius `bounding radius + d0` around each guided body.
    pub show_influence: bool,
}

impl Default for HyperguideGizmos {
    fn default() -> Self {
        Self {
            accel_scale: 20.0,
            angular_accel_scale: 20.0,
            show_influence: false,
        }
    }
}

/// Draws the guidance's state with gizmos (needs bevy's gizmo rendering).
#[derive(Default)]
pub struct HyperguideDebugPlugin;

impl Plugin for HyperguideDebugPlugin {
    fn build(&self, app: &mut App) {
        app.init_gizmo_group::<HyperguideGizmos>()
            .register_type::<HyperguideGizmos>()
            .add_systems(PostUpdate, draw.after(TransformSystems::Propagate));
    }
}

const GHOST: Color = Color::srgba(0.4, 0.9, 1.0, 0.8);
const FORCE: Color = Color::srgb(1.0, 0.8, 0.1);
const TORQUE: Color = Color::srgb(0.9, 0.3, 1.0);
const CLOSEST: Color = Color::srgb(1.0, 0.15, 0.15);
const SHELL: Color = Color::srgba(0.5, 0.5, 0.5, 0.3);

fn draw(
    mut gizmos: Gizmos<HyperguideGizmos>,
    store: Res<GizmoConfigStore>,
    telemetry: Res<GuidanceTelemetry>,
    state: Res<GuidanceState>,
    guided: Query<(&GuidanceGoal, &GlobalTransform, Option<&Collider>)>,
) {
    let (_, settings) = store.config::<HyperguideGizmos>();
    let d0 = state.guidance().config().barrier.influence();
    for (entity, report) in telemetry.bodies() {
        let Ok((goal, transform, collider)) = guided.get(entity) else {
            continue;
        };
        let ghost = Isometry3d::new(goal.position, goal.rotation);
        if let Some(collider) = collider {
            outline(&mut gizmos, collider, ghost, GHOST);
        } else {
            gizmos.sphere(ghost, 0.1, GHOST);
        }
        let centre = transform.translation();
        gizmos.arrow(
            centre,
            centre + report.commanded_accel * settings.accel_scale,
            FORCE,
        );
        gizmos.arrow(
            centre,
            centre + report.commanded_angular_accel * settings.angular_accel_scale,
            TORQUE,
        );
        if settings.show_influence
            && let Some(collider) = collider
        {
            let radius = collider.raw.compute_local_bounding_sphere().radius + d0;
            gizmos.sphere(Isometry3d::from_translation(centre), radius, SHELL);
        }
    }
    if let Some(pair) = telemetry.report.min_separation_pair {
        gizmos.line(pair.witness1, pair.witness2, CLOSEST);
        gizmos.sphere(Isometry3d::from_translation(pair.witness1), 0.03, CLOSEST);
        gizmos.sphere(Isometry3d::from_translation(pair.witness2), 0.03, CLOSEST);
    }
}

/// The outline of a collider's shape at `pose`: boxes, balls and capsules exactly, other
/// shapes as their bounding box.
fn outline(
    gizmos: &mut Gizmos<HyperguideGizmos>,
    collider: &Collider,
    pose: Isometry3d,
    color: Color,
) {
    match collider.raw.as_typed_shape() {
        TypedShape::Cuboid(cuboid) => {
            gizmos.primitive_3d(&Cuboid::from_size(2.0 * cuboid.half_extents), pose, color);
        }
        TypedShape::Ball(ball) => {
            gizmos.sphere(pose, ball.radius, color);
        }
        TypedShape::Capsule(capsule) => {
            let half_length = capsule.half_height();
            gizmos.primitive_3d(
                &Capsule3d::new(capsule.radius, 2.0 * half_length),
                pose,
                color,
            );
        }
        _ => {
            let aabb = collider.raw.compute_local_aabb();
            let centre = pose.transform_point(Vec3A::from(aabb.center()));
            let box_pose = Isometry3d::new(centre, pose.rotation);
            gizmos.primitive_3d(&Cuboid::from_size(aabb.extents()), box_pose, color);
        }
    }
}
