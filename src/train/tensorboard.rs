//! TensorBoard event files: the scalars of `train.csv` and `eval.csv`, readable by
//! `tensorboard --logdir OUT/tensorboard`.
//!
//! Written by hand (no TensorFlow or protobuf dependency). An event file is a sequence of
//! TFRecords, each
//!
//! ```text
//! u64 length (little endian) · u32 masked_crc32c(length bytes) · data · u32 masked_crc32c(data)
//! masked_crc32c(b) = ((c >> 15) | (c << 17)) + 0xA282EAD8  (mod 2³²), c = CRC-32C(b)
//! ```
//!
//! whose data is a serialised `tensorflow.Event` protobuf. Only these fields are written:
//!
//! ```text
//! Event   { double wall_time = 1; int64 step = 2; string file_version = 3; Summary summary = 5; }
//! Summary { repeated Value value = 1; }
//! Value   { string tag = 1; float simple_value = 2; }
//! ```
//!
//! The first record holds `file_version = "brain.Event:2"`; then one event per CSV row with one
//! value per column after `step` (tags `train/<column>` and `eval/<column>`, at the row's vector
//! step; NaN cells, e.g. the velocity of an evaluation without a successful flight, are left
//! out). Values are f32, as TensorBoard stores them; the CSV files keep the exact f64.
//!
//! On every start, fresh or `--resume`, the old event files of the run are removed and the rows
//! the CSV files hold (after resume dropped those past the checkpoint) are written again into a
//! new file, so TensorBoard never shows the steps that a resume replays twice; those replayed
//! rows carry the wall time of the restart.

use crate::{Error, Result};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78) lookup table.
const CRC_TABLE: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0x82F6_3B78
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// CRC-32C of `data` (initial value and final xor 0xFFFFFFFF, as in iSCSI and TFRecord).
pub fn crc32c(data: &[u8]) -> u32 {
    !data.iter().fold(!0u32, |c, &b| {
        CRC_TABLE[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8)
    })
}

/// The TFRecord checksum of `data`: its CRC-32C rotated right by 15 bits plus 0xA282EAD8.
pub fn masked_crc32c(data: &[u8]) -> u32 {
    crc32c(data).rotate_right(15).wrapping_add(0xA282_EAD8)
}

/// One TFRecord around `data`.
pub fn tfrecord(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut r = Vec::with_capacity(data.len() + 16);
    r.extend_from_slice(&len);
    r.extend_from_slice(&masked_crc32c(&len).to_le_bytes());
    r.extend_from_slice(data);
    r.extend_from_slice(&masked_crc32c(data).to_le_bytes());
    r
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8 & 0x7F) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A length-delimited protobuf field (wire type 2).
fn bytes_field(out: &mut Vec<u8>, field: u64, b: &[u8]) {
    varint(out, field << 3 | 2);
    varint(out, b.len() as u64);
    out.extend_from_slice(b);
}

/// An `Event` with `wall_time`, `step` and either a `file_version` or a summary of scalars.
fn event(wall_time: f64, step: u64, file_version: Option<&str>, scalars: &[(String, f32)]) -> Vec<u8> {
    let mut e = vec![0x09]; // field 1, wire type 1 (64-bit): wall_time
    e.extend_from_slice(&wall_time.to_le_bytes());
    e.push(0x10); // field 2, wire type 0 (varint): step
    varint(&mut e, step);
    if let Some(v) = file_version {
        bytes_field(&mut e, 3, v.as_bytes());
    }
    if !scalars.is_empty() {
        let mut summary = Vec::new();
        for (tag, x) in scalars {
            let mut value = Vec::new();
            bytes_field(&mut value, 1, tag.as_bytes());
            value.push(0x15); // field 2, wire type 5 (32-bit): simple_value
            value.extend_from_slice(&x.to_le_bytes());
            bytes_field(&mut summary, 1, &value);
        }
        bytes_field(&mut e, 5, &summary);
    }
    e
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// The event file of a run (see the module docs).
pub struct EventWriter {
    path: PathBuf,
    file: File,
}

impl EventWriter {
    /// Start `OUT/tensorboard/events.out.tfevents.<unix time>.flyonic`: remove the run's older
    /// event files, write the file-version record, then every row of `OUT/train.csv` and
    /// `OUT/eval.csv` (those a resume kept).
    pub fn create(out: &Path) -> Result<Self> {
        let dir = out.join("tensorboard");
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        for entry in std::fs::read_dir(&dir).map_err(|e| Error::io(&dir, e))?.flatten() {
            if entry
                .file_name()
                .to_string_lossy()
                .starts_with("events.out.tfevents.")
            {
                let p = entry.path();
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            }
        }
        let t = now();
        let path = dir.join(format!("events.out.tfevents.{}.flyonic", t as u64));
        crate::io::atomic::check_regular_target(&path)?;
        let file = File::create(&path).map_err(|e| Error::io(&path, e))?;
        let mut w = EventWriter { path, file };
        w.write(&event(t, 0, Some("brain.Event:2"), &[]))?;
        for (csv, prefix) in [("train.csv", "train"), ("eval.csv", "eval")] {
            let p = out.join(csv);
            let text = match std::fs::read_to_string(&p) {
                Ok(t) => t,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => return Err(Error::io(&p, e)),
            };
            let mut lines = text.lines();
            let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
            for l in lines {
                let cells: Vec<&str> = l.split(',').collect();
                w.row(prefix, &header, &cells)?;
            }
        }
        Ok(w)
    }

    /// Write one CSV row as scalars `<prefix>/<column>` at the row's `step` (first column);
    /// a row without an integer step is skipped, and so are cells that are not finite numbers.
    pub fn row<S: AsRef<str>>(&mut self, prefix: &str, header: &[&str], cells: &[S]) -> Result<()> {
        let Some(step) = cells.first().and_then(|s| s.as_ref().parse::<u64>().ok()) else {
            return Ok(());
        };
        let scalars: Vec<(String, f32)> = header
            .iter()
            .zip(cells)
            .skip(1)
            .filter_map(|(h, c)| {
                let x: f64 = c.as_ref().parse().ok()?;
                x.is_finite().then(|| (format!("{prefix}/{h}"), x as f32))
            })
            .collect();
        if scalars.is_empty() {
            return Ok(());
        }
        self.write(&event(now(), step, None, &scalars))
    }

    fn write(&mut self, data: &[u8]) -> Result<()> {
        self.file
            .write_all(&tfrecord(data))
            .map_err(|e| Error::io(&self.path, e))
    }

    /// The event file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CRC-32C bit by bit (no table), for the table-driven one to agree with.
    fn crc32c_bitwise(data: &[u8]) -> u32 {
        let mut c = 0xFFFF_FFFFu32;
        for &b in data {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = (c >> 1) ^ (0x82F6_3B78 & (c & 1).wrapping_neg());
            }
        }
        !c
    }

    /// The TFRecord mask, written out as the format describes it.
    #[allow(clippy::manual_rotate)]
    fn mask(c: u32) -> u32 {
        ((c >> 15) | (c << 17)).wrapping_add(0xA282_EAD8)
    }

    #[test]
    fn crc32c_known_vectors() {
        // The CRC catalogue's check value, and the iSCSI vectors of RFC 3720 §B.4.
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c(&[0u8; 32]), 0x8A91_36AA);
        assert_eq!(crc32c(&[0xFFu8; 32]), 0x62A8_AB43);
        assert_eq!(crc32c(&(0u8..32).collect::<Vec<_>>()), 0x46DD_794E);
        assert_eq!(crc32c(&(0u8..32).rev().collect::<Vec<_>>()), 0x113F_DB5C);
        assert_eq!(crc32c(b""), 0);
        let text: Vec<u8> = (0..1000u32).map(|i| (i * 7 + 3) as u8).collect();
        assert_eq!(crc32c(&text), crc32c_bitwise(&text));
        // The mask: rotate right 15, add 0xA282EAD8 (mod 2³²).
        assert_eq!(masked_crc32c(b"123456789"), mask(0xE306_9283));
    }

    /// A minimal independent TFRecord + protobuf reader.
    #[derive(Debug, Default, PartialEq)]
    struct Ev {
        wall_time: f64,
        step: i64,
        file_version: String,
        values: Vec<(String, f32)>,
    }

    fn read_varint(b: &[u8], i: &mut usize) -> u64 {
        let (mut v, mut shift) = (0u64, 0);
        loop {
            let byte = b[*i];
            *i += 1;
            v |= u64::from(byte & 0x7F) << shift;
            if byte < 0x80 {
                return v;
            }
            shift += 7;
        }
    }

    /// Fields of one message: (field number, wire type, payload bytes or the varint).
    fn fields(b: &[u8]) -> Vec<(u64, u64, Vec<u8>)> {
        let mut i = 0;
        let mut out = vec![];
        while i < b.len() {
            let key = read_varint(b, &mut i);
            let (field, wire) = (key >> 3, key & 7);
            let payload = match wire {
                0 => read_varint(b, &mut i).to_le_bytes().to_vec(),
                1 => {
                    i += 8;
                    b[i - 8..i].to_vec()
                }
                2 => {
                    let n = read_varint(b, &mut i) as usize;
                    i += n;
                    b[i - n..i].to_vec()
                }
                5 => {
                    i += 4;
                    b[i - 4..i].to_vec()
                }
                w => panic!("wire type {w}"),
            };
            out.push((field, wire, payload));
        }
        out
    }

    fn read_events(bytes: &[u8]) -> Vec<Ev> {
        let mut i = 0;
        let mut evs = vec![];
        while i < bytes.len() {
            let len_bytes = &bytes[i..i + 8];
            let len = u64::from_le_bytes(len_bytes.try_into().unwrap()) as usize;
            let crc = |d: &[u8]| mask(crc32c_bitwise(d));
            assert_eq!(
                u32::from_le_bytes(bytes[i + 8..i + 12].try_into().unwrap()),
                crc(len_bytes)
            );
            let data = &bytes[i + 12..i + 12 + len];
            let tail = i + 12 + len;
            assert_eq!(
                u32::from_le_bytes(bytes[tail..tail + 4].try_into().unwrap()),
                crc(data)
            );
            i = tail + 4;
            let mut ev = Ev::default();
            for (f, w, p) in fields(data) {
                match (f, w) {
                    (1, 1) => ev.wall_time = f64::from_le_bytes(p.try_into().unwrap()),
                    (2, 0) => ev.step = i64::from_le_bytes(p.try_into().unwrap()),
                    (3, 2) => ev.file_version = String::from_utf8(p).unwrap(),
                    (5, 2) => {
                        for (vf, _, value) in fields(&p) {
                            assert_eq!(vf, 1);
                            let (mut tag, mut x) = (String::new(), f32::NAN);
                            for (g, _, q) in fields(&value) {
                                match g {
                                    1 => tag = String::from_utf8(q).unwrap(),
                                    2 => x = f32::from_le_bytes(q.try_into().unwrap()),
                                    _ => panic!("Value field {g}"),
                                }
                            }
                            ev.values.push((tag, x));
                        }
                    }
                    _ => panic!("Event field {f} wire {w}"),
                }
            }
            evs.push(ev);
        }
        evs
    }

    #[test]
    fn event_file_decodes_and_replays_the_csv_rows() {
        let out = std::env::temp_dir().join(format!("flyonic-tb-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(
            out.join("train.csv"),
            "step,transitions,entropy\n65,4160,1.5\n129,8256,NaN\n",
        )
        .unwrap();
        let before = now();
        let mut w = EventWriter::create(&out).unwrap();
        w.row(
            "eval",
            &["step", "success_rate", "avg_velocity"],
            &["300", "0.25", "NaN"],
        )
        .unwrap();
        w.row("eval", &["step", "x"], &["bad", "1"]).unwrap();
        let first = w.path().to_path_buf();
        let evs = read_events(&std::fs::read(&first).unwrap());
        assert_eq!(evs.len(), 4, "{evs:?}");
        assert_eq!((evs[0].file_version.as_str(), evs[0].step), ("brain.Event:2", 0));
        assert!(evs
            .iter()
            .all(|e| e.wall_time >= before.floor() && e.wall_time <= now() + 1.0));
        assert_eq!(evs[1].step, 65);
        assert_eq!(
            evs[1].values,
            vec![
                ("train/transitions".into(), 4160.0),
                ("train/entropy".into(), 1.5)
            ]
        );
        // The NaN cell is left out; the step stays.
        assert_eq!(
            (evs[2].step, evs[2].values.clone()),
            (129, vec![("train/transitions".into(), 8256.0)])
        );
        assert_eq!(
            (evs[3].step, evs[3].values.clone()),
            (300, vec![("eval/success_rate".into(), 0.25)])
        );
        // A restart replaces the old file by one holding the CSV rows again.
        drop(w);
        std::fs::write(out.join("eval.csv"), "step,success_rate\n300,0.25\n").unwrap();
        let w = EventWriter::create(&out).unwrap();
        let files: Vec<_> = std::fs::read_dir(out.join("tensorboard"))
            .unwrap()
            .flatten()
            .collect();
        assert_eq!(files.len(), 1);
        let again = read_events(&std::fs::read(w.path()).unwrap());
        assert_eq!(
            again.iter().map(|e| e.step).collect::<Vec<_>>(),
            vec![0, 65, 129, 300]
        );
        let _ = std::fs::remove_dir_all(&out);
    }
}
