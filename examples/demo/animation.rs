//! The animation mode: an animated GIF of the run, for the gallery. The simulation holds at
//! each frame's step until the renderer has captured it, so the frames are evenly spaced
//! in simulated time however slowly a software renderer draws them.

use std::fs::File;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};

use super::{Args, Clock, Demo};

/// Frames over the example's whole duration (fewer if it is done sooner).
const FRAMES: u32 = 60;
/// Each frame's time on screen, in hundredths of a second, and the last one's.
const FRAME_DELAY: u16 = 8;
const LAST_FRAME_DELAY: u16 = 250;
/// The GIF's frames are the window's, shrunk by this factor.
const SHRINK: u32 = 2;

pub struct AnimationPlugin;

impl Plugin for AnimationPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Animation>()
            .add_systems(Startup, hold_at_start)
            .add_systems(Update, capture.after(super::advance));
    }
}

/// The frames captured so far, and where the next one is due.
#[derive(Resource, Default)]
struct Animation {
    frames: Arc<Mutex<Vec<Frame>>>,
    /// A capture is on its way from the renderer.
    pending: Arc<Mutex<bool>>,
    /// Frames rendered while the renderer warms up, and when that started.
    warm_up: Option<(f32, u32)>,
    /// The final frame was asked for.
    last: bool,
}

/// One captured frame, RGBA, shrunk.
struct Frame {
    width: u16,
    height: u16,
    rgba: Vec<u8>,
}

/// Nothing moves until the renderer has compiled its pipelines (see [`capture`]).
fn hold_at_start(mut clock: ResMut<Clock>, args: Res<Args>) {
    if args.animation.is_some() {
        clock.hold_at = Some(0);
    }
}

/// Once the renderer has had 30 frames and 3 s to compile its pipelines, captures a frame
/// each `duration / FRAMES` simulated seconds, and the last when the run is done; then
/// writes the GIF and exits.
fn capture(
    mut commands: Commands,
    mut animation: ResMut<Animation>,
    mut clock: ResMut<Clock>,
    demo: Res<Demo>,
    args: Res<Args>,
    time: Res<Time<bevy::time::Real>>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some(path) = args.animation.clone() else {
        return;
    };
    let now = time.elapsed_secs();
    let (started, frames) = animation.warm_up.get_or_insert((now, 0));
    *frames += 1;
    if now - *started < 3.0 || *frames < 30 || *animation.pending.lock().unwrap() {
        return;
    }
    let every = ((demo.duration / demo.dt) / FRAMES as f32).round().max(1.0) as u64;
    let due = clock.finished || clock.hold_at.is_some_and(|at| clock.steps >= at);
    if !due {
        return;
    }
    if animation.last {
        let frames = std::mem::take(&mut *animation.frames.lock().unwrap());
        match write_gif(&path, &frames) {
            Ok(()) => {
                println!("{} frames written to {}", frames.len(), path.display());
                exit.write(AppExit::Success);
            }
            Err(error) => {
                eprintln!("error: cannot write {}: {error}", path.display());
                exit.write(AppExit::error());
            }
        }
        return;
    }
    animation.last = clock.finished;
    clock.hold_at = Some(clock.steps + every);
    *animation.pending.lock().unwrap() = true;
    let (frames, pending) = (animation.frames.clone(), animation.pending.clone());
    commands.spawn(Screenshot::primary_window()).observe(
        move |captured: On<ScreenshotCaptured>| {
            match captured.image.clone().try_into_dynamic() {
                Ok(image) => {
                    let image =
                        image.thumbnail_exact(image.width() / SHRINK, image.height() / SHRINK);
                    frames.lock().unwrap().push(Frame {
                        width: image.width() as u16,
                        height: image.height() as u16,
                        rgba: image.to_rgba8().into_raw(),
                    });
                }
                Err(error) => eprintln!("error: a frame could not be read: {error}"),
            }
            *pending.lock().unwrap() = false;
        },
    );
}

/// Writes `frames` as a GIF that loops, each frame quantised to its own palette. (Leaving
/// unchanged pixels transparent made the files larger, not smaller: the cameras move, or
/// the scene turns, so few pixels stay the same.)
fn write_gif(path: &PathBuf, frames: &[Frame]) -> Result<(), String> {
    let first = frames.first().ok_or("no frame was captured")?;
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| e.to_string())?;
    }
    let file = File::create(path).map_err(|e| e.to_string())?;
    let mut encoder =
        gif::Encoder::new(file, first.width, first.height, &[]).map_err(|e| e.to_string())?;
    encoder
        .set_repeat(gif::Repeat::Infinite)
        .map_err(|e| e.to_string())?;
    for (k, frame) in frames.iter().enumerate() {
        let mut rgba = frame.rgba.clone();
        let mut gif_frame = gif::Frame::from_rgba_speed(frame.width, frame.height, &mut rgba, 10);
        gif_frame.delay = if k + 1 == frames.len() {
            LAST_FRAME_DELAY
        } else {
            FRAME_DELAY
        };
        encoder.write_frame(&gif_frame).map_err(|e| e.to_string())?;
    }
    Ok(())
}
