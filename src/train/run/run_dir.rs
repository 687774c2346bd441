//! The run directory: its lock, the snapshots' names and the temporaries a killed run left behind
//! (module docs of [`crate::train::run`]).

use super::*;

/// Where the snapshot of `step` goes, if that step keeps one.
pub(super) fn snapshot_path(out: &Path, cfg: &TrainConfig, step: u64) -> Option<PathBuf> {
    (cfg.train.keep_checkpoints && step % cfg.train.checkpoint_every == 0)
        .then(|| out.join("checkpoints").join(format!("step_{step}.safetensors")))
}

/// The snapshots in `out/checkpoints/` (`step_<N>.safetensors`), newest first.
fn snapshots_newest_first(out: &Path) -> Vec<(u64, PathBuf)> {
    let dir = out.join("checkpoints");
    let mut found: Vec<(u64, PathBuf)> = std::fs::read_dir(&dir)
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name();
            let step = name
                .to_str()?
                .strip_prefix("step_")?
                .strip_suffix(".safetensors")?;
            let step = step
                .bytes()
                .all(|b| b.is_ascii_digit())
                .then(|| step.parse().ok())??;
            Some((step, e.path()))
        })
        .collect();
    found.sort_by_key(|b| std::cmp::Reverse(b.0));
    found
}

/// The checkpoint a resume continues: `checkpoint.safetensors`, or, when that is missing or
/// cannot be used (killed while it was first written, a full disk, damage), the newest snapshot
/// in `checkpoints/` that can, with a message that says so.
pub(super) fn resumable_checkpoint(out: &Path) -> Result<(Checkpoint, Option<String>)> {
    let latest = out.join("checkpoint.safetensors");
    let why = match Checkpoint::read(&latest) {
        Ok(ck) => return Ok((ck, None)),
        Err(Error::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => Some(e),
    };
    for (step, snap) in snapshots_newest_first(out) {
        if let Ok(ck) = Checkpoint::read(&snap) {
            let what = match &why {
                None => "is missing".to_string(),
                Some(e) => format!("cannot be used ({e})"),
            };
            let msg = format!(
                "{} {what}; resuming from the newest complete snapshot, {} (step {step})",
                latest.display(),
                snap.display()
            );
            return Ok((ck, Some(msg)));
        }
    }
    Err(why.unwrap_or_else(|| {
        Error::RunDirectory(format!(
            "{}: nothing to resume (no checkpoint.safetensors and no complete snapshot in checkpoints/)",
            out.display()
        ))
    }))
}

/// Take the run directory's lock (module docs) and write our PID into it; the lock lasts as
/// long as the returned file is open. On a file system without locks the run goes on unlocked,
/// with the returned warning. A lock held under this very process's PID is tried again for up to
/// a second before it is refused: a run of this process that has just ended may still hold it
/// through a child that another thread forked meanwhile, which keeps a copy of the descriptor
/// until it execs.
pub(super) fn lock_run_dir(out: &Path) -> Result<(std::fs::File, Option<String>)> {
    let path = out.join(".lock");
    crate::io::atomic::check_regular_target(&path)?;
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    #[cfg(unix)]
    let warning = {
        use std::os::fd::AsRawFd;
        let ours = std::process::id().to_string();
        let mut tries = 0;
        // SAFETY: `flock` on a descriptor this function owns (open until `file` is dropped).
        let lock = || unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        loop {
            if lock() == 0 {
                break None;
            }
            match std::io::Error::last_os_error() {
                e if e.kind() == std::io::ErrorKind::WouldBlock => {
                    let holder = lock_holder(&path);
                    tries += 1;
                    if holder == ours && tries < 50 {
                        std::thread::sleep(Duration::from_millis(20));
                        continue;
                    }
                    let who = if holder == ours {
                        format!("another run in this process (PID {holder}), or a child it forked")
                    } else {
                        format!("another `flyonic train` (PID {holder})")
                    };
                    return Err(Error::RunDirectory(format!(
                        "{} is in use by {who}; wait for it to end, stop it, or choose another --out",
                        out.display(),
                    )));
                }
                e => {
                    break Some(format!(
                        "cannot lock {} ({e}); make sure no other run writes into {}",
                        path.display(),
                        out.display()
                    ))
                }
            }
        }
    };
    #[cfg(not(unix))]
    let warning = None;
    file.set_len(0)
        .and_then(|()| writeln!(file, "{}", std::process::id()))
        .and_then(|()| file.flush())
        .map_err(|e| Error::io(&path, e))?;
    Ok((file, warning))
}

/// The PID in a lock file held by another run. The holder writes it right after locking, so an
/// empty file is read again for up to half a second.
#[cfg(unix)]
pub(super) fn lock_holder(path: &Path) -> String {
    use std::io::Read;
    let mut holder = String::new();
    for _ in 0..25 {
        holder.clear();
        let read = std::fs::File::open(path).and_then(|mut f| f.read_to_string(&mut holder));
        if read.is_ok() && !holder.trim().is_empty() {
            return holder.trim().to_string();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    "unknown".into()
}

/// Whether `name` in `OUT/<sub>` is the temporary of one of this module's atomic writes.
pub(super) fn is_our_temporary(sub: &str, name: &str) -> bool {
    let Some(target) = name.strip_suffix(".tmp") else {
        return false;
    };
    match sub {
        "" => ["checkpoint.safetensors", "config.toml", "train.csv", "eval.csv"].contains(&target),
        "checkpoints" => target
            .strip_prefix("step_")
            .and_then(|r| r.strip_suffix(".safetensors"))
            .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())),
        "plots" => target.ends_with(".svg"),
        _ => false,
    }
}

/// Remove the temporaries (`<file>.tmp`) of this module's atomic writes that a killed run left
/// in `out`; returns how many.
pub(super) fn remove_stale_temporaries(out: &Path) -> Result<usize> {
    let mut removed = 0;
    for sub in ["", "checkpoints", "plots"] {
        let dir = out.join(sub);
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(Error::io(&dir, e)),
        };
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(&dir, e))?;
            let is_file = entry.file_type().is_ok_and(|t| t.is_file());
            if is_file
                && entry
                    .file_name()
                    .to_str()
                    .is_some_and(|n| is_our_temporary(sub, n))
            {
                let p = entry.path();
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}
