//! Contract: a recorded run replays through `--rig replay:DIR` to the same image bit for
//! bit, `twin export cphd` writes CPHD 1.0.1 that sarpy reads with the values of the run's
//! .npy files (its XML valid against the NGA schema sarkit ships), `--rig replay:FILE.cphd`
//! images it to the same image within the complex64 rounding of the SRP compensation, and
//! bad recordings are refused with exit code 2, the file and the reason, writing nothing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{ok, read_json as json, repo, twin};
use radar_model::Complex32;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// `twin run` of the suitcase on `rig` (`ideal`, `replay:PATH`, ...) into `out`.
fn run(out: &Path, rig: &str, scene: Option<&Path>) -> std::process::Output {
    let scene = scene.map_or_else(|| repo().join("scenes/suitcase.toml"), Path::to_path_buf);
    twin()
        .arg("run")
        .arg(scene)
        .args(["--rig", rig, "--quiet", "--no-rrd", "--out"])
        .arg(out)
        .output()
        .unwrap()
}

fn recorded(dir: &Path) -> PathBuf {
    let out = dir.join("recorded");
    ok(&run(&out, "ideal", None));
    out
}

fn replay(dir: &Path, from: &Path, name: &str) -> PathBuf {
    let out = dir.join(name);
    ok(&run(&out, &format!("replay:{}", from.display()), None));
    out
}

#[test]
fn a_replayed_run_folder_images_bit_for_bit_and_keeps_a_partial_state() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = recorded(tmp.path());
    let out = replay(tmp.path(), &rec, "replayed");
    // Same positions and echoes in the same order through the same imager: every array
    // is the same file, and the JSON differs only in the rig's name.
    for f in [
        "image.npy",
        "image.json",
        "echoes.npy",
        "positions.npy",
        "phase_centres.npy",
        "truth_positions.npy",
        "plan.json",
    ] {
        assert_eq!(
            std::fs::read(rec.join(f)).unwrap(),
            std::fs::read(out.join(f)).unwrap(),
            "{f}"
        );
    }
    let (mut a, b) = (
        json(&rec.join("acquisition.json")),
        json(&out.join("acquisition.json")),
    );
    assert_eq!(a["rig"], "ideal");
    a["rig"] = "replay".into();
    assert_eq!(a, b);
    let (mut a, b) = (
        json(&rec.join("metrics.json")),
        json(&out.join("metrics.json")),
    );
    a["rig"] = "replay".into();
    assert_eq!(a, b);

    // A partial acquisition (the first 1000 pulses, stopped by a fault) replays what is
    // there and keeps its state, through a run folder and through CPHD.
    let part = truncate(&rec, &tmp.path().join("partial"), 1000, "fault: watchdog");
    let out = replay(tmp.path(), &part, "partial-replayed");
    let cphd = tmp.path().join("partial.cphd");
    ok(&twin()
        .args(["export", "cphd"])
        .arg(&part)
        .arg("--out")
        .arg(&cphd)
        .output()
        .unwrap());
    let via_cphd = replay(tmp.path(), &cphd, "partial-cphd");
    for dir in [&out, &via_cphd] {
        let a = json(&dir.join("acquisition.json"));
        assert_eq!(a["pulses"], 1000, "{}", dir.display());
        assert_eq!(a["complete"], false);
        assert_eq!(a["stop_reason"], "fault: watchdog");
    }
    assert_ne!(
        std::fs::read(rec.join("image.npy")).unwrap(),
        std::fs::read(out.join("image.npy")).unwrap(),
        "a quarter of the pulses must give another image"
    );
}

/// Copy the first `n` pulses of run folder `from` into `to`, marked as stopped early.
fn truncate(from: &Path, to: &Path, n: usize, reason: &str) -> PathBuf {
    std::fs::create_dir_all(to).unwrap();
    std::fs::copy(from.join("plan.json"), to.join("plan.json")).unwrap();
    let cut_f64 = |f: &str, row: usize| {
        let (mut shape, v) = sim_core::npy::read::<f64>(&from.join(f)).unwrap();
        shape[0] = n;
        sim_core::npy::write(&to.join(f), &shape, &v[..n * row]).unwrap();
    };
    cut_f64("positions.npy", 3);
    cut_f64("truth_positions.npy", 3);
    cut_f64("phase_centres.npy", 6);
    let (shape, e) = sim_core::npy::read::<Complex32>(&from.join("echoes.npy")).unwrap();
    sim_core::npy::write(&to.join("echoes.npy"), &[n, shape[1]], &e[..n * shape[1]]).unwrap();
    let mut a = json(&from.join("acquisition.json"));
    a["pulses"] = n.into();
    let t: Vec<Value> = a["times_s"].as_array().unwrap()[..n].to_vec();
    a["times_s"] = t.into();
    a["complete"] = false.into();
    a["stop_reason"] = reason.into();
    std::fs::write(
        to.join("acquisition.json"),
        serde_json::to_string_pretty(&a).unwrap(),
    )
    .unwrap();
    to.to_path_buf()
}

/// The peer: sarpy opens the file, its PVPs and signal are compared with the run's files,
/// and its XML is validated against the CPHD 1.0.1 schema in sarkit. Prints a JSON report.
const SARPY_CHECK: &str = r#"
import json, os, sys, warnings
import numpy as np
warnings.simplefilter("ignore")  # sarpy's CPHD reader is marked deprecated in favour of sarkit
from sarpy.io.phase_history import open as open_ph
import sarkit.cphd
from lxml import etree
cphd, run = sys.argv[1], sys.argv[2]
r = open_ph(cphd)
meta = r.cphd_meta
(ch,) = list(r.read_pvp_block())
p = r.read_pvp_array(ch)
s = r.read_signal_block()[ch]
acq = json.load(open(os.path.join(run, "acquisition.json")))
pc = np.load(os.path.join(run, "phase_centres.npy"))
pos = np.load(os.path.join(run, "positions.npy"))
echoes = np.load(os.path.join(run, "echoes.npy"))
plan = json.load(open(os.path.join(run, "plan.json")))
# Undo the SRP compensation (CPHD signal model, SGN = -1): raw = s exp(-j 2 pi f tau_SRP).
c = 299792458.0
tau = (np.linalg.norm(p["TxPos"] - p["SRPPos"], axis=1) + np.linalg.norm(p["RcvPos"] - p["SRPPos"], axis=1)) / c
f = p["SC0"][:, None] + np.arange(s.shape[1])[None, :] * p["SCSS"][:, None]
raw = s.astype(np.complex128) * np.exp(-2j * np.pi * f * tau[:, None])
xsd = os.path.join(os.path.dirname(sarkit.cphd.__file__), "schemas", "CPHD_schema_V1.0.1_2018_05_21.xsd")
schema = etree.XMLSchema(etree.parse(xsd))
valid = schema.validate(etree.fromstring(r.cphd_details.get_cphd_bytes()))
print(json.dumps({
    "version": r.cphd_version,
    "domain": meta.Global.DomainType, "sgn": int(meta.Global.SGN),
    "format": meta.Data.SignalArrayFormat, "shape": list(s.shape), "dtype": str(s.dtype),
    "tx_equal": bool(np.array_equal(p["TxPos"], pc[:, 0])),
    "rcv_equal": bool(np.array_equal(p["RcvPos"], pc[:, 1])),
    "mid_equal": bool(np.array_equal(0.5 * (p["TxPos"] + p["RcvPos"]), pos)),
    "time_equal": bool(np.array_equal(p["TxTime"], np.array(acq["times_s"]))),
    # RcvTime = TxTime + tau_SRP, rounded once at the magnitude of RcvTime.
    "rcv_time_ok": bool(np.all(np.abs(p["RcvTime"] - p["TxTime"] - tau) <= 2 * np.spacing(p["RcvTime"]))),
    "srp_equal": bool(np.all(p["SRPPos"] == np.array(plan["target_center_m"]))),
    "sc0_equal": bool(np.all(p["SC0"] == acq["start_frequency_hz"])),
    "scss_equal": bool(np.all(p["SCSS"] == acq["frequency_step_hz"])),
    "signal_ok": bool(np.all(p["SIGNAL"] == 1)),
    "echo_error": float(np.max(np.abs(raw - echoes) / np.maximum(np.abs(echoes), 1e-30))),
    "xsd_valid": bool(valid), "xsd_errors": [str(e) for e in schema.error_log][:5],
}))
"#;

#[test]
fn cphd_export_reads_in_sarpy_with_the_run_values_and_replays_to_the_same_image() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = recorded(tmp.path());
    let cphd = tmp.path().join("suitcase.cphd");
    let o = twin()
        .args(["export", "cphd"])
        .arg(&rec)
        .arg("--out")
        .arg(&cphd)
        .output()
        .unwrap();
    ok(&o);
    let a = json(&rec.join("acquisition.json"));
    let (pulses, samples) = (
        a["pulses"].as_u64().unwrap(),
        a["samples"].as_u64().unwrap(),
    );

    if let Some(peers) = common::peers::python(&["numpy", "sarpy", "sarkit", "lxml"]) {
        let out = std::process::Command::new(&peers.python)
            .args(["-c", SARPY_CHECK])
            .arg(&cphd)
            .arg(&rec)
            .output()
            .unwrap();
        ok(&out);
        let r: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(r["version"], "1.0.1");
        assert_eq!(
            (r["domain"].as_str(), r["sgn"].as_i64()),
            (Some("FX"), Some(-1))
        );
        assert_eq!(
            (r["format"].as_str(), r["dtype"].as_str()),
            (Some("CF8"), Some("complex64"))
        );
        assert_eq!(r["shape"], serde_json::json!([pulses, samples]));
        for k in [
            "tx_equal",
            "rcv_equal",
            "mid_equal",
            "time_equal",
            "rcv_time_ok",
            "srp_equal",
            "sc0_equal",
            "scss_equal",
            "signal_ok",
            "xsd_valid",
        ] {
            assert_eq!(r[k], true, "{k}: {r}");
        }
        // The file holds each echo sample rotated by the SRP phase and rounded to complex64
        // (relative error <= 2^-24 per component, so |e| <= 2^-24 sqrt(2) |s| ~ 8.4e-8 |s|);
        // the peer's rotation back is float64. Allow the bound, not more.
        let bound = 2f64.powi(-24) * 2f64.sqrt() * 1.01;
        let err = r["echo_error"].as_f64().unwrap();
        assert!(
            err <= bound,
            "echo error {err:e} above the complex64 bound {bound:e}"
        );
    }

    let out = replay(tmp.path(), &cphd, "from-cphd");
    let img = |d: &Path| sim_core::npy::read::<f32>(&d.join("image.npy")).unwrap();
    let ((sa, a), (sb, b)) = (img(&rec), img(&out));
    assert_eq!(sa, sb);
    // Not bit-identical: each sample went through two complex64 roundings (the rotation
    // to the SRP on export and back on import), |Δs| <= 2 · 2^-24 · sqrt(2) |s| ≈ 1.7e-7 |s|.
    // Backprojection is linear, so a voxel moves by at most 1.7e-7 of the image of |s|,
    // which at the strongest peak (coherent) is the peak itself; the weaker voxels, sums
    // of incoherent terms, are bounded by the same sum. 1e-6 of the peak leaves room for
    // the float32 accumulation of the imager.
    let peak = a.iter().copied().fold(0.0f32, f32::max);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst <= 1e-6 * peak,
        "image differs by {worst:e} of peak {peak:e}"
    );
    // The same peaks: their interpolated positions move by about the relative change of
    // the values times a voxel (1e-6 x 4.7 mm ~ 5 nm); allow 1 µm.
    let (m0, m1) = (
        json(&rec.join("metrics.json")),
        json(&out.join("metrics.json")),
    );
    let objects = |m: &Value| m["objects"].as_array().unwrap().clone();
    for (o0, o1) in objects(&m0).iter().zip(&objects(&m1)) {
        let p = |o: &Value| -> Vec<f64> {
            o["peak_m"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        };
        let d = p(o0)
            .iter()
            .zip(&p(o1))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(d <= 1e-6, "{}: peak moved {d:e} m", o0["name"]);
    }
    // CPHD keeps no truth: the replay says so.
    assert_eq!(json(&out.join("acquisition.json"))["knows_truth"], false);
}

/// `twin ARGS`: exit code 2, stderr naming `file` and `reason`, nothing at `out`.
fn refused(args: &[&str], out: &Path, file: &str, reason: &str) {
    let o = twin().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        err.contains(file) && err.contains(reason),
        "{args:?}: want {file:?} and {reason:?} in: {err}"
    );
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

#[test]
fn bad_recordings_exit_2_with_the_file_and_the_reason_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let rec = recorded(t);
    let scene = repo().join("scenes/suitcase.toml");
    let s = scene.to_str().unwrap();
    let out = t.join("out");
    let o = out.to_str().unwrap();
    let replay_of = |p: &Path| format!("replay:{}", p.display());
    let copy = |name: &str| {
        let d = t.join(name);
        std::fs::create_dir_all(&d).unwrap();
        for e in std::fs::read_dir(&rec).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), d.join(e.file_name())).unwrap();
        }
        d
    };

    // A missing file.
    let d = copy("missing");
    std::fs::remove_file(d.join("phase_centres.npy")).unwrap();
    refused(
        &["run", s, "--rig", &replay_of(&d), "--out", o],
        &out,
        "phase_centres.npy",
        "No such file",
    );
    refused(
        &["export", "cphd", d.to_str().unwrap(), "--out", o],
        &out,
        "phase_centres.npy",
        "No such file",
    );
    // Shapes that disagree: echoes of fewer pulses than acquisition.json says.
    let d = copy("shapes");
    let (shape, e) = sim_core::npy::read::<Complex32>(&d.join("echoes.npy")).unwrap();
    sim_core::npy::write(&d.join("echoes.npy"), &[10, shape[1]], &e[..10 * shape[1]]).unwrap();
    refused(
        &["run", s, "--rig", &replay_of(&d), "--out", o],
        &out,
        "echoes.npy",
        "echoes shape: [10, 64]",
    );
    // positions.npy of another run: not the mid-points of the phase centres.
    let d = copy("other-run");
    let (shape, mut p) = sim_core::npy::read::<f64>(&d.join("positions.npy")).unwrap();
    p[3] += 1e-3;
    sim_core::npy::write(&d.join("positions.npy"), &shape, &p).unwrap();
    refused(
        &["run", s, "--rig", &replay_of(&d), "--out", o],
        &out,
        "positions.npy",
        "pulse 1",
    );
    // The scene's radar is not the recording's.
    let other = t.join("other.toml");
    let text = std::fs::read_to_string(&scene).unwrap();
    let moved = text.replace("center_frequency_hz = 8.0e9", "center_frequency_hz = 7.0e9");
    assert_ne!(moved, text, "the suitcase's radar keys moved");
    std::fs::write(&other, moved).unwrap();
    refused(
        &[
            "run",
            other.to_str().unwrap(),
            "--rig",
            &replay_of(&rec),
            "--out",
            o,
        ],
        &out,
        "radar.center_frequency_hz",
        "the recording's radar has 8000000000 Hz",
    );

    // CPHD: truncated, garbage, and valid CPHD outside the supported subset.
    let cphd = t.join("good.cphd");
    ok(&twin()
        .args(["export", "cphd"])
        .arg(&rec)
        .arg("--out")
        .arg(&cphd)
        .output()
        .unwrap());
    let bytes = std::fs::read(&cphd).unwrap();
    let cut = t.join("truncated.cphd");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    refused(
        &["run", s, "--rig", &replay_of(&cut), "--out", o],
        &out,
        "truncated.cphd",
        "truncated",
    );
    let junk = t.join("garbage.cphd");
    std::fs::write(&junk, b"\x89PNG\r\n\x1a\n not a phase history").unwrap();
    refused(
        &["run", s, "--rig", &replay_of(&junk), "--out", o],
        &out,
        "garbage.cphd",
        "not a CPHD file",
    );
    let ci8 = t.join("ci8.cphd");
    let text = String::from_utf8_lossy(&bytes[..8192]).into_owned();
    let at = text.find("<SignalArrayFormat>CF8").unwrap() + "<SignalArrayFormat>".len();
    let mut edited = bytes.clone();
    edited[at..at + 3].copy_from_slice(b"CI8");
    std::fs::write(&ci8, &edited).unwrap();
    refused(
        &["run", s, "--rig", &replay_of(&ci8), "--out", o],
        &out,
        "Data/SignalArrayFormat",
        "\"CI8\"",
    );
    refused(
        &[
            "run",
            s,
            "--rig",
            &replay_of(&t.join("nowhere.cphd")),
            "--out",
            o,
        ],
        &out,
        "nowhere.cphd",
        "No such file",
    );
}
