//! Files as a careful command-line tool handles them: inputs opened only if they are regular
//! files and read up to a stated size, outputs written to an unpredictable temporary file
//! (created exclusively, never through a link) that is renamed over the target only when it is
//! whole, and removed if the process is interrupted.

use crate::{Error, Result};
use std::io::{Read, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The largest scene file read (a million spheres take about 80 MB of TOML).
pub const MAX_SCENE_BYTES: u64 = 256 << 20;
/// The largest mesh file read (ten million triangles of OBJ text take about 600 MB).
pub const MAX_MESH_BYTES: u64 = 1 << 30;
/// The largest MTL file read (material libraries are kilobytes; this is far past any real one).
pub const MAX_MTL_BYTES: u64 = 64 << 20;
/// The largest image read by `compare` (a 16384x16384 RGB float EXR is about 3 GiB; such
/// images are refused rather than read).
pub const MAX_IMAGE_BYTES: u64 = 2 << 30;

fn what_kind(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

fn io_error(path: &Path, source: std::io::Error) -> Error {
    Error::Io {
        path: path.display().to_string(),
        source,
    }
}

fn refused(path: &Path, message: String) -> Error {
    Error::Output {
        path: path.display().to_string(),
        message,
    }
}

/// Reads the regular file at `path` (links followed), at most `cap` bytes: a FIFO, a device or
/// a folder is refused without being read (a FIFO is opened without waiting for a writer), and
/// so is a file larger than `cap`. `what` names the file in messages ("scene file").
pub fn read_regular(path: &Path, cap: u64, what: &str) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| io_error(path, e))?;
    if !meta.is_file() {
        return Err(refused(
            path,
            format!("the {what} is {}, not a regular file", what_kind(&meta)),
        ));
    }
    // O_NONBLOCK: should the file have been swapped for a FIFO since, opening does not wait.
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| io_error(path, e))?;
    let meta = file.metadata().map_err(|e| io_error(path, e))?;
    if !meta.is_file() {
        return Err(refused(
            path,
            format!("the {what} is {}, not a regular file", what_kind(&meta)),
        ));
    }
    let too_big = || {
        refused(
            path,
            format!("the {what} is larger than the limit of {} MiB", cap >> 20),
        )
    };
    if meta.len() > cap {
        return Err(too_big());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io_error(path, e))?;
    if bytes.len() as u64 > cap {
        return Err(too_big());
    }
    Ok(bytes)
}

/// Like [`read_regular`], as UTF-8 text; text in another encoding is refused with the line and
/// column of its first invalid byte.
pub fn read_text(path: &Path, cap: u64, what: &str) -> Result<String> {
    let bytes = read_regular(path, cap, what)?;
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
        let start = good.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let column = String::from_utf8_lossy(&good[start..]).chars().count() + 1;
        let hint =
            if e.as_bytes().starts_with(&[0xff, 0xfe]) || e.as_bytes().starts_with(&[0xfe, 0xff]) {
                " (it looks like UTF-16)"
            } else {
                ""
            };
        Error::Scene {
            origin: path.display().to_string(),
            line,
            column,
            message: format!("the {what} is not UTF-8 text{hint}; save it as UTF-8"),
        }
    })
}

/// Whether `output` names the file `input` is (links and `..` resolved): an output that would
/// replace its own input. False where either is not there (an output not there yet is not
/// an input that is).
pub fn same_file(input: &Path, output: &Path) -> bool {
    match (input.canonicalize(), output.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Temporary files not yet renamed into place: removed by [`remove_pending`] when the process
/// is interrupted.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes every temporary file of this process that is not yet in place (for a signal
/// handler: SIGINT, SIGTERM).
pub fn remove_pending() {
    if let Ok(list) = PENDING.lock() {
        for p in list.iter() {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// [`remove_pending`] where waiting is not possible (out of memory, maybe in the thread that
/// holds the list): skipped if the list is busy. Removing a path of fewer than 384 bytes
/// allocates nothing (std builds its C string on the stack).
pub(crate) fn remove_pending_now() {
    if let Ok(list) = PENDING.try_lock() {
        for p in list.iter() {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// An output file being prepared: created (as a temporary file beside `path`) before the work
/// starts, so that a path that cannot be written is reported before any time is spent, and put
/// in place by [`PendingFile::commit`].
pub struct PendingFile {
    path: PathBuf,
    tmp: Option<tempfile::NamedTempFile>,
}

impl PendingFile {
    /// Checks that `path` can be written and creates its temporary file: in the same folder,
    /// named `.NAME.PID.RANDOM.tmp`, created exclusively (a file, link or FIFO planted at that
    /// name is never opened). Temporary files of this name left by a process that no longer
    /// runs (killed with SIGKILL) and owned by this user are removed first.
    pub fn create(path: &Path) -> Result<PendingFile> {
        let name = path
            .file_name()
            .ok_or_else(|| refused(path, "the output path names no file".into()))?;
        let dir = output_dir(path)?;
        match std::fs::symlink_metadata(path) {
            Ok(meta) if meta.file_type().is_symlink() => {
                // Renaming replaces the link itself, never what it points to.
            }
            Ok(meta) if !meta.is_file() => {
                return Err(refused(
                    path,
                    format!(
                        "the output is {}; it would not be replaced",
                        what_kind(&meta)
                    ),
                ));
            }
            _ => {}
        }
        let prefix = format!(".{}.", name.to_string_lossy());
        remove_stale(&dir, &prefix);
        let tmp = tempfile::Builder::new()
            .prefix(&format!("{prefix}{}.", std::process::id()))
            .suffix(".tmp")
            .permissions(std::fs::Permissions::from_mode(0o666))
            .tempfile_in(&dir)
            .map_err(|e| {
                refused(
                    path,
                    format!("cannot create a file in {}: {e}", dir.display()),
                )
            })?;
        if let Ok(mut list) = PENDING.lock() {
            list.push(tmp.path().to_path_buf());
        }
        Ok(PendingFile {
            path: path.to_path_buf(),
            tmp: Some(tmp),
        })
    }

    /// The file this will become.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes `bytes`, flushes them to disk and renames the file over the target. A file
    /// replaced keeps its permission bits (and its owner and group where this user may set
    /// them).
    pub fn commit(mut self, bytes: &[u8]) -> Result<()> {
        let path = self.path.clone();
        let Some(mut tmp) = self.tmp.take() else {
            return Err(refused(&path, "already written".into()));
        };
        let result = (|| -> std::io::Result<()> {
            tmp.write_all(bytes)?;
            // The file replaced, not what a link there points to (the link is replaced too).
            if let Ok(old) = std::fs::symlink_metadata(&path)
                && old.is_file()
            {
                let f = tmp.as_file();
                let _ = std::os::unix::fs::fchown(f, Some(old.uid()), Some(old.gid()));
                f.set_permissions(std::fs::Permissions::from_mode(old.mode() & 0o7777))?;
            }
            tmp.as_file().sync_all()?;
            Ok(())
        })();
        let tmp_path = tmp.path().to_path_buf();
        let result = result.and_then(|()| tmp.persist(&path).map(|_| ()).map_err(|e| e.error));
        forget(&tmp_path);
        if result.is_ok()
            && let Ok(mut list) = WRITTEN.lock()
        {
            list.push(path.clone());
        }
        result.map_err(|e| io_error(&path, e))
    }
}

/// Output files this process has put in place, in order: what an interrupted batch keeps.
static WRITTEN: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The output files put in place so far by [`PendingFile::commit`] (an interrupt's message
/// names them: they are kept).
pub fn written() -> Vec<PathBuf> {
    WRITTEN.lock().map(|l| l.clone()).unwrap_or_default()
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        // Not committed: the temporary file goes (NamedTempFile removes it).
        if let Some(tmp) = self.tmp.take() {
            forget(tmp.path());
        }
    }
}

fn forget(tmp: &Path) {
    if let Ok(mut list) = PENDING.lock() {
        list.retain(|p| p != tmp);
    }
}

/// Removes `dir/PREFIX.PID.*.tmp` files whose process no longer runs, if this user owns them
/// and they are regular files (never links).
fn remove_stale(dir: &Path, prefix: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    // SAFETY: getuid has no preconditions.
    #[allow(unsafe_code)]
    let uid = unsafe { libc::getuid() };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(rest) = name
            .to_str()
            .and_then(|n| n.strip_prefix(prefix))
            .and_then(|r| r.strip_suffix(".tmp"))
        else {
            continue;
        };
        // PID.RANDOM exactly (the random part has no dots): `.a.png.5.PID.RANDOM.tmp` is
        // the temporary file of another output, `a.png.5`.
        let mut parts = rest.split('.');
        let (Some(pid), Some(_), None) = (parts.next(), parts.next(), parts.next()) else {
            continue;
        };
        let Ok(pid) = pid.parse::<u32>() else {
            continue;
        };
        // Without /proc nothing can be known to have ended.
        if pid == std::process::id()
            || !Path::new("/proc/self").exists()
            || Path::new(&format!("/proc/{pid}")).exists()
        {
            continue;
        }
        if let Ok(meta) = std::fs::symlink_metadata(e.path())
            && meta.is_file()
            && meta.uid() == uid
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// The folder an output file goes into, which must exist.
pub(crate) fn output_dir(path: &Path) -> Result<PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(refused(
            path,
            format!("the folder {} does not exist", dir.display()),
        ));
    }
    Ok(dir)
}

/// Writes `bytes` to `path` whole or not at all ([`PendingFile`]).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    PendingFile::create(path)?.commit(bytes)
}
