//! The settings components and resource reflect field by field, as bevy's inspector and
//! scenes need: each goes through the type registry's serializer and back unchanged, and a
//! gain edited through its reflected path reaches the guidance.

use bevy::prelude::*;
use bevy::reflect::serde::{ReflectDeserializer, ReflectSerializer};
use bevy::reflect::{FromReflect, GetPath, TypeRegistry};
use bevy_hyperguide::prelude::*;
use bevy_rapier3d::prelude::RapierRigidBodyHandle;
use hyperguide_field::AngularDamping;
use serde::de::DeserializeSeed;

/// `value` written by the registry's serializer to RON and read back.
fn round_trip<T: Reflect + FromReflect>(registry: &TypeRegistry, value: &T) -> (String, T) {
    let text = ron::to_string(&ReflectSerializer::new(value, registry)).expect("serialises");
    let mut reader = ron::Deserializer::from_str(&text).expect("RON");
    let read = ReflectDeserializer::new(registry)
        .deserialize(&mut reader)
        .unwrap_or_else(|e| panic!("{text}: {e}"));
    let read = T::from_reflect(read.as_partial_reflect()).expect("from reflect");
    (text, read)
}

#[test]
fn settings_reflect_field_by_field() {
    let mut app = crate::headless_app();
    crate::start_in_free_space(&mut app);
    let gains = GuidanceGains(Gains {
        position_gain: 0.7,
        angular_damping: AngularDamping::Uniform(0.12),
        ..Gains::default()
    });
    let limits = GuidanceLimits(ActuatorLimits {
        max_force: 3.0,
        max_torque: 0.5,
    });
    let station = app.world_mut().spawn_empty().id();
    let dock = DockWith::new(
        station,
        Transform::from_xyz(0.0, 0.0, 1.0),
        Transform::from_rotation(Quat::from_rotation_y(0.3)),
    );
    let path = GuidancePath::from(vec![
        Transform::IDENTITY,
        Transform::from_xyz(2.0, 0.0, 0.0).with_rotation(Quat::from_rotation_z(0.5)),
    ])
    .looped();
    let mut settings = *app.world().resource::<GuidanceSettings>();
    settings.safety.margin = 0.08;
    settings.escape.max_attempts = 5;
    let registry = app.world().resource::<AppTypeRegistry>().read();
    let (text, read) = round_trip(&registry, &gains);
    assert_eq!(read, gains, "{text}");
    assert!(text.contains("position_gain"), "not field by field: {text}");
    let (text, read) = round_trip(&registry, &limits);
    assert_eq!(read, limits, "{text}");
    let (text, read) = round_trip(&registry, &dock);
    assert_eq!(read, dock, "{text}");
    let (text, read) = round_trip(&registry, &path);
    assert_eq!(read, path, "{text}");
    let (text, read) = round_trip(&registry, &settings);
    assert_eq!(read, settings, "{text}");
}

/// An inspector edits a component through its reflected path; the change is the user's,
/// and the guidance takes it at the next step.
#[test]
fn a_gain_edited_by_reflection_reaches_the_guidance() {
    let mut app = crate::headless_app();
    crate::start_in_free_space(&mut app);
    let ball = crate::guided_ball(app.world_mut(), Vec3::ZERO, Vec3::X);
    app.world_mut()
        .entity_mut(ball)
        .insert(GuidanceGains(Gains::default()));
    app.update();
    let mut gains = app.world_mut().get_mut::<GuidanceGains>(ball).unwrap();
    *gains
        .path_mut::<f32>(".0.position_gain")
        .expect("a reflected path") = 0.25;
    app.update();
    let handle = app.world().get::<RapierRigidBodyHandle>(ball).unwrap().0;
    let guided = app
        .world()
        .resource::<GuidanceState>()
        .guidance()
        .settings(handle)
        .expect("guided")
        .gains
        .position_gain;
    assert_eq!(guided, 0.25);
}
