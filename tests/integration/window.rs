//! A real window: the truss demo and the other examples under Xvfb with Mesa's software
//! Vulkan driver, in `--screenshot` mode. Each PNG must exist and show the bodies: enough of
//! its pixels differ clearly from the background colour. And one example's `--animation`,
//! whose frames must show the bodies moving.
//!
//! Needs `Xvfb` (Debian `xvfb`) and a Vulkan driver (`mesa-vulkan-drivers`), so it is
//! `#[ignore]`d: `cargo test --workspace --release` lists it as ignored, with the reason, and
//! `cargo test --workspace --release -- --ignored` runs it. `.ci/run` installs both packages
//! and runs it after the README's test command. Without `Xvfb` it fails and says so.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts Xvfb on a free display, which it picks and reports once it accepts clients
/// (`-displayfd`), and returns it with the display name.
fn start_xvfb() -> (Xvfb, String) {
    use std::io::BufRead;
    let mut child = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1280x720x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("Xvfb is needed for the window test (Debian package `xvfb`)");
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let number = line.trim();
    assert!(
        !number.is_empty(),
        "Xvfb exited before reporting its display"
    );
    let display = format!(":{number}");
    (Xvfb(child), display)
}

/// The rows the HUD's text takes at the top of the window.
const HUD_ROWS: usize = 80;

/// Runs `example --screenshot` under Xvfb with `out` for its outputs, and returns the
/// share of the pixels below the HUD that differ clearly from the background (the colour
/// of the right end of the first row below it), after checking the picture's size.
fn screenshot(example: &str, out: &std::path::Path) -> f64 {
    let picture = out.join(format!("{example}.png"));
    in_window(example, "--screenshot", &picture, out);
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&picture).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut pixels).unwrap();
    let channels = info.color_type.samples();
    assert!(
        info.width >= 640 && info.height >= 360,
        "{example}: {}x{}",
        info.width,
        info.height
    );
    // Below the HUD's three lines of text: the scene alone.
    let pixels: Vec<&[u8]> = pixels[..info.buffer_size()]
        .chunks(channels)
        .skip(HUD_ROWS * info.width as usize)
        .collect();
    let background = pixels[info.width as usize - 1];
    let differs = pixels
        .iter()
        .filter(|p| {
            p.iter()
                .zip(background)
                .take(3)
                .any(|(a, b)| a.abs_diff(*b) > 40)
        })
        .count();
    let fraction = differs as f64 / pixels.len() as f64;
    eprintln!(
        "{example}: {:.2} % of the pixels differ from the background",
        100.0 * fraction
    );
    fraction
}

/// Runs `example` under Xvfb in a picture mode (`--screenshot` or `--animation`) that
/// writes `picture`, with `out` for its other outputs, and checks that it succeeds.
fn in_window(example: &str, mode: &str, picture: &std::path::Path, out: &std::path::Path) {
    let binary = super::examples::example(example);
    assert!(
        binary.exists(),
        "{} is missing: run through `cargo test`",
        binary.display()
    );
    let (_xvfb, display) = start_xvfb();
    let started = Instant::now();
    let mut child = Command::new(&binary)
        .arg(mode)
        .arg(picture)
        .arg("--out")
        .arg(out)
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_secs(600) {
            let _ = child.kill();
            panic!("the {example} window did not finish within 10 minutes");
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let output = child.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&output.stdout) + String::from_utf8_lossy(&output.stderr);
    assert!(status.success(), "{example} exited with {status}:\n{log}");
    eprintln!(
        "{example}: window run took {:.1} s",
        started.elapsed().as_secs_f32()
    );
}

fn temporary(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("hyperguide-window-{name}-{}", std::process::id()))
}

#[test]
#[ignore = "needs Xvfb and Mesa's Vulkan driver (Debian xvfb, mesa-vulkan-drivers); run with `-- --ignored`"]
fn truss_window_renders_the_assembled_truss() {
    let out = temporary("truss");
    let fraction = screenshot("truss", &out);
    assert!(
        fraction > 0.01,
        "the screenshot is nearly blank ({fraction})"
    );
    assert!(
        fraction < 0.9,
        "the screenshot is nearly all foreground ({fraction})"
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"assembled\": true"), "{summary}");
    std::fs::remove_dir_all(&out).unwrap();
}

/// Each example's window, when its run is done: the bodies drawn (the follow example's
/// three balls and the gizmos fill the least, about 0.4 % of the scene), not a blank or a
/// solid frame, and its summary written.
#[test]
#[ignore = "needs Xvfb and Mesa's Vulkan driver (Debian xvfb, mesa-vulkan-drivers); run with `-- --ignored`"]
fn examples_render_in_a_window() {
    for example in ["follow", "formation", "docking", "swarm", "patrol"] {
        let out = temporary(example);
        let fraction = screenshot(example, &out);
        assert!(
            fraction > 0.001,
            "{example}: the screenshot is nearly blank ({fraction})"
        );
        assert!(
            fraction < 0.9,
            "{example}: the screenshot is nearly all foreground ({fraction})"
        );
        assert!(out.join("summary.json").exists(), "{example}: no summary");
        std::fs::remove_dir_all(&out).unwrap();
    }
}

/// The animation mode (the gallery's GIFs): the follow example's run as at least 30
/// frames, in which the bodies move: the first and the middle frame differ in more than
/// 0.2 % of their pixels.
#[test]
#[ignore = "needs Xvfb and Mesa's Vulkan driver (Debian xvfb, mesa-vulkan-drivers); run with `-- --ignored`"]
fn an_example_records_an_animation() {
    let out = temporary("animation");
    let gif = out.join("follow.gif");
    in_window("follow", "--animation", &gif, &out);
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        frames.push(frame.buffer.to_vec());
    }
    let (first, middle) = (&frames[0], &frames[frames.len() / 2]);
    let moved = first
        .chunks(4)
        .zip(middle.chunks(4))
        .filter(|(a, b)| a.iter().zip(*b).take(3).any(|(x, y)| x.abs_diff(*y) > 40))
        .count() as f64
        / (first.len() / 4) as f64;
    eprintln!(
        "{} frames of {}x{}; {:.2} % of the pixels change by the middle",
        frames.len(),
        decoder.width(),
        decoder.height(),
        100.0 * moved
    );
    assert!(frames.len() >= 30, "{} frames", frames.len());
    assert!(moved > 0.002, "nothing moved ({moved})");
    std::fs::remove_dir_all(&out).unwrap();
}
