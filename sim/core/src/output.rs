//! The output folder of a run, written whole or not at all.
//!
//! Files go to a hidden staging folder beside the destination; only when every file is
//! written does the staging folder replace the destination. A destination that exists and
//! was not made by twin (no [`MARKER`] file) is never replaced.

use std::path::{Path, PathBuf};

/// Marker file that identifies a folder written by `twin run`.
pub const MARKER: &str = ".twin-output";

/// Errors of the output folder.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The destination exists, is not empty and was not written by twin.
    #[error(
        "{path}: exists and was not written by twin (no {MARKER} file); refusing to replace it"
    )]
    NotOurs {
        /// The destination.
        path: PathBuf,
    },
    /// A file system operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Remove staging or set-aside folders of `name` left by twin processes that no longer
/// run (e.g. interrupted with Ctrl-C). Only where `/proc` tells which processes live.
fn remove_stale(parent: &Path, name: &str) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let pid = [".partial-", ".old-"].iter().find_map(|tag| {
            file.strip_prefix(&format!(".{name}{tag}"))
                .and_then(|p| p.parse::<u32>().ok())
        });
        if let Some(pid) = pid
            && pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
        {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// A staging folder that becomes the destination on [`Staging::commit`].
#[derive(Debug)]
pub struct Staging {
    dest: PathBuf,
    dir: PathBuf,
    committed: bool,
}

impl Staging {
    /// Check the destination and create the staging folder beside it.
    pub fn new(dest: &Path) -> Result<Self, OutputError> {
        if dest.exists() {
            let empty = std::fs::read_dir(dest).map_err(io(dest))?.next().is_none();
            if !empty && !dest.join(MARKER).exists() {
                return Err(OutputError::NotOurs {
                    path: dest.to_path_buf(),
                });
            }
        }
        let parent = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(io(&parent))?;
        let name = dest
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        remove_stale(&parent, &name);
        let dir = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(io(&dir))?;
        }
        std::fs::create_dir(&dir).map_err(io(&dir))?;
        Ok(Self {
            dest: dest.to_path_buf(),
            dir,
            committed: false,
        })
    }

    /// Path of a file inside the staging folder.
    pub fn path(&self, file: &str) -> PathBuf {
        self.dir.join(file)
    }

    /// The final destination.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Write a text file.
    pub fn write_text(&self, file: &str, text: &str) -> Result<(), OutputError> {
        let p = self.path(file);
        std::fs::write(&p, text).map_err(io(&p))
    }

    /// Replace the destination by the staging folder: the old folder is first moved
    /// aside, so at every instant either the old or the new outputs are in place.
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        self.write_text(MARKER, "written by twin run\n")?;
        let aside = self.dir.with_file_name(
            self.dir
                .file_name()
                .map(|n| n.to_string_lossy().replace(".partial-", ".old-"))
                .unwrap_or_default(),
        );
        let had_old = self.dest.exists();
        if had_old {
            std::fs::rename(&self.dest, &aside).map_err(io(&self.dest))?;
        }
        if let Err(e) = std::fs::rename(&self.dir, &self.dest) {
            if had_old {
                // Put the old outputs back; the error is the one reported.
                let _ = std::fs::rename(&aside, &self.dest);
            }
            return Err(io(&self.dest)(e));
        }
        self.committed = true;
        if had_old {
            std::fs::remove_dir_all(&aside).map_err(io(&aside))?;
        }
        Ok(self.dest.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: a failed run leaves nothing behind.
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_only_our_own_folders() {
        let root = tempfile::tempdir().unwrap();
        let dest = root.path().join("run");
        let s = Staging::new(&dest).unwrap();
        s.write_text("a.txt", "1").unwrap();
        s.commit().unwrap();
        assert!(dest.join("a.txt").exists());
        // A second run replaces it.
        let s = Staging::new(&dest).unwrap();
        s.write_text("b.txt", "2").unwrap();
        s.commit().unwrap();
        assert!(!dest.join("a.txt").exists() && dest.join("b.txt").exists());
        // A failed run leaves the old one and no staging folder.
        {
            let s = Staging::new(&dest).unwrap();
            s.write_text("c.txt", "3").unwrap();
        }
        assert!(dest.join("b.txt").exists());
        assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 1);
        // A staging folder of a dead process is cleaned up by the next run.
        let stale = root.path().join(".run.partial-999999999");
        std::fs::create_dir(&stale).unwrap();
        let s = Staging::new(&dest).unwrap();
        assert!(!stale.exists());
        drop(s);
        // Someone else's folder is refused.
        let theirs = root.path().join("theirs");
        std::fs::create_dir(&theirs).unwrap();
        std::fs::write(theirs.join("keep.txt"), "x").unwrap();
        assert!(matches!(
            Staging::new(&theirs),
            Err(OutputError::NotOurs { .. })
        ));
    }
}
