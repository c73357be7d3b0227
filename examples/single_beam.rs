//! A single 3 m beam flies to its goal under the hyperbolic law, printing its trajectory
//! and the Lyapunov function `W` every 10 simulated seconds.
//!
//! Run with `cargo run --release --example single_beam`.

use glam::{Quat, Vec3};
use hyperguide::field::{
    BodyState, FreeBody, Goal, MassProperties, ObstacleWrench, Tuning, error_angle,
    error_quaternion,
};

fn main() -> Result<(), hyperguide::field::ParameterError> {
    const DT: f32 = 1.0 / 60.0;
    // The truss tuning of SPEC §7: 0.02 m/s² at most, coasting at 0.15 m/s.
    let (mass, half_extents) = (10.0, Vec3::new(0.1, 0.1, 1.5));
    let inertia = MassProperties::cuboid_principal_inertia(mass, half_extents);
    let gains = Tuning {
        max_accel: 0.02,
        coast_speed: 0.15,
        smoothing_length: 4.5,
        max_angular_accel: 0.0133,
        coast_angular_speed: 0.11,
        reference_specific_inertia: Some(inertia.max_element() / mass),
    }
    .gains()?;
    // Start parallel to the z-axis, as in the paper; end lying along x.
    let start = BodyState::at_rest(Vec3::new(-2.0, -10.0, 0.0), Quat::IDENTITY);
    let goal = Goal::at(
        Vec3::new(2.0, 0.0, 0.0),
        Quat::from_rotation_y(90f32.to_radians()),
    )
    .validate()?;
    let mut body = FreeBody::new(start, mass, inertia)?;

    println!("t_s,x_m,y_m,z_m,speed_mps,accel_mps2,attitude_error_deg,w");
    for step in 0..=(300.0 / DT) as usize {
        let mass_properties = body.mass_properties();
        let command = gains.command(
            &body.state,
            &mass_properties,
            &goal,
            &ObstacleWrench::default(),
        );
        if step % 600 == 0 {
            let p = body.state.position;
            let angle = error_angle(error_quaternion(body.state.rotation, goal.rotation));
            println!(
                "{:.0},{:.4},{:.4},{:.4},{:.4},{:.5},{:.3},{:.6e}",
                step as f32 * DT,
                p.x,
                p.y,
                p.z,
                body.state.velocity.length(),
                command.linear.length(),
                angle.to_degrees(),
                gains.energy(&body.state, &mass_properties, &goal),
            );
        }
        body.step(command.wrench(&body.state, &mass_properties, true), DT);
    }
    Ok(())
}
