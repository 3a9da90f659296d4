//! Particle frames through the real processes and bus: a DEM run with frames
//! at 100 Hz of sim time records every frame the sim published; the recording
//! passes `pymcap-cli doctor` and its scenes decode with Foxglove's published
//! protobuf schemas; `granhop render` draws a frame and a video; a real
//! Foxglove WebSocket client (@foxglove/ws-protocol) watching `--live`
//! receives a state and a frame.

mod common;

use common::{config, free_port, granhop, out_dir, python_check, root, run_config, text};
use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// `granhop render <mcap> <args>`, which must succeed; its output text.
fn render(mcap: &Path, args: &[&str]) -> String {
    let mut all = vec!["render", mcap.to_str().expect("utf-8")];
    all.extend_from_slice(args);
    let out = granhop(&all);
    assert!(out.status.success(), "{}", text(&out));
    text(&out)
}

/// `granhop run` of the small DEM hop with frames at 100 Hz into `out`.
fn run_with_frames(out: &Path, extra: &[&str]) -> Output {
    let cfg = config("hop_dem_small.toml");
    let (out_s, cache) = (
        out.display().to_string(),
        out.join("beds").display().to_string(),
    );
    let mut args = vec![
        "run",
        cfg.to_str().expect("utf-8"),
        "--out",
        &out_s,
        "--bed-cache",
        &cache,
        "--set",
        "frames.rate_hz=100",
    ];
    args.extend_from_slice(extra);
    let output = granhop(&args);
    assert!(output.status.success(), "{}", text(&output));
    output
}

/// The number after `key=` on the first log line holding `marker`.
fn logged(output: &Output, marker: &str, key: &str) -> u64 {
    let all = text(output);
    let line = all
        .lines()
        .find(|l| l.contains(marker))
        .unwrap_or_else(|| panic!("no {marker:?} line:\n{all}"));
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(&format!("{key}=")))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no {key} in {line}"))
}

/// The channel topics of a recording.
fn recorded_channels(mcap: &Path) -> BTreeSet<String> {
    let bytes = std::fs::read(mcap).expect("recording");
    let summary = mcap::Summary::read(&bytes)
        .expect("mcap")
        .expect("a summary");
    summary.channels.values().map(|c| c.topic.clone()).collect()
}

/// The topics `docs/foxglove_layout.json` refers to: the 3D panel's topics
/// and the topic of each plotted message path (`/topic.field`).
fn layout_topics() -> BTreeSet<String> {
    let text = std::fs::read_to_string(root().join("docs/foxglove_layout.json")).expect("layout");
    let layout: serde_json::Value = serde_json::from_str(&text).expect("layout JSON");
    let mut topics = BTreeSet::new();
    let mut stack = vec![&layout];
    while let Some(v) = stack.pop() {
        match v {
            serde_json::Value::Object(map) => {
                if let Some(shown) = map.get("topics").and_then(|t| t.as_object()) {
                    topics.extend(shown.keys().cloned());
                }
                if let Some(path) = map.get("value").and_then(|p| p.as_str()) {
                    topics.insert(path.split('.').next().unwrap_or(path).to_owned());
                }
                stack.extend(map.values());
            }
            serde_json::Value::Array(items) => stack.extend(items),
            _ => {}
        }
    }
    assert!(
        topics.len() >= 5,
        "the layout shows scenes and plots: {topics:?}"
    );
    topics
}

#[test]
fn a_dem_run_records_every_frame_as_foxglove_scenes_and_renders_them() {
    let dir = out_dir("frames-run");
    let out = dir.join("run");
    let output = run_with_frames(&out, &[]);
    let published = logged(&output, "run over", "frames_published");
    let recorded = logged(&output, "recording finished", "frames");
    // 441 ticks at 1 kHz, a frame every 10: ticks 0, 10, …, 440.
    assert_eq!(published, 45);
    assert_eq!(recorded, published);

    let mcap = out.join("run.mcap");
    let (py, said) = python_check(
        "check_foxglove.py",
        &mcap,
        "pip install mcap pymcap-cli foxglove-schemas-protobuf",
    );
    assert_eq!(py["doctor"], 0, "pymcap-cli doctor: {said}");
    for (topic, schema) in [
        ("/frames", "foxglove.PointCloud"),
        ("/robot", "foxglove.SceneUpdate"),
        ("/tf", "foxglove.FrameTransforms"),
    ] {
        assert_eq!(py["counts"][topic], published, "{topic}: {py}");
        assert_eq!(py["schemas"][topic], schema, "{py}");
    }
    let points = py["points"].as_array().expect("points");
    assert!(
        points.iter().all(|n| n == 1800),
        "every sphere in every frame: {py}"
    );
    assert_eq!(
        py["fields"],
        serde_json::json!(["x", "y", "z", "radius", "speed"])
    );
    assert_eq!(py["foot_size"], serde_json::json!([0.02, 0.02, 0.1]));
    assert_eq!(
        py["children"],
        serde_json::json!(["foot", "body", "surface"])
    );
    let radius = py["first_point"][3].as_f64().expect("radius");
    assert!((radius - 0.003).abs() < 1e-6, "{py}");

    // Every topic the Foxglove layout in docs/ shows is a channel of the recording.
    let channels = recorded_channels(&mcap);
    for topic in layout_topics() {
        assert!(
            channels.contains(&topic),
            "the layout's {topic} is not in {channels:?}"
        );
    }

    let png = dir.join("deepest.png");
    let drawn = render(
        &mcap,
        &["--at", "0.15", "--out", png.to_str().expect("utf-8")],
    );
    assert!(
        drawn.contains("frame at t = 0.1500 s, 1800 spheres"),
        "{drawn}"
    );
    let header = std::fs::read(&png).expect("png");
    assert!(header.starts_with(b"\x89PNG"), "a PNG");

    let video = dir.join("hop.mp4");
    // Needs ffmpeg on the PATH.
    let encoded = render(&mcap, &["--video", video.to_str().expect("utf-8")]);
    assert!(encoded.contains("45 frames at 25 fps"), "{encoded}");
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,codec_name",
            "-of",
            "csv=p=0",
        ])
        .arg(&video)
        .output()
        .expect("ffprobe comes with ffmpeg");
    assert_eq!(String::from_utf8_lossy(&probe.stdout).trim(), "h264,45");
}

#[test]
fn render_refuses_a_recording_without_frames() {
    let dir = out_dir("frames-none");
    let cfg = config("hop_rft.toml");
    let out = dir.join("rft");
    let ran = run_config(&cfg, &out, &[]);
    assert!(ran.status.success(), "{}", text(&ran));
    let png = dir.join("none.png");
    let refused = granhop(&[
        "render",
        out.join("run.mcap").to_str().expect("utf-8"),
        "--at",
        "0",
        "--out",
        png.to_str().expect("utf-8"),
    ]);
    assert_eq!(refused.status.code(), Some(1), "{}", text(&refused));
    assert!(
        text(&refused).contains("has no particle frames"),
        "{}",
        text(&refused)
    );
    assert!(!png.exists());
}

#[test]
fn a_foxglove_websocket_client_watches_a_live_run() {
    let dir = out_dir("frames-live");
    let client_dir = root().join("cli/tests/support/foxglove_ws_client");
    assert!(
        client_dir
            .join("node_modules/@foxglove/ws-protocol")
            .exists(),
        "install the client first: npm ci --prefix cli/tests/support/foxglove_ws_client"
    );
    let port = free_port();
    // The client first: it retries until the run's live view is up.
    let client = Command::new("node")
        .arg(client_dir.join("client.mjs"))
        .arg(format!("ws://127.0.0.1:{port}"))
        .arg("120")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("node must be installed");
    let port_s = port.to_string();
    run_with_frames(
        &dir.join("run"),
        &["--set", "run.hops=2", "--live", "--port", &port_s],
    );
    let seen = client.wait_with_output().expect("client");
    assert!(seen.status.success(), "{}", text(&seen));
    let got: serde_json::Value = serde_json::from_slice(&seen.stdout).expect("JSON");
    let channels = got["channels"].as_array().expect("channels");
    for topic in ["/state", "/command", "/plan", "/frames", "/robot", "/tf"] {
        assert!(
            channels.iter().any(|c| c == topic),
            "{topic} advertised: {got}"
        );
    }
    assert_eq!(got["state_encoding"], "json");
    assert!(got["state"]["seq"].is_u64(), "a state message: {got}");
    assert_eq!(got["frame_schema"], "foxglove.PointCloud");
    // 1800 spheres of 20 bytes, and the cloud's header.
    let bytes = got["frame_bytes"].as_u64().expect("frame bytes");
    assert!((36_000..36_400).contains(&bytes), "{got}");
}
