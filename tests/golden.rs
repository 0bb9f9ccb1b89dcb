//! Contract: the numeric outputs of `twin run` and `twin mc` (every .npy and .json file, the
//! study table and summary) are bit-identical to the checked-in fingerprints in
//! `tests/golden/outputs.json`, per instruction set of the imager.
//!
//! The fingerprints were taken before the crates were restructured (issue 11), so that a
//! refactor that moves code keeps every bit, and re-taken on purpose when the default plan
//! became the time-optimal meander (issue 13). (The .npy files' headers
//! changed once, with the move to the `npyz` crate, from numpy's shape spelling `(4360, 64)`
//! to npyz's `(4360, 64, )`, the same Python tuple; their data bytes were checked identical
//! to the pre-restructure binary's with numpy before the fingerprints were re-taken.) `phase_centres.npy`
//! joined the run folders later (issue 12, replay and CPHD) as new keys only: every other
//! fingerprint stayed as it was. The modes (issue 13) added `angular_aperture_rad`,
//! `pivot_range_m` and `pointing` to every `plan.json` (only those files changed) and moved
//! `scenes/through_wall.toml` to sliding mode (its run re-taken); then `pointing.level` (the arc
//! modes) and `imaged_area_m` joined every `plan.json`, and no other file changed. The exact
//! cylinder series for links and box faces shadowed like every contribution (issue 16)
//! changed the suitcase cases only (the one scene with links); dielectric faces reflecting by
//! the oblique, lossy Fresnel coefficient of each polarisation and the shells' inner faces
//! then changed the suitcase and through-wall cases, as did the backprojection's
//! demodulation to the centre frequency; the AVX-512 set, which could
//! not be re-taken on the AVX2-only machine of that change, was dropped, to be taken again on
//! an AVX-512 machine (it then says there are no fingerprints for its instruction set). The
//! twin's default becoming the reduced solver on two-mass drive trains (issue 15) changed
//! the twin's run and study only (`suitcase-twin` but its plan and acquisition summary,
//! `suitcase-mc`'s rows and summary). A change that *means* to change outputs
//! (new physics, a new radar model) re-takes them on purpose:
//! `TWIN_BLESS=1 cargo test --release --test golden`, once natively and once
//! with `TWIN_SIMD=avx2` on an AVX-512 machine (the imager's AVX-512 and AVX2 paths differ
//! in the last bits; the CI machine takes the AVX2 one). PNGs and `run.rrd` are not
//! fingerprinted (fonts and recording ids); `wall_s`, the one measured column of a study, is
//! dropped before hashing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{ok, repo, twin};
use std::collections::BTreeMap;
use std::path::Path;

/// 64-bit FNV-1a: a fingerprint, not a defence against crafted collisions.
fn fnv1a(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Fingerprint every .npy and .json file of a run folder, keyed `case/file`.
fn run_files(case: &str, dir: &Path, out: &mut BTreeMap<String, String>) {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".npy") || n.ends_with(".json"))
        .collect();
    names.sort();
    assert!(names.len() >= 6, "{case}: too few outputs {names:?}");
    for n in names {
        let bytes = std::fs::read(dir.join(&n)).unwrap();
        out.insert(format!("{case}/{n}"), fnv1a(&bytes));
    }
}

/// The study table without its `wall_s` column, and the summary without its entry.
fn study_files(case: &str, dir: &Path, out: &mut BTreeMap<String, String>) {
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let wall = header.iter().position(|h| *h == "wall_s").unwrap();
    let keep = |l: &str| -> String {
        l.split(',')
            .enumerate()
            .filter(|(i, _)| *i != wall)
            .map(|(_, c)| c)
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut text = keep(&header.join(","));
    for l in lines {
        text.push('\n');
        text.push_str(&keep(l));
    }
    out.insert(format!("{case}/results.csv"), fnv1a(text.as_bytes()));
    let mut summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    strip_key(&mut summary, "wall_s");
    out.insert(
        format!("{case}/summary.json"),
        fnv1a(serde_json::to_string(&summary).unwrap().as_bytes()),
    );
    let study = std::fs::read(dir.join("study.json")).unwrap();
    out.insert(format!("{case}/study.json"), fnv1a(&study));
}

fn strip_key(v: &mut serde_json::Value, key: &str) {
    match v {
        serde_json::Value::Object(m) => {
            m.remove(key);
            m.values_mut().for_each(|x| strip_key(x, key));
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(|x| strip_key(x, key)),
        _ => {}
    }
}

/// `twin run` from the repository root, which must succeed.
fn run(scene: &Path, out: &Path, extra: &[&str]) {
    ok(&common::twin_run(scene, out, extra));
}

#[test]
fn outputs_match_their_fingerprints() {
    let root = repo();
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let suitcase = Path::new("scenes/suitcase.toml");
    let mut got = BTreeMap::new();

    run(suitcase, &t.join("ideal"), &["--rig", "ideal"]);
    run_files("suitcase-ideal", &t.join("ideal"), &mut got);
    run(
        suitcase,
        &t.join("twin"),
        &["--rig", "twin", "--seed", "11"],
    );
    run_files("suitcase-twin", &t.join("twin"), &mut got);
    run(Path::new("scenes/through_wall.toml"), &t.join("wall"), &[]);
    run_files("through-wall", &t.join("wall"), &mut got);
    // Range migration and two slices, from the suitcase with its imaging changed.
    let text = std::fs::read_to_string(root.join(suitcase)).unwrap();
    let rma = text
        .replace("algorithm = \"backprojection\"", "algorithm = \"rma\"")
        .replace("slice_offsets_m = [0.0]", "slice_offsets_m = [0.0, 0.02]");
    assert_ne!(rma, text, "the suitcase's [imaging] keys moved");
    let rma_scene = t.join("suitcase_rma.toml");
    std::fs::write(&rma_scene, rma).unwrap();
    run(&rma_scene, &t.join("rma"), &["--rig", "ideal"]);
    run_files("suitcase-rma", &t.join("rma"), &mut got);

    let o = twin()
        .current_dir(&root)
        .args(["mc"])
        .arg(suitcase)
        .args(["--runs", "4", "--seed", "5", "--quiet", "--out"])
        .arg(t.join("mc"))
        .args([
            "--vary",
            "sensors.imu.accel_noise_density_mps2_rthz=0.001,0.03",
            "--vary",
            "errors.phase_center_sigma_m=0,0.0005",
        ])
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .unwrap();
    ok(&o);
    study_files("suitcase-mc", &t.join("mc"), &mut got);

    let simd = radar_model::backprojection_simd();
    let path = root.join("tests/golden/outputs.json");
    let mut all: BTreeMap<String, BTreeMap<String, String>> = std::fs::read(&path)
        .ok()
        .map(|b| serde_json::from_slice(&b).unwrap())
        .unwrap_or_default();
    if std::env::var_os("TWIN_BLESS").is_some() {
        all.insert(simd.to_string(), got);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, serde_json::to_string_pretty(&all).unwrap() + "\n").unwrap();
        println!("blessed {} fingerprints for {simd}", all[simd].len());
        return;
    }
    let want = all.get(simd).unwrap_or_else(|| {
        panic!(
            "{}: no fingerprints for the imager's instruction set {simd:?} (known: {:?}); take \
             them with TWIN_BLESS=1 on a machine of that kind, or TWIN_SIMD=avx2 on an AVX-512 one",
            path.display(),
            all.keys().collect::<Vec<_>>()
        )
    });
    let differ: Vec<String> = want
        .keys()
        .chain(got.keys())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .filter(|k| want.get(*k) != got.get(*k))
        .map(|k| format!("{k}: want {:?} got {:?}", want.get(k), got.get(k)))
        .collect();
    assert!(
        differ.is_empty(),
        "outputs differ from {} ({simd}):\n{}",
        path.display(),
        differ.join("\n")
    );
}
