//! What a study varies and measures: the `--vary` settings, the table's columns, the errors.

use crate::keys;
use crate::table::{Kind, Schema, TableError};
use sim_core::{RunError, SceneError};
use std::path::PathBuf;

/// Why a study could not run (a failed *run* is a row, not an error).
#[derive(Debug, thiserror::Error)]
pub enum McError {
    /// The scene file is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A `--vary` argument is malformed or names an unknown key.
    #[error("--vary {arg}: {reason}")]
    Vary {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        reason: String,
    },
    /// Another bad argument (`--runs`, `--shard`).
    #[error("{0}")]
    Args(String),
    /// The unvaried scene cannot be planned, or imaged by the ideal rig (the gain
    /// reference).
    #[error("reference image of the scene: {0}")]
    Reference(#[from] RunError),
    /// The output folder holds something else.
    #[error("{path}: {reason}")]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Reading or writing a table failed.
    #[error(transparent)]
    Table(#[from] TableError),
    /// Writing the summary or a plot failed.
    #[error("{path}: {reason}")]
    Output {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

impl McError {
    /// True if the error is bad input (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            McError::Scene(_)
                | McError::Vary { .. }
                | McError::Args(_)
                | McError::Folder { .. }
                | McError::Reference(RunError::Scene(_))
        )
    }
}

/// How one key varies.
#[derive(Debug, Clone, PartialEq)]
pub enum Vary {
    /// A list of values: one grid axis.
    Grid {
        /// The key.
        key: String,
        /// The values (key's unit).
        values: Vec<f64>,
    },
    /// A uniform draw in [lo, hi) per run.
    Range {
        /// The key.
        key: String,
        /// Lower bound (key's unit).
        lo: f64,
        /// Upper bound (key's unit).
        hi: f64,
    },
}

impl Vary {
    /// The key.
    pub fn key(&self) -> &str {
        match self {
            Vary::Grid { key, .. } | Vary::Range { key, .. } => key,
        }
    }

    /// Parse `KEY=V1,V2,..` or `KEY=LO..HI`.
    pub fn parse(arg: &str) -> Result<Self, McError> {
        let bad = |reason: String| McError::Vary {
            arg: arg.to_string(),
            reason,
        };
        let (key, vals) = arg
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=V1,V2,.. or KEY=LO..HI".into()))?;
        let key = key.trim().to_string();
        if keys::find_key(&key).is_none() {
            return Err(bad(format!(
                "{key:?} is not a setting a study can vary (see `twin mc SCENE --list-keys`)"
            )));
        }
        let num = |s: &str| -> Result<f64, McError> {
            let v: f64 = s
                .trim()
                .parse()
                .map_err(|e| bad(format!("{:?}: {e}", s.trim())))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(format!("{v} is not a finite number")))
            }
        };
        if let Some((lo, hi)) = vals.split_once("..") {
            let (lo, hi) = (num(lo)?, num(hi)?);
            if hi <= lo {
                return Err(bad(format!("the range {lo}..{hi} is empty")));
            }
            Ok(Vary::Range { key, lo, hi })
        } else {
            let values = vals.split(',').map(num).collect::<Result<Vec<_>, _>>()?;
            Ok(Vary::Grid { key, values })
        }
    }
}

/// The figure columns of a row, after `run, seed`, the settings, `status, error`.
pub const FIGURES: [(&str, Kind); 17] = [
    ("pose_error_rms_m", Kind::Float),
    ("pose_error_max_m", Kind::Float),
    ("tracking_error_rms_m", Kind::Float),
    ("tracking_error_max_m", Kind::Float),
    ("peak_gain_db_mean", Kind::Float),
    ("peak_gain_db_min", Kind::Float),
    ("pslr_db_max", Kind::Float),
    ("islr_db_max", Kind::Float),
    ("width_3db_x_m", Kind::Float),
    ("width_3db_y_m", Kind::Float),
    ("width_3db_z_m", Kind::Float),
    ("position_error_rms_m", Kind::Float),
    ("position_error_max_m", Kind::Float),
    ("resolved_pairs", Kind::Int),
    ("pairs", Kind::Int),
    ("entropy_nats", Kind::Float),
    ("contrast", Kind::Float),
];

/// The per-object columns, after [`FIGURES`], for each object in order: its peak gain
/// against the reference (dB) and its peak's position error (m).
pub const PER_OBJECT: [&str; 2] = ["peak_gain_db", "position_error_m"];

/// The columns of a study varying `keys`, whose metrics look at `objects`.
pub fn schema(keys: &[String], objects: &[String]) -> Schema {
    let mut columns: Vec<(String, Kind)> =
        vec![("run".into(), Kind::Int), ("seed".into(), Kind::Int)];
    columns.extend(keys.iter().map(|k| (k.clone(), Kind::Float)));
    columns.push(("status".into(), Kind::Text));
    columns.push(("error".into(), Kind::Text));
    columns.extend(FIGURES.iter().map(|(n, k)| ((*n).to_string(), *k)));
    for o in objects {
        columns.extend(PER_OBJECT.iter().map(|c| (format!("{c}.{o}"), Kind::Float)));
    }
    columns.push(("wall_s".into(), Kind::Float));
    Schema { columns }
}

pub(crate) fn vary_arg(v: &Vary) -> String {
    match v {
        Vary::Grid { key, values } => format!(
            "{key}={}",
            values
                .iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(",")
        ),
        Vary::Range { key, lo, hi } => format!("{key}={lo:?}..{hi:?}"),
    }
}
