//! An output folder (`--out DIR`): checked before any work, and owned file by file.
//!
//! [`OutputDir::prepare`] creates the folder (or checks that it is one) and proves that a file
//! can be created in it, so that a path through a file, a read-only folder or a full quota is
//! reported at once instead of after the computation. While the command runs, every file it
//! writes into the folder (through [`write_atomic`](super::write_atomic), which records it) is
//! listed; [`OutputDir::finish`] then updates the folder's manifest `.geardyn-manifest.json`.
//!
//! The manifest lists, per command (`run`, `sweep`, `paper`, …), the files that command wrote
//! on its last run into the folder. When a command runs again into the same folder, the files
//! its previous run wrote and this run did not (the plots of an earlier `run --plots`, say) are
//! removed. Files that no manifest entry lists — a user's notes, another program's output — are
//! never touched, nor files that another command's entry lists.
//!
//! A command that fails before [`OutputDir::finish`] leaves the manifest as it was, and removes
//! the folder again if it created it and nothing was written into it.

use super::atomic::{begin_recording, end_recording};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::io;
use std::path::{Component, Path, PathBuf};

/// File name of the manifest inside an output folder.
pub const MANIFEST: &str = ".geardyn-manifest.json";

/// Why an output folder cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{what}: {source}")]
pub struct OutputDirError {
    /// What failed, e.g. "cannot create a file in it".
    pub what: &'static str,
    /// The operating system's reason.
    pub source: io::Error,
}

/// `.geardyn-manifest.json`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// What the file is.
    #[serde(default)]
    pub about: String,
    /// Per command, what its last run into this folder wrote.
    #[serde(default)]
    pub commands: BTreeMap<String, CommandFiles>,
}

/// The files one command wrote.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CommandFiles {
    /// geardyn version that wrote them.
    pub geardyn_version: String,
    /// Paths relative to the folder, sorted.
    pub files: Vec<String>,
}

const ABOUT: &str =
    "Written by geardyn: the files each command wrote into this folder on its last \
run. A command's next run here replaces them or removes those it no longer writes; files not \
listed are never touched.";

/// An output folder being written by one command; see the [module docs](self).
#[derive(Debug)]
pub struct OutputDir {
    path: PathBuf,
    canonical: PathBuf,
    command: String,
    created: bool,
    finished: bool,
}

impl OutputDir {
    /// Creates `path` if missing (with its parents), checks that it is a folder and that a file
    /// can be created in it, and starts recording the files written into it for `command`.
    ///
    /// # Errors
    /// [`OutputDirError`] with the operating system's reason.
    pub fn prepare(path: &Path, command: &str) -> Result<Self, OutputDirError> {
        let fail = |what| move |source| OutputDirError { what, source };
        let created = !path.exists();
        if !created && !path.is_dir() {
            // Listing it gives the operating system's own reason ("Not a directory").
            let source = std::fs::read_dir(path)
                .err()
                .unwrap_or_else(|| io::ErrorKind::NotADirectory.into());
            return Err(OutputDirError {
                what: "exists and is not a folder",
                source,
            });
        }
        std::fs::create_dir_all(path).map_err(fail("cannot create the folder"))?;
        let probe = tempfile::Builder::new()
            .prefix(".geardyn-probe-")
            .tempfile_in(path);
        if let Err(e) = probe {
            if created {
                let _ = std::fs::remove_dir(path);
            }
            return Err(fail("cannot create a file in it")(e));
        }
        drop(probe);
        let canonical = path
            .canonicalize()
            .map_err(fail("cannot resolve the folder's path"))?;
        begin_recording(&canonical);
        Ok(Self {
            path: path.to_path_buf(),
            canonical,
            command: command.to_string(),
            created,
            finished: false,
        })
    }

    /// The folder as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `path` joined to the folder.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.path.join(name)
    }

    /// Ends the command's writing: removes the files its previous run wrote and this one did
    /// not (unless another command lists them), and writes the manifest. Returns the removed
    /// files, relative to the folder.
    ///
    /// # Errors
    /// The manifest cannot be written or a stale file cannot be removed.
    pub fn finish(mut self) -> io::Result<Vec<PathBuf>> {
        self.finished = true;
        let written = end_recording(&self.canonical);
        let manifest_path = self.path.join(MANIFEST);
        let mut manifest = read_manifest(&manifest_path);
        let previous = manifest.commands.remove(&self.command).unwrap_or_default();
        for other in manifest.commands.values_mut() {
            other.files.retain(|f| !written.contains(Path::new(f)));
        }
        let others: BTreeSet<&str> = manifest
            .commands
            .values()
            .flat_map(|c| c.files.iter().map(String::as_str))
            .collect();
        let mut removed = Vec::new();
        for f in &previous.files {
            let rel = Path::new(f);
            if written.contains(rel) || others.contains(f.as_str()) || !is_plain_relative(rel) {
                continue;
            }
            match std::fs::remove_file(self.path.join(rel)) {
                Ok(()) => removed.push(rel.to_path_buf()),
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => return Err(e),
            }
        }
        manifest.about = ABOUT.to_string();
        manifest.commands.insert(
            self.command.clone(),
            CommandFiles {
                geardyn_version: env!("CARGO_PKG_VERSION").to_string(),
                files: written
                    .iter()
                    .filter(|p| p.as_os_str() != MANIFEST)
                    .map(|p| p.to_string_lossy().into_owned())
                    .collect(),
            },
        );
        let text = serde_json::to_string_pretty(&manifest).expect("manifest serialises") + "\n";
        super::write_bytes_atomic(&manifest_path, text.as_bytes())?;
        Ok(removed)
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.finished {
            end_recording(&self.canonical);
            if self.created {
                // Only succeeds if nothing was written into it.
                let _ = std::fs::remove_dir(&self.path);
            }
        }
    }
}

/// The manifest in `path`, or an empty one if it is missing or unreadable (then nothing is
/// removed: only files a manifest lists are ever removed).
pub fn read_manifest(path: &Path) -> Manifest {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

/// A path inside the folder: relative, without `..`, so a manifest cannot name files elsewhere.
fn is_plain_relative(p: &Path) -> bool {
    !p.as_os_str().is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::write_bytes_atomic;

    fn names(dir: &Path) -> BTreeSet<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    }

    #[test]
    fn a_rerun_removes_its_own_stale_files_and_nothing_else() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        let out = OutputDir::prepare(&dir, "run").unwrap();
        write_bytes_atomic(&out.join("a.csv"), b"1").unwrap();
        write_bytes_atomic(&out.join("plot.png"), b"2").unwrap();
        assert!(out.finish().unwrap().is_empty());
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        // Another command's file is not the run's to remove.
        let other = OutputDir::prepare(&dir, "stiffness").unwrap();
        write_bytes_atomic(&other.join("stiffness.csv"), b"k").unwrap();
        other.finish().unwrap();

        let out = OutputDir::prepare(&dir, "run").unwrap();
        write_bytes_atomic(&out.join("a.csv"), b"3").unwrap();
        let removed = out.finish().unwrap();
        assert_eq!(removed, vec![PathBuf::from("plot.png")]);
        let expected: BTreeSet<String> = ["a.csv", "notes.txt", "stiffness.csv", MANIFEST]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(names(&dir), expected);
        let m = read_manifest(&dir.join(MANIFEST));
        assert_eq!(m.commands["run"].files, vec!["a.csv"]);
        assert_eq!(m.commands["stiffness"].files, vec!["stiffness.csv"]);
    }

    #[test]
    fn a_manifest_cannot_remove_files_outside_the_folder() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(root.path().join("precious"), "x").unwrap();
        let m = Manifest {
            about: String::new(),
            commands: [(
                "run".to_string(),
                CommandFiles {
                    geardyn_version: "0".into(),
                    files: vec!["../precious".into(), "/etc/hostname".into()],
                },
            )]
            .into(),
        };
        std::fs::write(dir.join(MANIFEST), serde_json::to_string(&m).unwrap()).unwrap();
        OutputDir::prepare(&dir, "run").unwrap().finish().unwrap();
        assert!(root.path().join("precious").exists());
    }

    #[test]
    fn an_unfinished_command_removes_the_empty_folder_it_created() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("new");
        drop(OutputDir::prepare(&dir, "merge").unwrap());
        assert!(!dir.exists());
        // A folder that was there stays.
        std::fs::create_dir(&dir).unwrap();
        drop(OutputDir::prepare(&dir, "merge").unwrap());
        assert!(dir.exists());
    }

    #[test]
    fn a_path_through_a_file_is_refused() {
        let root = tempfile::tempdir().unwrap();
        let file = root.path().join("f");
        std::fs::write(&file, "x").unwrap();
        let e = OutputDir::prepare(&file, "run").unwrap_err();
        assert!(e.to_string().contains("not a folder"), "{e}");
        let e = OutputDir::prepare(&file.join("sub"), "run").unwrap_err();
        assert!(e.to_string().contains("cannot create the folder"), "{e}");
    }
}
