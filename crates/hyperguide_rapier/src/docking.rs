//! Docking (SPEC §13): arriving at a port on another body (the station, which may move and
//! turn) along the port's axis, slowly, with contact allowed between the two docking faces
//! and nowhere else.
//!
//! A docking body's goal is a pose in the station's frame, with the station's motion as
//! feed-forward, in three phases:
//!
//! 1. **Approach.** The goal is the corridor's mouth, `length` out along the port's axis,
//!    docked attitude. The body gets there as to any goal (escape, deflection, safety).
//! 2. **Closing.** Once the body's face is within half the corridor's radius of the axis,
//!    aligned within `alignment_deg`, the goal moves in along the axis at `approach_speed`
//!    (with that speed as feed-forward) until the faces meet. Leaving the corridor (twice
//!    its radius, or four times the alignment) sends it back to the approach.
//! 3. **Docked.** The faces meet within the arrival criteria ([`Docking::DOCKED_LATERAL`]
//!    and the rest); the goal holds the body there as the station moves.
//!
//! While closing or docked, inside the corridor and closing no faster than
//! `contact_speed`, the one pair of colliders that carry the two faces (named in the
//! [`Docking`], or found as the collider that meets each face's centre) is exempt while
//! its witness points both lie on the faces (within `face_radius` of their centres): no
//! barrier, no safety constraint and no deflection, and it is counted apart in the report
//! (`docking_pairs`, `docking_contacts`). Every other pair, including the body and every
//! other collider of the station, stays guarded.

use glam::{Quat, Vec3};
use hyperguide_field::error::positive;
use hyperguide_field::{Goal, ParameterError, error_angle, error_quaternion};
use rapier3d::dynamics::{RigidBody, RigidBodyHandle};
use rapier3d::geometry::{ColliderHandle, ColliderSet};
use rapier3d::math::Pose;

use crate::error::GuidanceError;

/// A docking: which port on which body, and which face of the guided body meets it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Docking {
    /// The body the port is on: fixed, kinematic or dynamic, moving or not.
    pub station: RigidBodyHandle,
    /// The port in the station's frame: its origin at the centre of the docking face, its
    /// `+z` out of the face.
    pub port: Pose,
    /// The guided body's docking face in its own frame: origin at the face's centre, `+z`
    /// out of the body. Docked, it faces the port (`+z` against the port's `+z`), with the
    /// face's `x` along the port's `x`.
    pub face: Pose,
    /// The radius about each face's centre within which the two faces may touch, m: at
    /// least half the diagonal of the body's face, since parry's witness points of two
    /// nearly parallel faces are often a corner.
    pub face_radius: f32,
    /// The approach corridor.
    pub corridor: Corridor,
    /// The station's collider that carries the port: the only one of its colliders the
    /// body may touch. `None`: the one that meets the port's centre.
    pub port_collider: Option<ColliderHandle>,
    /// The guided body's collider that carries its face. `None`: the one that meets the
    /// face's centre.
    pub face_collider: Option<ColliderHandle>,
}

/// The approach corridor of a docking: a cylinder about the port's axis.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corridor {
    /// Its radius, m: the face's centre must stay within it while closing.
    pub radius: f32,
    /// How far out along the axis it begins, m: where the approach leads the body first.
    pub length: f32,
    /// The speed at which the goal moves in along the corridor, m/s.
    pub approach_speed: f32,
    /// The fastest closing speed at which the faces may meet, m/s: above it, the pair is
    /// guarded as any other.
    pub contact_speed: f32,
    /// The attitude error within which the body may enter, degrees.
    pub alignment_deg: f32,
}

impl Default for Corridor {
    /// 0.1 m wide, 1.5 m long, closing at 3 cm/s, contact below 5 cm/s, aligned within 2°.
    fn default() -> Self {
        Self {
            radius: 0.1,
            length: 1.5,
            approach_speed: 0.03,
            contact_speed: 0.05,
            alignment_deg: 2.0,
        }
    }
}

impl Corridor {
    /// Checks that every field is finite and positive, and that the approach is slower
    /// than the contact speed.
    ///
    /// # Errors
    /// [`ParameterError`] naming the bad field and value.
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("corridor.radius", self.radius)?;
        positive("corridor.length", self.length)?;
        positive("corridor.approach_speed", self.approach_speed)?;
        positive("corridor.contact_speed", self.contact_speed)?;
        positive("corridor.alignment_deg", self.alignment_deg)?;
        if self.approach_speed > self.contact_speed {
            return Err(ParameterError::OutOfRange {
                field: "corridor.approach_speed",
                value: self.approach_speed,
                range: "at most corridor.contact_speed",
            });
        }
        Ok(())
    }
}

impl Docking {
    /// Docked: the face's centre within this of the port's axis, m.
    pub const DOCKED_LATERAL: f32 = 0.01;
    /// Docked: the faces within this of each other along the axis, m.
    pub const DOCKED_GAP: f32 = 0.01;
    /// Docked: the face's speed relative to the port, m/s.
    pub const DOCKED_SPEED: f32 = 0.01;
    /// Docked: the attitude error, degrees.
    pub const DOCKED_ATTITUDE_DEG: f32 = 0.5;
    /// The face radius [`Docking::new`] gives, m.
    pub const DEFAULT_FACE_RADIUS: f32 = 0.5;

    /// Docks `face` (in the guided body's frame) with `port` (in `station`'s frame), with
    /// the default corridor and a 0.5 m face radius.
    #[must_use]
    pub fn new(station: RigidBodyHandle, port: Pose, face: Pose) -> Self {
        Self {
            station,
            port,
            face,
            face_radius: Self::DEFAULT_FACE_RADIUS,
            corridor: Corridor::default(),
            port_collider: None,
            face_collider: None,
        }
    }

    /// Names the colliders that carry the face (the guided body's) and the port (the
    /// station's), instead of finding them.
    #[must_use]
    pub fn with_colliders(mut self, face: ColliderHandle, port: ColliderHandle) -> Self {
        (self.face_collider, self.port_collider) = (Some(face), Some(port));
        self
    }

    /// The colliders that carry the face and the port: the ones named, or the one of each
    /// body's solid colliders that meets the face's centre (within [`FACE_DEPTH`]).
    pub(crate) fn colliders(
        &self,
        body: (RigidBodyHandle, &RigidBody),
        station: &RigidBody,
        colliders: &ColliderSet,
    ) -> Result<(ColliderHandle, ColliderHandle), GuidanceError> {
        let face = carrier(
            body,
            self.face,
            self.face_collider,
            colliders,
            "the face's collider",
        )?;
        let port = carrier(
            (self.station, station),
            self.port,
            self.port_collider,
            colliders,
            "the port's collider",
        )?;
        Ok((face, port))
    }

    /// Checks the corridor, the face radius and the two frames.
    ///
    /// # Errors
    /// [`ParameterError`] naming the bad field and value.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.corridor.validate()?;
        positive("face_radius", self.face_radius)?;
        for (field, pose) in [("port", &self.port), ("face", &self.face)] {
            let goal = Goal::at(pose.translation, pose.rotation);
            goal.validate().map_err(|error| match error {
                ParameterError::NotFinite { value, .. } => {
                    ParameterError::NotFinite { field, value }
                }
                ParameterError::OutOfRange { value, range, .. } => ParameterError::OutOfRange {
                    field,
                    value,
                    range,
                },
                other => other,
            })?;
        }
        Ok(())
    }

    /// The guided body's rotation when docked, for a port at `port_rotation` (world).
    fn docked_rotation(&self, port_rotation: Quat) -> Quat {
        // Half a turn about the port's x: the face's +z meets the port's -z.
        port_rotation * Quat::from_rotation_x(std::f32::consts::PI) * self.face.rotation.inverse()
    }

    /// Whether both witness points lie on the docking faces, for the body and the station
    /// where they stand now.
    pub(crate) fn faces_meet(
        &self,
        body: &RigidBody,
        station: &RigidBody,
        mine: Vec3,
        theirs: Vec3,
    ) -> bool {
        let on_face = |frame: Pose, point: Vec3| {
            let local = frame.inverse_transform_point(point);
            local.z.abs() <= FACE_DEPTH && local.truncate().length() <= self.face_radius
        };
        on_face(*body.position() * self.face, mine)
            && on_face(*station.position() * self.port, theirs)
    }
}

/// How far off a face's plane a witness point may be and still be on the face, m: parry's
/// witness points of touching or barely overlapping faces.
const FACE_DEPTH: f32 = 0.005;

/// The collider of `body` that carries the face at `frame` (in the body's frame): the
/// one named, if it is the body's, or the only solid one that meets the face's centre.
/// Not a compound shape, whose other parts the exemption would cover too.
fn carrier(
    (handle, body): (RigidBodyHandle, &RigidBody),
    frame: Pose,
    named: Option<ColliderHandle>,
    colliders: &ColliderSet,
    which: &'static str,
) -> Result<ColliderHandle, GuidanceError> {
    let error = |why: String| GuidanceError::DockingCollider {
        body: handle,
        which,
        why,
    };
    let centre = *body.position() * frame.translation;
    let chosen = match named {
        Some(named) => {
            let ours = colliders
                .get(named)
                .is_some_and(|c| c.parent() == Some(handle) && !c.is_sensor());
            if !ours {
                return Err(error(format!(
                    "{named:?} is not one of its solid colliders"
                )));
            }
            named
        }
        None => {
            let meeting: Vec<(ColliderHandle, f32)> = body
                .colliders()
                .iter()
                .filter_map(|&h| Some((h, colliders.get(h)?)))
                .filter(|(_, c)| !c.is_sensor())
                .map(|(h, c)| (h, c.shape().distance_to_point(c.position(), centre, true)))
                .collect();
            let near: Vec<_> = meeting.iter().filter(|(_, d)| *d <= FACE_DEPTH).collect();
            match near.as_slice() {
                [(only, _)] => *only,
                [] => {
                    let nearest = meeting
                        .iter()
                        .map(|(_, d)| *d)
                        .fold(f32::INFINITY, f32::min);
                    return Err(error(format!(
                        "none meets the face's centre (the nearest is {nearest} m from it);                          name it with Docking::with_colliders"
                    )));
                }
                several => {
                    return Err(error(format!(
                        "{} colliders meet the face's centre; name one with                          Docking::with_colliders",
                        several.len()
                    )));
                }
            }
        }
    };
    if colliders[chosen].shape().as_compound().is_some() {
        return Err(error(format!(
            "{chosen:?} is a compound shape, so every part of it would be exempt; give the              face a collider of its own"
        )));
    }
    Ok(chosen)
}

/// Where a docking stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DockingPhase {
    /// Going to the corridor's mouth.
    Approach,
    /// In the corridor, the goal moving in.
    Closing,
    /// Docked, within the arrival criteria.
    Docked,
    /// The station is gone, or its state is not finite: the body holds its last goal, at
    /// rest.
    StationLost,
}

/// A docking body's figures this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DockingReport {
    /// The phase.
    pub phase: DockingPhase,
    /// The distance of the body face's centre from the port's axis, m.
    pub lateral_error: f32,
    /// How far the face's centre is out along the port's axis, m (0 when docked).
    pub axial_gap: f32,
    /// The speed of the face's centre relative to the port, m/s.
    pub relative_speed: f32,
    /// The attitude error from the docked attitude, degrees.
    pub attitude_error_deg: f32,
    /// The faces may touch this step (see the module docs).
    pub contact_allowed: bool,
}

/// A docking and its progress.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DockingState {
    pub docking: Docking,
    /// The colliders that carry the face and the port: the only pair that may touch.
    pub face_collider: ColliderHandle,
    pub port_collider: ColliderHandle,
    /// How far out along the axis the goal is, m.
    standoff: f32,
    /// The station's velocities at the last step, and when: for its accelerations.
    last: Option<(f64, Vec3, Vec3)>,
    acceleration: Vec3,
    angular_acceleration: Vec3,
    pub report: DockingReport,
}

impl DockingState {
    pub fn new(
        docking: Docking,
        (face_collider, port_collider): (ColliderHandle, ColliderHandle),
    ) -> Self {
        Self {
            docking,
            face_collider,
            port_collider,
            standoff: docking.corridor.length,
            last: None,
            acceleration: Vec3::ZERO,
            angular_acceleration: Vec3::ZERO,
            report: DockingReport {
                phase: DockingPhase::Approach,
                lateral_error: f32::INFINITY,
                axial_gap: f32::INFINITY,
                relative_speed: f32::INFINITY,
                attitude_error_deg: f32::INFINITY,
                contact_allowed: false,
            },
        }
    }

    /// Advances the docking by one step at `time` (s) and returns the body's goal (for its
    /// centre of mass), with the station's motion and the approach as feed-forward.
    pub fn plan(&mut self, body: &RigidBody, station: &RigidBody, time: f64, dt: f32) -> Goal {
        let docking = &self.docking;
        let corridor = &docking.corridor;
        // The station's motion; its accelerations from the change of its velocities.
        let (v, w) = (station.linvel(), station.angvel());
        if let Some((then, v0, w0)) = self.last {
            let h = (time - then) as f32;
            if h > 0.0 {
                self.acceleration = (v - v0) / h;
                self.angular_acceleration = (w - w0) / h;
            }
        }
        self.last = Some((time, v, w));
        let station_goal = Goal {
            position: station.center_of_mass(),
            velocity: v,
            acceleration: self.acceleration,
            rotation: *station.rotation(),
            angular_velocity: w,
            angular_acceleration: self.angular_acceleration,
        };
        let local_com = station.mass_properties().local_mprops.local_com;
        let port = station_goal.offset_by(docking.port.translation - local_com);
        let port_rotation = *station.rotation() * docking.port.rotation;
        let axis = port_rotation * Vec3::Z;
        let docked_rotation = docking.docked_rotation(port_rotation);

        // The body's face, relative to the port.
        let rotation = *body.rotation();
        let face = body.translation() + rotation * docking.face.translation;
        let offset = face - port.position;
        let axial = offset.dot(axis);
        let lateral = (offset - axial * axis).length();
        let attitude = error_angle(error_quaternion(rotation, docked_rotation)).to_degrees();
        let face_velocity = body.linvel() + body.angvel().cross(face - body.center_of_mass());
        let relative = face_velocity - (port.velocity + w.cross(offset));
        let closing = -relative.dot(axis);

        let phase = &mut self.report.phase;
        match *phase {
            DockingPhase::Approach => {
                let in_mouth = (0.0..=corridor.length + corridor.radius).contains(&axial);
                if in_mouth
                    && lateral <= 0.5 * corridor.radius
                    && attitude <= corridor.alignment_deg
                {
                    *phase = DockingPhase::Closing;
                    self.standoff = axial.min(corridor.length);
                }
            }
            DockingPhase::Closing | DockingPhase::Docked => {
                if lateral > 2.0 * corridor.radius || attitude > 4.0 * corridor.alignment_deg {
                    *phase = DockingPhase::Approach;
                    self.standoff = corridor.length;
                }
            }
            DockingPhase::StationLost => {}
        }
        // Closing: the goal moves in while the body keeps to the corridor.
        let mut approach = 0.0;
        let inside = lateral <= corridor.radius && attitude <= 2.0 * corridor.alignment_deg;
        if *phase == DockingPhase::Closing && inside && self.standoff > 0.0 {
            approach = corridor.approach_speed;
            self.standoff = (self.standoff - corridor.approach_speed * dt).max(0.0);
        }
        let docked = self.standoff == 0.0
            && lateral <= Docking::DOCKED_LATERAL
            && axial.abs() <= Docking::DOCKED_GAP
            && relative.length() <= Docking::DOCKED_SPEED
            && attitude <= Docking::DOCKED_ATTITUDE_DEG;
        if *phase == DockingPhase::Closing && docked {
            *phase = DockingPhase::Docked;
        }
        self.report = DockingReport {
            phase: *phase,
            lateral_error: lateral,
            axial_gap: axial,
            relative_speed: relative.length(),
            attitude_error_deg: attitude,
            contact_allowed: *phase != DockingPhase::Approach
                && inside
                && closing <= corridor.contact_speed,
        };

        // The goal: the point `standoff` out along the axis, moving in at `approach` (a
        // point moving in the turning station frame: its Coriolis term too), at the docked
        // attitude; then the body's centre of mass in that pose.
        let mut point = port.offset_by(docking.port.rotation * (self.standoff * Vec3::Z));
        let inward = -approach * axis;
        point.velocity += inward;
        point.acceleration += 2.0 * w.cross(inward);
        let frame = Goal {
            rotation: docked_rotation,
            ..point
        };
        frame.offset_by(body.mass_properties().local_mprops.local_com - docking.face.translation)
    }
}
