//! Monte-Carlo studies: many runs of one scene with sensor and model settings varied, one
//! row of figures per run.
//!
//! # A study
//! `twin mc SCENE --runs N --vary KEY=V1,V2,.. --vary KEY=LO..HI --seed S --out DIR`.
//! Run i (0-based) of a study with seed S:
//!
//! * **Settings**: the `--vary` keys given as lists form a grid (their Cartesian product,
//!   the last key changing fastest, G points); run i takes grid point `i mod G`. A key given
//!   as `LO..HI` is drawn uniformly in [LO, HI) for each run from
//!   `named_rng(S, "mc-draw", i)`, one draw per such key in the order given.
//! * **Seed**: the run's scene seed is `named_rng(S, "mc-run", i).next_u64() >> 1` (63 bits,
//!   so it fits a signed 64-bit column); every generator of the run (radar noise, IMU,
//!   encoders, trigger jitter, link calibration, phase-centre error) derives from it.
//! * **Scene**: the scene text with the run's settings set ([`keys::override_scene`]), run
//!   through [`sim_physics::execute_planned_on`] with the chosen rig; nothing is written per run.
//!
//! A run's row therefore depends on (scene, S, i, the `--vary` list) only: not on the
//! thread count, the shard, or which runs came before. The one exception is `wall_s`, the
//! run's wall time, which is measured; comparisons of studies leave it out.
//!
//! # The row
//! `run, seed`, one column per varied key (its value, in the key's unit), `status` ("ok" or
//! "error"), `error` (the reason, for a failed run), then the figures:
//!
//! | column | meaning |
//! |---|---|
//! | `pose_error_rms_m`, `pose_error_max_m` | estimated − true phase-centre mid-point: RMS of its length over the pulses, and its largest length (m) |
//! | `tracking_error_rms_m`, `tracking_error_max_m` | true − planned mid-point, the same (m) |
//! | `peak_gain_db_mean`, `peak_gain_db_min` | per object `20 log10 |I(x*)/I_ref(x*_ref)|` against the ideal-rig, noise-free image of the unvaried scene (computed once per study): the mean over objects and the worst (dB; negative is a loss) |
//! | `pslr_db_max`, `islr_db_max` | the worst (highest) PSLR and ISLR over objects and image axes (dB) |
//! | `width_3db_x_m`, `_y_m`, `_z_m` | 3 dB width along world x, y, z, mean over objects (m; empty for an axis the image lacks) |
//! | `position_error_rms_m`, `position_error_max_m` | distance from each object's peak to its reference, RMS and largest over objects (m) |
//! | `resolved_pairs`, `pairs` | neighbouring pairs resolved, and listed |
//! | `entropy_nats`, `contrast` | image entropy (nats) and contrast |
//! | `peak_gain_db.NAME`, `position_error_m.NAME` | the same two figures for each object NAME of the scene, in the metrics' order (dB, m) |
//! | `wall_s` | the run's wall time (s; not deterministic) |
//!
//! Metrics are as [`radar_model::metrics`] defines them. A run that fails (a bad value,
//! a twin that went non-finite, even a panic) is a row with `status = error` and its
//! reason: the study goes on.
//!
//! # Files in DIR
//! `study.json` (what the study is: scene path and a hash of its text, seed, runs, the
//! `--vary` list, rig, shard), `results.csv` (a row appended and flushed as each run
//! finishes; sorted by run when the study ends), `results.parquet` (rewritten, sorted by
//! run, after each finished run), and at the end `summary.json` and `plot_<metric>.png`
//! ([`summary`]).
//!
//! `--resume` reads `results.csv` (cutting off a half-written last line) and runs only the
//! runs that have no row (a failed run has its row and is not retried: delete the row to
//! retry it); it refuses a folder of another study or shard (scene text, seed, runs,
//! `--vary`, rig, shard); on a new folder it starts the study (so a requeued cluster task
//! can always pass it). `--shard I/N` runs the runs with `i mod N = I`; `twin mc merge`
//! joins shards into one table identical to an unsharded study's.
//!
//! # Cost
//! A study plans once and images the gain reference once ([`Study::prepare`]); each run
//! then costs one acquisition (the twin's sensors, estimator and echo synthesis), one image
//! and its metrics, in one rayon task (the inner parallel loops share the pool). The
//! twin's arm is open loop, so its simulation depends only on the arm, its drives, the
//! physics rate and the plan ([`sim_physics::ArmInput`]): runs that agree on those (every
//! run of a study varying sensor or estimator settings) share one simulation
//! ([`sim_physics::ArmCache`]), and runs sharing one start together so that few
//! recordings are alive at once. Rows do not depend on it. Nothing is written per run but
//! its row.

pub mod keys;
mod spec;
mod study;
pub mod summary;
pub mod table;

pub use spec::{FIGURES, McError, PER_OBJECT, Vary, schema};
pub use study::{
    Prepared, Study, StudyFile, StudyOptions, StudyReport, merge, parse_shard, reference_image,
    run_study,
};
