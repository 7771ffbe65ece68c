//! Output files, safely: an output is never the same file as an input or as another
//! output, and several outputs of one command are written all or nothing.
//!
//! * [`check_distinct`] compares file identity (device and inode on Unix; resolved paths
//!   for files that do not exist yet), not the strings given.
//! * [`Outputs`] stages every output first — each into a temporary file created
//!   exclusively, with an unpredictable name, in the target's own directory — and only
//!   when all are complete [`Outputs::commit`] moves them into place. On any error the
//!   temporaries are removed and no target is touched.
//! * Targets that are not regular files (`-` for stdout, FIFOs, character devices such
//!   as `/dev/null`) are written in place, never replaced by a rename.
//! * Every temporary in existence is listed in a registry; on SIGINT/SIGTERM
//!   ([`remove_temporaries`], called by the signal thread of `main`) they are removed
//!   before the process ends, so an interrupted command leaves nothing behind.

use std::fs;
use std::io::{self, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use tempfile::NamedTempFile;

use super::cli_error::CliError;

/// Paths of the temporaries created and not yet renamed into place. Created and
/// registered, and renamed and unregistered, under the lock, so the signal thread never
/// misses a temporary nor removes a file already renamed over its target.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary output file still in existence, and keeps the registry locked
/// so that no rename can follow: for the signal thread, which then ends the process.
#[cfg_attr(not(unix), allow(dead_code))]
pub fn remove_temporaries() {
    let guard = live();
    for p in guard.iter() {
        // Already gone (dropped on an error path): nothing to do.
        let _ = fs::remove_file(p);
    }
    std::mem::forget(guard);
}

/// What a path names, for comparing files.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Identity {
    /// An existing regular file (Unix: device and inode).
    #[allow(dead_code)]
    File(u64, u64),
    /// A file that does not exist yet (or, off Unix, any file): its resolved path.
    Path(PathBuf),
}

/// The directory a file is in (`.` for a bare name).
fn dir_of(p: &Path) -> &Path {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The identity of `p`, or `None` when writing to it cannot destroy a stored file
/// (`-`, devices, FIFOs) or it cannot be resolved (the write or read will then fail with
/// its own message).
fn identity(p: &Path) -> Option<Identity> {
    if p.as_os_str() == "-" {
        return None;
    }
    match fs::metadata(p) {
        Ok(m) if m.is_file() => file_identity(p, &m),
        Ok(_) => None,
        Err(_) => {
            let name = p.file_name()?;
            fs::canonicalize(dir_of(p))
                .ok()
                .map(|d| Identity::Path(d.join(name)))
        }
    }
}

#[cfg(unix)]
fn file_identity(_p: &Path, m: &fs::Metadata) -> Option<Identity> {
    use std::os::unix::fs::MetadataExt;
    Some(Identity::File(m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn file_identity(p: &Path, _m: &fs::Metadata) -> Option<Identity> {
    fs::canonicalize(p).ok().map(Identity::Path)
}

/// Refuses (bad input, exit 2) an output that is the same file as one of the inputs or
/// as an earlier output. Each entry is (how the command line named it, path).
pub fn check_distinct(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<(), CliError> {
    let inputs: Vec<_> = inputs
        .iter()
        .map(|(what, p)| (what, p, identity(p)))
        .collect();
    let mut seen: Vec<(&str, &Path, Identity)> = Vec::new();
    for (what, p) in outputs {
        let Some(id) = identity(p) else { continue };
        if let Some((iw, ip, _)) = inputs.iter().find(|(_, _, i)| i.as_ref() == Some(&id)) {
            return Err(CliError::usage(format!(
                "{what} {} is the same file as {iw} {}: writing it would destroy the input; \
                 choose another output path",
                p.display(),
                ip.display()
            )));
        }
        if let Some((ow, op, _)) = seen.iter().find(|(_, _, i)| *i == id) {
            return Err(CliError::usage(format!(
                "{what} {} is the same file as {ow} {}: give each output its own path",
                p.display(),
                op.display()
            )));
        }
        seen.push((what, p, id));
    }
    Ok(())
}

/// Refuses (exit 2) an output whose directory does not exist, before a long computation
/// would find it out ([`Outputs::stage`] checks it again when writing).
pub fn check_directory(what: &str, target: &Path) -> Result<(), CliError> {
    let dir = dir_of(target);
    if target.as_os_str() == "-" || dir.is_dir() {
        return Ok(());
    }
    Err(CliError::usage(format!(
        "cannot write {what} {}: directory {} does not exist",
        target.display(),
        dir.display()
    )))
}

/// Where a staged output goes.
#[derive(Debug)]
enum Dest {
    /// Standard output.
    Stdout,
    /// A non-regular file (FIFO, device): copied into in place.
    InPlace(PathBuf),
    /// A regular file (existing or new): the temporary file is renamed over it.
    Replace(PathBuf),
}

/// A staged output's content.
#[derive(Debug)]
enum Held {
    /// For a rename into place: the temporary keeps its name until then.
    Named(NamedTempFile),
    /// For stdout or an in-place target: the temporary's name is already removed (the
    /// open file stays readable), so a process killed while copying it out (SIGPIPE on a
    /// closed stdout) leaves nothing behind.
    Unnamed(fs::File),
}

#[derive(Debug)]
struct Staged {
    dest: Dest,
    shown: String,
    tmp: Held,
}

/// Outputs of one command, staged and then committed together.
#[derive(Debug, Default)]
pub struct Outputs {
    staged: Vec<Staged>,
}

impl Outputs {
    /// No outputs yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stages an output for `target` (`-` is stdout): `fill` writes the whole content to
    /// the temporary file (through its path or as a writer). `suffix` ends the temporary
    /// name (e.g. `.png`, for writers that go by the extension). Nothing is written to
    /// `target` before [`Outputs::commit`].
    pub fn stage<F>(&mut self, target: &Path, suffix: &str, fill: F) -> Result<(), CliError>
    where
        F: FnOnce(&mut NamedTempFile) -> Result<(), CliError>,
    {
        let shown = target.display().to_string();
        let cannot = |e: io::Error| CliError::usage(format!("cannot write {shown}: {e}"));
        let (dest, existing) = if target.as_os_str() == "-" {
            (Dest::Stdout, None)
        } else {
            match fs::metadata(target) {
                Ok(m) if !m.is_file() => (Dest::InPlace(target.to_path_buf()), None),
                // Resolve symbolic links: replace the file they point to, not the link.
                Ok(m) => (
                    Dest::Replace(fs::canonicalize(target).map_err(cannot)?),
                    Some(m),
                ),
                Err(_) => (Dest::Replace(target.to_path_buf()), None),
            }
        };
        let dir = match &dest {
            Dest::Replace(p) => dir_of(p).to_path_buf(),
            _ => std::env::temp_dir(),
        };
        if !dir.is_dir() {
            return Err(CliError::usage(format!(
                "cannot write {shown}: directory {} does not exist",
                dir.display()
            )));
        }
        let stem = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let prefix = format!(".{stem}.");
        let mut b = tempfile::Builder::new();
        b.prefix(&prefix).suffix(suffix);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // Like a newly created file (0666 less the umask), not tempfile's 0600.
            b.permissions(fs::Permissions::from_mode(0o666));
        }
        let mut tmp = {
            let mut registry = live();
            let tmp = b.tempfile_in(&dir).map_err(cannot)?;
            registry.push(tmp.path().to_path_buf());
            tmp
        };
        if let Some(m) = existing {
            // A replaced file keeps its permissions.
            tmp.as_file()
                .set_permissions(m.permissions())
                .map_err(cannot)?;
        }
        fill(&mut tmp)?;
        tmp.flush().map_err(cannot)?;
        tmp.as_file().sync_all().map_err(cannot)?;
        let tmp = if matches!(dest, Dest::Replace(_)) {
            Held::Named(tmp)
        } else {
            let mut registry = live();
            let path = tmp.path().to_path_buf();
            // `into_file` removes the name and keeps the open file.
            let file = tmp.into_file();
            registry.retain(|q| *q != path);
            Held::Unnamed(file)
        };
        self.staged.push(Staged { dest, shown, tmp });
        Ok(())
    }

    /// Stages `text` followed by a newline.
    pub fn stage_text(&mut self, target: &Path, text: &str) -> Result<(), CliError> {
        let shown = target.display().to_string();
        self.stage(target, "", |f| {
            writeln!(f, "{text}").map_err(|e| CliError::usage(format!("cannot write {shown}: {e}")))
        })
    }

    /// Stages pretty JSON.
    pub fn stage_json(&mut self, target: &Path, value: &serde_json::Value) -> Result<(), CliError> {
        let text = serde_json::to_string_pretty(value)
            .map_err(|e| CliError::internal(format!("JSON encoding failed: {e}")))?;
        self.stage_text(target, &text)
    }

    /// Writes every staged output: first the in-place ones (stdout, FIFOs, devices), then
    /// the renames of the regular files, so an in-place failure leaves every regular
    /// target untouched.
    pub fn commit(self) -> Result<(), CliError> {
        let (in_place, replace): (Vec<Staged>, Vec<Staged>) = self
            .staged
            .into_iter()
            .partition(|s| !matches!(s.dest, Dest::Replace(_)));
        for s in in_place {
            let shown = s.shown.clone();
            let cannot = |e: io::Error| CliError::usage(format!("cannot write {shown}: {e}"));
            let mut file = match s.tmp {
                Held::Unnamed(f) => f,
                Held::Named(t) => t.into_file(),
            };
            file.rewind().map_err(cannot)?;
            match &s.dest {
                Dest::Stdout => {
                    let mut out = io::stdout().lock();
                    io::copy(&mut file, &mut out).map_err(cannot)?;
                    out.flush().map_err(cannot)?;
                }
                Dest::InPlace(p) => {
                    let mut out = fs::OpenOptions::new().write(true).open(p).map_err(cannot)?;
                    io::copy(&mut file, &mut out).map_err(cannot)?;
                    out.flush().map_err(cannot)?;
                }
                Dest::Replace(_) => unreachable!("partitioned above"),
            }
        }
        // The renames are quick: a signal waits for them (the registry lock), so the
        // regular targets are replaced all together or not at all.
        let mut registry = live();
        for s in replace {
            let Dest::Replace(p) = &s.dest else {
                unreachable!("partitioned above")
            };
            let Held::Named(tmp) = s.tmp else {
                unreachable!("a replaced target keeps its temporary's name")
            };
            let tmp_path = tmp.path().to_path_buf();
            tmp.persist(p)
                .map_err(|e| CliError::usage(format!("cannot write {}: {}", s.shown, e.error)))?;
            registry.retain(|q| *q != tmp_path);
        }
        Ok(())
    }
}
