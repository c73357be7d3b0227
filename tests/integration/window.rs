//! A real window: the truss demo under Xvfb with Mesa's software Vulkan driver, in
//! `--screenshot` mode. The PNG must exist and show the beams: more than 1 % of its pixels
//! differ clearly from the background colour.
//!
//! Needs `Xvfb` (Debian `xvfb`) and a Vulkan driver (`mesa-vulkan-drivers`), so it is
//! `#[ignore]`d: `cargo test --workspace --release` lists it as ignored, with the reason, and
//! `cargo test --workspace --release -- --ignored` runs it. `.ci/run` installs both packages
//! and runs it after the README's test command. Without `Xvfb` it fails and says so.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The truss example, built by `cargo test` next to this test binary.
fn truss_example() -> PathBuf {
    let deps = std::env::current_exe().unwrap();
    let profile_dir = deps.parent().unwrap().parent().unwrap();
    profile_dir
        .join("examples")
        .join(format!("truss{}", std::env::consts::EXE_SUFFIX))
}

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

#[test]
#[ignore = "needs Xvfb and Mesa's Vulkan driver (Debian xvfb, mesa-vulkan-drivers); run with `-- --ignored`"]
fn truss_window_renders_the_assembled_truss() {
    let example = truss_example();
    assert!(
        example.exists(),
        "{} is missing: run through `cargo test`",
        example.display()
    );
    let (_xvfb, display) = start_xvfb();
    let out = std::env::temp_dir().join(format!("hyperguide-window-{}", std::process::id()));
    let screenshot = out.join("truss.png");
    let started = Instant::now();
    let mut child = Command::new(&example)
        .arg("--screenshot")
        .arg(&screenshot)
        .arg("--out")
        .arg(&out)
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
            panic!("the truss window did not finish within 10 minutes");
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let output = child.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&output.stdout) + String::from_utf8_lossy(&output.stderr);
    assert!(status.success(), "truss exited with {status}:\n{log}");
    eprintln!("window run took {:.1} s", started.elapsed().as_secs_f32());

    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&screenshot).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut pixels).unwrap();
    let channels = info.color_type.samples();
    assert!(
        info.width >= 640 && info.height >= 360,
        "{}x{}",
        info.width,
        info.height
    );
    let pixels: Vec<&[u8]> = pixels[..info.buffer_size()].chunks(channels).collect();
    // The background is the colour of the top-right corner (sky), away from the HUD.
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
        "{:.2} % of the pixels differ from the background",
        100.0 * fraction
    );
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
