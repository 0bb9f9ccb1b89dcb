//! A study: its runs, their rows, shards, resume and merge.

use crate::keys::{self, KeyError};
use crate::spec::{FIGURES, McError, PER_OBJECT, Vary, schema, vary_arg};
use crate::summary;
use crate::table::{self, Cell, Kind, Schema, TableError};
use radar_model::metrics::{self, MetricsInput};
use rand_core::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim_core::{
    FormedImage, IdealRig, Progress, RobotPlan, RunError, Scene, SceneError, acquire,
    form_scene_image, image_grids, metric_objects, metrics_config, named_rng, plan_scene,
    plan_scene_with_robot, pretty,
};
use sim_physics::{ArmCache, ArmInput, RigKind, SimOptions, execute_planned_on};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// What a study is: everything a row depends on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyFile {
    /// Format version of this file.
    pub version: u32,
    /// The scene file as given.
    pub scene: String,
    /// FNV-1a 64 hash of the scene text (hex), so a resumed or merged study is the same.
    pub scene_fnv1a: String,
    /// Study seed S.
    pub seed: u64,
    /// Runs in the whole study (all shards).
    pub runs: usize,
    /// The `--vary` arguments, in order.
    pub vary: Vec<String>,
    /// The rig ("auto", "twin", "ideal").
    pub rig: String,
    /// This folder's shard [I, N] ([0, 1] unsharded).
    pub shard: [usize; 2],
    /// The objects the metrics look at, in order: each has its own columns
    /// (`peak_gain_db.NAME`, `position_error_m.NAME`).
    #[serde(default)]
    pub objects: Vec<String>,
}

impl StudyFile {
    /// The same study, whatever the shard and however the scene file was named (the
    /// text's hash decides).
    fn same_study(&self, o: &StudyFile) -> bool {
        let norm = |f: &StudyFile| StudyFile {
            shard: [0, 1],
            scene: String::new(),
            ..f.clone()
        };
        norm(self) == norm(o)
    }

    /// The same study and shard (what `--resume` requires).
    fn same_shard(&self, o: &StudyFile) -> bool {
        self.same_study(o) && self.shard == o.shard
    }
}

fn fnv1a_hex(text: &str) -> String {
    let h = text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!("{h:016x}")
}

fn rig_name(r: RigKind) -> &'static str {
    r.name()
}

/// Options of [`run_study`].
#[derive(Clone)]
pub struct StudyOptions<'a> {
    /// The scene file.
    pub scene: PathBuf,
    /// Runs in the whole study; default: the grid size (1 without a grid).
    pub runs: Option<usize>,
    /// `--vary` arguments.
    pub vary: Vec<String>,
    /// Study seed S (default: the scene's seed).
    pub seed: Option<u64>,
    /// The rig.
    pub rig: RigKind,
    /// Run only shard I of N.
    pub shard: Option<(usize, usize)>,
    /// Output folder.
    pub out: PathBuf,
    /// Continue a study in `out`.
    pub resume: bool,
    /// Where progress goes ("runs", display only).
    pub progress: &'a dyn Progress,
}

/// What a finished study (or shard) reports.
#[derive(Debug, Clone)]
pub struct StudyReport {
    /// The folder.
    pub out: PathBuf,
    /// Rows in the table now.
    pub rows: usize,
    /// Runs done by this call.
    pub ran: usize,
    /// Of all rows, how many failed.
    pub failed: usize,
    /// Runs of this folder's shard (of the whole study, for a merge) that have no row.
    pub missing: usize,
    /// Arm simulations shared by more than one run of this call (twin rig).
    pub shared_arms: usize,
}

/// A study ready to run.
#[derive(Debug)]
pub struct Study {
    /// The scene file.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// The scene as loaded.
    pub scene: Scene,
    /// The varied keys.
    pub vary: Vec<Vary>,
    /// Study seed.
    pub seed: u64,
    /// Runs in the whole study.
    pub runs: usize,
    /// The rig.
    pub rig: RigKind,
    /// The objects the metrics look at (names, in the metrics' order).
    pub objects: Vec<String>,
}

impl Study {
    /// Load the scene and check the arguments.
    pub fn new(
        path: &Path,
        vary: &[String],
        runs: Option<usize>,
        seed: Option<u64>,
        rig: RigKind,
    ) -> Result<Self, McError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: path.to_path_buf(),
            line_col: None,
            key: None,
            reason: format!("cannot read the scene file: {e}"),
        })?;
        let scene = Scene::parse(path, &text)?;
        if scene.channels().len() > 1 {
            return Err(scene
                .error(
                    "radar.polarisations",
                    "a study varies one channel: set polarisation = \"VV\" (or the channel to study)",
                )
                .into());
        }
        let vary: Vec<Vary> = vary
            .iter()
            .map(|a| Vary::parse(a))
            .collect::<Result<_, _>>()?;
        for (i, v) in vary.iter().enumerate() {
            if vary[..i].iter().any(|w| w.key() == v.key()) {
                return Err(McError::Vary {
                    arg: v.key().to_string(),
                    reason: "the key is varied twice".into(),
                });
            }
        }
        // Every value must make a valid scene on its own: bad input stops the study here
        // (exit code 2) instead of failing run after run.
        for v in &vary {
            let values = match v {
                Vary::Grid { values, .. } => values.clone(),
                Vary::Range { lo, hi, .. } => vec![*lo, *hi],
            };
            for x in values {
                keys::override_scene(path, &text, &[(v.key().to_string(), x)]).map_err(|e| {
                    McError::Vary {
                        arg: vary_arg(v),
                        reason: e.to_string(),
                    }
                })?;
            }
        }
        let grid: usize = vary
            .iter()
            .map(|v| match v {
                Vary::Grid { values, .. } => values.len(),
                Vary::Range { .. } => 1,
            })
            .product();
        let runs = runs.unwrap_or(grid);
        if runs == 0 {
            return Err(McError::Args("--runs must be at least 1".into()));
        }
        // No varied key changes the plan or the objects (keys::tests), so the columns are
        // the unvaried scene's.
        let plan = plan_scene(&scene)?;
        let objects = metric_objects(&scene, &plan)
            .into_iter()
            .map(|o| o.name)
            .collect();
        Ok(Self {
            objects,
            path: path.to_path_buf(),
            seed: seed.unwrap_or_else(|| scene.seed()),
            text,
            scene,
            vary,
            runs,
            rig,
        })
    }

    /// The study file of shard `shard` of this study.
    pub fn file(&self, shard: [usize; 2]) -> StudyFile {
        StudyFile {
            version: 1,
            scene: self.path.display().to_string(),
            scene_fnv1a: fnv1a_hex(&self.text),
            seed: self.seed,
            runs: self.runs,
            vary: self.vary.iter().map(vary_arg).collect(),
            rig: rig_name(self.rig).into(),
            shard,
            objects: self.objects.clone(),
        }
    }

    /// The settings of run i: (key, value) in `--vary` order.
    pub fn settings(&self, i: usize) -> Vec<(String, f64)> {
        let mut rng = named_rng(self.seed, "mc-draw", i as u64);
        // Grid index: the last grid key changes fastest.
        let sizes: Vec<usize> = self
            .vary
            .iter()
            .map(|v| match v {
                Vary::Grid { values, .. } => values.len(),
                Vary::Range { .. } => 1,
            })
            .collect();
        let g: usize = sizes.iter().product();
        let mut rest = i % g.max(1);
        let mut idx = vec![0usize; sizes.len()];
        for k in (0..sizes.len()).rev() {
            idx[k] = rest % sizes[k];
            rest /= sizes[k];
        }
        self.vary
            .iter()
            .zip(&idx)
            .map(|(v, &j)| match v {
                Vary::Grid { key, values } => (key.clone(), values[j]),
                Vary::Range { key, lo, hi } => {
                    // 53 random bits → [0, 1).
                    let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                    (key.clone(), lo + (hi - lo) * u)
                }
            })
            .collect()
    }

    /// The scene seed of run i.
    pub fn run_seed(&self, i: usize) -> u64 {
        named_rng(self.seed, "mc-run", i as u64).next_u64() >> 1
    }

    /// The table's columns.
    pub fn schema(&self) -> Schema {
        schema(
            &self
                .vary
                .iter()
                .map(|v| v.key().to_string())
                .collect::<Vec<_>>(),
            &self.objects,
        )
    }

    /// What the runs `pending` share, made once: the plan, the robot's check of it (no
    /// varied key changes either), the gain reference (the unvaried scene through the
    /// ideal rig, without noise) and, for the twin, the arm recordings that more than one
    /// of them needs ([`ArmCache`]: a study varying only sensor and estimator settings
    /// simulates the arm once).
    pub fn prepare(&self, pending: &[usize]) -> Result<Prepared, McError> {
        let (plan, robot) = plan_scene_with_robot(&self.scene)?;
        let (arm_cache, order) = match (&robot, self.rig) {
            (Some(rp), RigKind::Auto | RigKind::Twin) => {
                let (cache, groups) =
                    ArmCache::for_runs_grouped(self.arm_inputs(rp, &plan, pending));
                // Runs that share an arm one after another: few recordings alive at once.
                let mut order: Vec<(Option<usize>, usize)> =
                    groups.into_iter().zip(pending.iter().copied()).collect();
                order.sort_unstable();
                (
                    Some(Arc::new(cache)),
                    order.into_iter().map(|(_, i)| i).collect(),
                )
            }
            _ => (None, pending.to_vec()),
        };
        Ok(Prepared {
            reference: reference_image(&self.scene, &plan)?,
            plan,
            robot,
            arm_cache,
            order,
        })
    }

    /// The arm inputs of runs `pending` under the twin, where they can be made (a run
    /// whose settings fail reports that in its own row).
    fn arm_inputs<'a>(
        &'a self,
        rp: &'a RobotPlan,
        plan: &'a planner::Plan,
        pending: &'a [usize],
    ) -> impl Iterator<Item = Option<ArmInput>> + 'a {
        pending.iter().map(move |&i| {
            let scene = keys::override_scene(&self.path, &self.text, &self.settings(i)).ok()?;
            let spec = sim_physics::TwinSpec::for_scene(&rp.robot, &scene).ok()?;
            sim_physics::arm_input(rp, &spec, self.run_seed(i), plan).ok()
        })
    }

    /// Run i: its row (never an error: a failure is a row with its reason).
    pub fn run(&self, i: usize, prepared: &Prepared) -> Vec<Cell> {
        let t0 = std::time::Instant::now();
        let settings = self.settings(i);
        let seed = self.run_seed(i);
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            self.figures(&settings, seed, prepared)
        }));
        let figures = match result {
            Ok(r) => r,
            Err(p) => Err(format!(
                "the run panicked: {}",
                p.downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_default()
            )),
        };
        let mut row = vec![Cell::Int(Some(i as i64)), Cell::Int(Some(seed as i64))];
        row.extend(settings.iter().map(|(_, v)| Cell::Float(Some(*v))));
        match figures {
            Ok(f) => {
                row.push(Cell::Text("ok".into()));
                row.push(Cell::Text(String::new()));
                row.extend(f);
            }
            Err(e) => {
                row.push(Cell::Text("error".into()));
                row.push(Cell::Text(e));
                row.extend(FIGURES.iter().map(|(_, k)| match k {
                    Kind::Int => Cell::Int(None),
                    _ => Cell::Float(None),
                }));
                row.extend((0..PER_OBJECT.len() * self.objects.len()).map(|_| Cell::Float(None)));
            }
        }
        row.push(Cell::Float(Some(t0.elapsed().as_secs_f64())));
        row
    }

    fn figures(
        &self,
        settings: &[(String, f64)],
        seed: u64,
        prepared: &Prepared,
    ) -> Result<Vec<Cell>, String> {
        let scene = keys::override_scene(&self.path, &self.text, settings)
            .map_err(|e: KeyError| e.to_string())?;
        let reference = &prepared.reference;
        let p = execute_planned_on(
            &scene,
            prepared.plan.clone(),
            prepared.robot.clone(),
            &SimOptions {
                seed: Some(seed),
                rig: self.rig,
                arm_cache: prepared.arm_cache.as_ref(),
                ..SimOptions::default()
            },
        )
        .map_err(|e| e.to_string())?;
        let m = metrics::evaluate_with(
            &MetricsInput::complex(&p.formed.image, &p.formed.complex),
            Some(&MetricsInput::complex(&reference.image, &reference.complex)),
            &p.objects,
            &metrics_config(&p.plan),
        )
        .map_err(|e| format!("image metrics failed: {e}"))?;
        let f = |v: Option<f64>| Cell::Float(v.filter(|x| x.is_finite()));
        let (pose_max, track_max) = match &p.acq.truth {
            Some(t) => (
                p.acq
                    .pulses
                    .iter()
                    .zip(t)
                    .map(|(m, t)| (m.p_WMid() - t.p_WMid()).norm())
                    .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v)))),
                t.iter()
                    .zip(&p.plan.pulse_list)
                    .map(|(t, q)| (t.p_WMid() - q.p_WH).norm())
                    .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v)))),
            ),
            None => (None, None),
        };
        let objs = &m.objects;
        let gains: Vec<f64> = objs.iter().filter_map(|o| o.peak_gain_db).collect();
        let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        let max = |v: &[f64]| v.iter().copied().reduce(f64::max);
        let min = |v: &[f64]| v.iter().copied().reduce(f64::min);
        let cut_vals = |g: fn(&radar_model::metrics::CutMetrics) -> Option<f64>| -> Vec<f64> {
            objs.iter()
                .flat_map(|o| o.cuts.values().filter_map(g))
                .collect()
        };
        let width = |axis: &str| -> Option<f64> {
            let v: Vec<f64> = objs
                .iter()
                .filter_map(|o| o.cuts.get(axis).and_then(|c| c.width_3db_m))
                .collect();
            mean(&v)
        };
        let pos: Vec<f64> = objs.iter().filter_map(|o| o.position_error_m).collect();
        let rms = |v: &[f64]| {
            (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
        };
        let mut cells = vec![
            f(p.pose.pose_error.as_ref().map(|e| e.rms_3d_m)),
            f(pose_max),
            f(p.pose.tracking_error.as_ref().map(|e| e.rms_3d_m)),
            f(track_max),
            f(mean(&gains)),
            f(min(&gains)),
            f(max(&cut_vals(|c| c.pslr_db))),
            f(max(&cut_vals(|c| c.islr_db))),
            f(width("x")),
            f(width("y")),
            f(width("z")),
            f(rms(&pos)),
            f(max(&pos)),
            Cell::Int(Some(m.pairs.iter().filter(|q| q.resolved).count() as i64)),
            Cell::Int(Some(m.pairs.len() as i64)),
            f(Some(m.entropy)),
            f(Some(m.contrast)),
        ];
        for name in &self.objects {
            let o = objs.iter().find(|o| &o.name == name);
            cells.push(f(o.and_then(|o| o.peak_gain_db)));
            cells.push(f(o.and_then(|o| o.position_error_m)));
        }
        Ok(cells)
    }
}

/// What the runs of a study share ([`Study::prepare`]).
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The gain reference image.
    pub reference: FormedImage,
    /// The plan.
    pub plan: planner::Plan,
    /// The robot's check of the plan.
    pub robot: Option<RobotPlan>,
    /// Arm recordings shared by the runs (twin rig).
    pub arm_cache: Option<Arc<ArmCache>>,
    /// The pending runs in the order to start them: runs that share an arm together.
    pub order: Vec<usize>,
}

/// The ideal-rig, noise-free image of a scene planned as `plan`: the reference of the
/// peak gains.
pub fn reference_image(scene: &Scene, plan: &planner::Plan) -> Result<FormedImage, RunError> {
    let mut rig = IdealRig::for_scene(scene, plan, 0)?;
    rig.radar.noise = None;
    let acq = acquire(&mut rig, plan, &|_, _| {})?;
    let (grid, _) = image_grids(scene, plan)?;
    form_scene_image(scene, &acq, plan, &grid, &|_| {})
}

/// Parse `I/N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), McError> {
    let bad = || McError::Args(format!("--shard takes I/N with 0 <= I < N, got {s:?}"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

fn run_index(row: &[Cell]) -> Option<usize> {
    match row.first() {
        Some(Cell::Int(Some(i))) if *i >= 0 => Some(*i as usize),
        _ => None,
    }
}

fn read_study_file(dir: &Path) -> Result<Option<StudyFile>, McError> {
    let p = dir.join("study.json");
    match std::fs::read_to_string(&p) {
        Ok(t) => serde_json::from_str(&t)
            .map(Some)
            .map_err(|e| McError::Folder {
                path: p,
                reason: format!("not a study file: {e}"),
            }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(McError::Folder {
            path: p,
            reason: e.to_string(),
        }),
    }
}

/// Where finished rows go as they come.
struct Sink {
    csv: std::fs::File,
    rows: Vec<Vec<Cell>>,
    first_error: Option<McError>,
}

/// Run a study (or one shard of it) into `opts.out`.
pub fn run_study(opts: &StudyOptions<'_>) -> Result<StudyReport, McError> {
    let study = Study::new(&opts.scene, &opts.vary, opts.runs, opts.seed, opts.rig)?;
    let (si, sn) = opts.shard.unwrap_or((0, 1));
    let file = study.file([si, sn]);
    let dir = &opts.out;
    let schema = study.schema();
    let csv_path = dir.join("results.csv");
    let folder = |reason: String| McError::Folder {
        path: dir.clone(),
        reason,
    };
    let mut rows: Vec<Vec<Cell>> = Vec::new();
    match read_study_file(dir)? {
        Some(existing) if opts.resume => {
            if !existing.same_shard(&file) {
                return Err(folder(format!(
                    "holds a different study (study.json: {}); resume with the same scene, --seed, --runs, --vary, --rig and --shard",
                    pretty(&existing)
                )));
            }
            if let Some((r, len)) = table::read_csv(&csv_path, &schema)? {
                rows = r;
                // Cut off a half-written last row.
                let f = std::fs::OpenOptions::new()
                    .write(true)
                    .open(&csv_path)
                    .map_err(|source| TableError::Io {
                        path: csv_path.clone(),
                        source,
                    })?;
                f.set_len(len).map_err(|source| TableError::Io {
                    path: csv_path.clone(),
                    source,
                })?;
            }
        }
        Some(_) => {
            return Err(folder(
                "already holds a study: add --resume to continue it, or choose another --out"
                    .into(),
            ));
        }
        None => {
            if dir.exists()
                && std::fs::read_dir(dir)
                    .map(|mut d| d.next().is_some())
                    .unwrap_or(true)
            {
                return Err(folder(
                    "exists and is not a study folder (no study.json); refusing to write into it"
                        .into(),
                ));
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| folder(e.to_string()))?;
    let sf = dir.join("study.json");
    std::fs::write(&sf, pretty(&file)).map_err(|e| McError::Output {
        path: sf,
        reason: e.to_string(),
    })?;
    if rows.is_empty() {
        table::write_csv(&csv_path, &schema, &[])?;
    }
    let done: std::collections::BTreeSet<usize> =
        rows.iter().filter_map(|r| run_index(r)).collect();
    let pending: Vec<usize> = (0..study.runs)
        .filter(|i| i % sn == si && !done.contains(i))
        .collect();
    let prepared = study.prepare(&pending)?;
    let shared_arms = prepared.arm_cache.as_ref().map_or(0, |c| c.len());
    let csv = std::fs::OpenOptions::new()
        .append(true)
        .open(&csv_path)
        .map_err(|source| TableError::Io {
            path: csv_path.clone(),
            source,
        })?;
    let sink = Mutex::new(Sink {
        csv,
        rows,
        first_error: None,
    });
    let parquet_path = dir.join("results.parquet");
    let (total, done) = (pending.len() as u64, std::sync::atomic::AtomicU64::new(0));
    prepared.order.par_iter().with_max_len(1).for_each(|&i| {
        let row = study.run(i, &prepared);
        if let Ok(mut s) = sink.lock() {
            let line = format!("{}\n", schema.line(&row));
            let r = s
                .csv
                .write_all(line.as_bytes())
                .and_then(|()| s.csv.flush())
                .map_err(|source| {
                    McError::Table(TableError::Io {
                        path: csv_path.clone(),
                        source,
                    })
                });
            s.rows.push(row);
            s.rows.sort_by_key(|r| run_index(r));
            let r = r.and_then(|()| {
                table::write_parquet(&parquet_path, &schema, &s.rows).map_err(McError::from)
            });
            if let Err(e) = r
                && s.first_error.is_none()
            {
                s.first_error = Some(e);
            }
        }
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        opts.progress.update("runs", d, total);
    });
    opts.progress.finish("runs");
    let sink = sink
        .into_inner()
        .map_err(|_| McError::Args("a run thread panicked while writing".into()))?;
    if let Some(e) = sink.first_error {
        return Err(e);
    }
    let mut rows = sink.rows;
    rows.sort_by_key(|r| run_index(r));
    finish(dir, &schema, &rows, &study.vary)?;
    let in_shard = (0..study.runs).filter(|i| i % sn == si).count();
    Ok(StudyReport {
        out: dir.clone(),
        rows: rows.len(),
        ran: pending.len(),
        failed: count_failed(&schema, &rows),
        missing: in_shard.saturating_sub(rows.len()),
        shared_arms,
    })
}

fn count_failed(schema: &Schema, rows: &[Vec<Cell>]) -> usize {
    let s = schema.index("status").unwrap_or(0);
    rows.iter()
        .filter(|r| !matches!(r.get(s), Some(Cell::Text(t)) if t == "ok"))
        .count()
}

/// Write the sorted table, the summary and the plots.
fn finish(dir: &Path, schema: &Schema, rows: &[Vec<Cell>], vary: &[Vary]) -> Result<(), McError> {
    table::write_csv(&dir.join("results.csv"), schema, rows)?;
    table::write_parquet(&dir.join("results.parquet"), schema, rows)?;
    summary::write(dir, schema, rows, vary)
}

/// Join the tables of the shards in `dirs` into `out` (which must not hold a study):
/// one table sorted by run, the summary and the plots. Every folder must hold the same
/// study; a run found in two folders must have the same row there (`wall_s` aside).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<StudyReport, McError> {
    let mut study: Option<StudyFile> = None;
    let mut rows: std::collections::BTreeMap<usize, Vec<Cell>> = Default::default();
    let mut schema_vary: Option<(Schema, Vec<Vary>)> = None;
    for d in dirs {
        let f = read_study_file(d)?.ok_or_else(|| McError::Folder {
            path: d.clone(),
            reason: "no study.json: not a study folder".into(),
        })?;
        if let Some(s) = &study
            && !s.same_study(&f)
        {
            return Err(McError::Folder {
                path: d.clone(),
                reason: format!(
                    "holds another study than {} (scene, seed, runs, --vary or rig differ)",
                    dirs[0].display()
                ),
            });
        }
        if schema_vary.is_none() {
            let vary: Vec<Vary> = f
                .vary
                .iter()
                .map(|a| Vary::parse(a))
                .collect::<Result<_, _>>()?;
            let keys: Vec<String> = vary.iter().map(|v| v.key().to_string()).collect();
            schema_vary = Some((schema(&keys, &f.objects), vary));
        }
        let Some((sch, _)) = &schema_vary else {
            continue;
        };
        let csv = d.join("results.csv");
        let (r, _) = table::read_csv(&csv, sch)?.unwrap_or_default();
        let wall = sch.index("wall_s");
        for row in r {
            let Some(i) = run_index(&row) else { continue };
            if let Some(old) = rows.get(&i) {
                let strip = |x: &[Cell]| -> Vec<Cell> {
                    x.iter()
                        .enumerate()
                        .filter(|(k, _)| Some(*k) != wall)
                        .map(|(_, c)| c.clone())
                        .collect()
                };
                if strip(old) != strip(&row) {
                    return Err(McError::Folder {
                        path: csv.clone(),
                        reason: format!("run {i} differs from its row in another folder"),
                    });
                }
                continue;
            }
            rows.insert(i, row);
        }
        study.get_or_insert(f);
    }
    let (Some(f), Some((sch, vary))) = (study, schema_vary) else {
        return Err(McError::Args(
            "twin mc merge needs at least one folder".into(),
        ));
    };
    if read_study_file(out)?.is_some() {
        return Err(McError::Folder {
            path: out.to_path_buf(),
            reason: "already holds a study; merge into a new folder".into(),
        });
    }
    std::fs::create_dir_all(out).map_err(|e| McError::Folder {
        path: out.to_path_buf(),
        reason: e.to_string(),
    })?;
    let merged = StudyFile {
        shard: [0, 1],
        ..f.clone()
    };
    let sf = out.join("study.json");
    std::fs::write(&sf, pretty(&merged)).map_err(|e| McError::Output {
        path: sf,
        reason: e.to_string(),
    })?;
    let rows: Vec<Vec<Cell>> = rows.into_values().collect();
    finish(out, &sch, &rows, &vary)?;
    Ok(StudyReport {
        out: out.to_path_buf(),
        rows: rows.len(),
        ran: 0,
        failed: count_failed(&sch, &rows),
        missing: f.runs.saturating_sub(rows.len()),
        shared_arms: 0,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn vary_arguments_parse_as_grids_and_ranges() {
        assert_eq!(
            Vary::parse("twin.payload_kg=0,0.5,1").unwrap(),
            Vary::Grid {
                key: "twin.payload_kg".into(),
                values: vec![0.0, 0.5, 1.0]
            }
        );
        assert_eq!(
            Vary::parse("twin.trigger_jitter_s=0..1e-4").unwrap(),
            Vary::Range {
                key: "twin.trigger_jitter_s".into(),
                lo: 0.0,
                hi: 1e-4
            }
        );
        for bad in [
            "twin.payload_kg",
            "nope=1",
            "twin.payload_kg=1..1",
            "twin.payload_kg=a",
            "twin.payload_kg=nan",
        ] {
            assert!(Vary::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn shards_parse_and_refuse_nonsense() {
        assert_eq!(parse_shard("2/5").unwrap(), (2, 5));
        for bad in ["5/5", "1/0", "1", "a/b"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn settings_walk_the_grid_last_key_fastest_and_draw_ranges_in_bounds() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.toml");
        std::fs::write(&p, include_str!("../../../scenes/suitcase.toml")).unwrap();
        let vary: Vec<String> = [
            "twin.payload_kg=0,1",
            "sensors.encoders.noise_counts=0,1,2",
            "twin.trigger_jitter_s=1e-5..2e-5",
        ]
        .map(String::from)
        .to_vec();
        let s = Study::new(&p, &vary, None, Some(9), RigKind::Ideal).unwrap();
        assert_eq!(s.runs, 6, "default --runs: the grid size");
        let v: Vec<Vec<(String, f64)>> = (0..7).map(|i| s.settings(i)).collect();
        let pair = |i: usize| (v[i][0].1, v[i][1].1);
        assert_eq!(
            (0..6).map(pair).collect::<Vec<_>>(),
            vec![(0., 0.), (0., 1.), (0., 2.), (1., 0.), (1., 1.), (1., 2.)]
        );
        assert_eq!(pair(6), pair(0), "run G starts the grid again");
        for r in &v {
            assert!((1e-5..2e-5).contains(&r[2].1));
        }
        assert_ne!(v[0][2].1, v[6][2].1, "each run its own draw");
        // A study built again from the same inputs draws the same settings (the draws come
        // from the seed and the run index, not from state).
        let again = Study::new(&p, &vary, None, Some(9), RigKind::Ideal).unwrap();
        assert_eq!(again.settings(3), v[3]);
        let other = Study::new(&p, &vary, None, Some(10), RigKind::Ideal).unwrap();
        assert_ne!(
            other.settings(3)[2].1,
            v[3][2].1,
            "another seed, other draws"
        );
        assert_ne!(s.run_seed(0), s.run_seed(1));
        assert!(s.run_seed(0) < 1 << 63);
    }
}
