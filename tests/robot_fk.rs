//! Pins `twin robot fk` end to end: the JSON layout and numbers (against the planner's FK
//! and a peer library's values), the table form, bad input (a URDF missing a limit, wrong
//! joint counts, a missing file) exiting 2 with a clear message, and the shipped URDF
//! passing urdfdom's `check_urdf` (a required peer: Debian's liburdfdom-tools; the test
//! fails without it unless `TWIN_SKIP_PEERS` names `check_urdf`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{repo, twin, write};
use serde_json::Value;

#[test]
fn fk_json_lists_every_link_relative_to_the_root() {
    let out = twin()
        .current_dir(repo())
        .args([
            "robot",
            "fk",
            "--joints=0.3,-0.4,1.1,0.9,-0.7,0.5",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let joints = j["joints"].as_object().unwrap();
    assert_eq!(joints.len(), 6);
    assert_eq!(joints["elbow"].as_f64(), Some(1.1));
    assert_eq!(joints["shoulder"].as_f64(), Some(-0.4));
    let links = j["links"].as_object().unwrap();
    assert_eq!(links.len(), 10);
    let root = &links["base_link"];
    assert_eq!(root["translation_m"], serde_json::json!([0.0, 0.0, 0.0]));
    assert_eq!(
        root["rotation_xyzw"],
        serde_json::json!([0.0, 0.0, 0.0, 1.0])
    );
    // yourdfpy 0.0.60 FK of robots/r17/r17.urdf at this q (quaternion from scipy, w ≥ 0),
    // printed to 12 decimals.
    let head = &links["radar_head"];
    let t: Vec<f64> = head["translation_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let q: Vec<f64> = head["rotation_xyzw"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want_t = [0.187419416415, 0.174133003755, 1.086569024261];
    let want_q = [
        0.021639197910,
        -0.576504892234,
        0.502159340944,
        0.644212581875,
    ];
    for (a, b) in t.iter().zip(want_t).chain(q.iter().zip(want_q)) {
        assert!((a - b).abs() < 2e-12, "{t:?} {q:?}");
    }
    // Every rotation is a unit quaternion with w >= 0.
    for (name, l) in links {
        let q: Vec<f64> = l["rotation_xyzw"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let n: f64 = q.iter().map(|v| v * v).sum();
        assert!((n - 1.0).abs() < 1e-12 && q[3] >= 0.0, "{name}: {q:?}");
    }
}

#[test]
fn fk_table_is_readable() {
    let out = twin()
        .current_dir(repo())
        .args(["robot", "fk", "--joints", "0,0,0,0,0,0"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    // HOME: the head 1.237 m above the base (0.355 + 2 x 0.375 + 0.042 + 0.09).
    assert!(
        text.contains("base_link") && text.contains("head_roll"),
        "{text}"
    );
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("radar_head"))
        .unwrap();
    assert!(
        line.contains("-0.135000") && line.contains("1.237000"),
        "{line}"
    );
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo().join("robots/r17/r17.urdf")).unwrap();
    let limit = r#"<limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.0" effort="30.0"/>"#;
    assert_eq!(text.matches(limit).count(), 1);
    let bad = write(dir.path(), "no_limit.urdf", &text.replace(limit, ""));
    let out = twin()
        .args(["robot", "fk", "--urdf"])
        .arg(&bad)
        .args(["--joints", "0,0,0,0,0,0", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no_limit.urdf") && err.contains("elbow") && err.contains("limit"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    // Wrong number of joint values, a value that is not a number, a missing file.
    for (args, needle) in [
        (vec!["--joints", "0,0,0"], "6 actuated joints"),
        (vec!["--joints", "0,0,x,0,0,0"], "\"x\""),
        (
            vec!["--urdf", "/nonexistent.urdf", "--joints", "0,0,0,0,0,0"],
            "/nonexistent.urdf",
        ),
    ] {
        let out = twin()
            .current_dir(repo())
            .args(["robot", "fk"])
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn check_urdf_accepts_the_shipped_urdf() {
    let Some(check_urdf) = common::peers::program(
        "check_urdf",
        "`apt-get install -y liburdfdom-tools` (Debian/Ubuntu; `.ci/run` does it)",
    ) else {
        return;
    };
    let out = std::process::Command::new(check_urdf)
        .current_dir(repo())
        .arg("robots/r17/r17.urdf")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("Successfully Parsed XML") && text.contains("root Link: base_link"),
        "{text}"
    );
}
