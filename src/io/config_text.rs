//! Reading a config file (TOML) with a bound on what is read: a path that names a device, a FIFO
//! or a directory, or a file larger than [`MAX_CONFIG_BYTES`], is refused before its contents are
//! read, so `--config /dev/urandom` fails at once instead of reading without end.

use crate::{Error, Result};
use std::io::Read;
use std::path::Path;

/// The largest config file read, in bytes (4 MiB: the shipped configs are a few KB; a course of
/// 10⁵ fixed waypoints fits).
pub const MAX_CONFIG_BYTES: u64 = 4 << 20;

/// The text of the config file `path`: a regular file of at most [`MAX_CONFIG_BYTES`] bytes of
/// UTF-8. Anything else is an [`Error::Io`] naming the path and the limit.
pub fn read_config_text(path: &Path) -> Result<String> {
    let refuse = |why: String| Error::io(path, std::io::Error::new(std::io::ErrorKind::InvalidInput, why));
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(refuse("not a regular file (a config must be a TOML file)".into()));
    }
    let too_big = || {
        refuse(format!(
            "larger than the {MAX_CONFIG_BYTES} bytes a config file may have"
        ))
    };
    if meta.len() > MAX_CONFIG_BYTES {
        return Err(too_big());
    }
    // The file may grow between the check and the read: read one byte past the limit at most.
    let mut text = String::new();
    file.take(MAX_CONFIG_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| Error::io(path, e))?;
    if text.len() as u64 > MAX_CONFIG_BYTES {
        return Err(too_big());
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_directories_and_large_files_are_refused_small_files_read() {
        for dev in ["/dev/urandom", "/dev/zero", "/dev/null", "."] {
            let e = read_config_text(Path::new(dev)).unwrap_err().to_string();
            assert!(e.contains(dev) && e.contains("not a regular file"), "{e}");
        }
        let dir = std::env::temp_dir().join(format!("flyonic-config-text-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (small, big) = (dir.join("small.toml"), dir.join("big.toml"));
        std::fs::write(&small, "env = \"vtol2d\"\n").unwrap();
        std::fs::write(&big, vec![b'#'; MAX_CONFIG_BYTES as usize + 1]).unwrap();
        assert_eq!(read_config_text(&small).unwrap(), "env = \"vtol2d\"\n");
        let e = read_config_text(&big).unwrap_err().to_string();
        assert!(
            e.contains("big.toml") && e.contains("larger than the 4194304 bytes"),
            "{e}"
        );
        let missing = read_config_text(&dir.join("missing.toml")).unwrap_err();
        assert!(
            matches!(&missing, Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound)
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_config_reader_of_the_crate_refuses_a_device() {
        let dev = Path::new("/dev/urandom");
        let errors = [
            crate::env::EnvConfig::from_toml_file(dev).unwrap_err(),
            crate::config::TrainConfig::from_toml_file(dev).unwrap_err(),
            crate::eval::protocol::read_env_table(dev).unwrap_err(),
        ];
        for e in errors {
            assert!(e.to_string().contains("not a regular file"), "{e}");
        }
    }
}
