//! One MCAP log per run: JSON messages with JSON-Schema schemas in zstd chunks, with
//! index and summary. Written to a temporary file beside the destination and renamed
//! into place when finished, so the output path holds a complete log or nothing.

use super::topics::Topic;
use crate::error::Error;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, Compression, WriteOptions, Writer};
use serde_json::Value;
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Chunks are closed at this size, and at least every [`FLUSH_SECONDS`] of wall time,
/// so a long run interrupted hard loses little.
const CHUNK_BYTES: u64 = 4 << 20;
const FLUSH_SECONDS: f64 = 2.0;

pub struct Log {
    writer: Option<Writer<BufWriter<File>>>,
    tmp: PathBuf,
    dest: PathBuf,
    channels: HashMap<&'static str, u16>,
    counts: BTreeMap<&'static str, u64>,
    sequence: u32,
    last_flush: Instant,
    bytes: u64,
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Usage(format!("{}: cannot write log: {e}", path.display()))
}

/// The first non-finite number's path in a message (serde_json has already turned it
/// into `null`; no message of ours has a legitimate null).
fn find_null(v: &Value, path: &mut String) -> bool {
    match v {
        Value::Null => true,
        Value::Array(a) => a.iter().enumerate().any(|(i, x)| {
            let n = path.len();
            path.push_str(&format!("[{i}]"));
            let found = find_null(x, path);
            if !found {
                path.truncate(n);
            }
            found
        }),
        Value::Object(o) => o.iter().any(|(k, x)| {
            let n = path.len();
            path.push('.');
            path.push_str(k);
            let found = find_null(x, path);
            if !found {
                path.truncate(n);
            }
            found
        }),
        _ => false,
    }
}

/// Motion time (s) to MCAP's nanoseconds.
pub fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

impl Log {
    pub fn create(dest: &Path) -> Result<Log, Error> {
        if let Some(dir) = dest.parent() {
            if !dir.as_os_str().is_empty() {
                std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
            }
        }
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "log.mcap".into());
        let tmp = dest.with_file_name(format!(".{name}.partial"));
        let file = File::create(&tmp).map_err(|e| io_error(&tmp, e))?;
        let writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_threads(0)
            .chunk_size(Some(CHUNK_BYTES))
            .profile("multicontact")
            .library(format!("multicontact {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| io_error(&tmp, e))?;
        Ok(Log {
            writer: Some(writer),
            tmp,
            dest: dest.to_path_buf(),
            channels: HashMap::new(),
            counts: BTreeMap::new(),
            sequence: 0,
            last_flush: Instant::now(),
            bytes: 0,
        })
    }

    fn w(&mut self) -> &mut Writer<BufWriter<File>> {
        self.writer.as_mut().expect("log not finished")
    }

    fn channel(&mut self, topic: &Topic) -> Result<u16, Error> {
        if let Some(&id) = self.channels.get(topic.name) {
            return Ok(id);
        }
        let tmp = self.tmp.clone();
        let schema = serde_json::to_vec(&(topic.schema)()).expect("schema encodes");
        let w = self.w();
        let sid = w
            .add_schema(topic.schema_name, "jsonschema", &schema)
            .map_err(|e| io_error(&tmp, e))?;
        let cid = w
            .add_channel(sid, topic.name, "json", &BTreeMap::new())
            .map_err(|e| io_error(&tmp, e))?;
        self.channels.insert(topic.name, cid);
        Ok(cid)
    }

    /// Writes one message at motion time `log_time` (ns). A non-finite number in it is a
    /// bug at its source: it is refused, never written as `null`.
    pub fn write(&mut self, topic: &Topic, log_time: u64, msg: &Value) -> Result<(), Error> {
        let mut path = String::new();
        if find_null(msg, &mut path) {
            return Err(Error::Internal(format!(
                "non-finite value in {} message at {}{path}",
                topic.name, topic.name
            )));
        }
        let id = self.channel(topic)?;
        let data = serde_json::to_vec(msg).expect("JSON encodes");
        self.sequence += 1;
        let header = MessageHeader {
            channel_id: id,
            sequence: self.sequence,
            log_time,
            publish_time: log_time,
        };
        let tmp = self.tmp.clone();
        self.w()
            .write_to_known_channel(&header, &data)
            .map_err(|e| io_error(&tmp, e))?;
        self.bytes += data.len() as u64;
        *self.counts.entry(topic.name).or_insert(0) += 1;
        if self.last_flush.elapsed().as_secs_f64() > FLUSH_SECONDS {
            self.w().flush().map_err(|e| io_error(&tmp, e))?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }

    pub fn metadata(&mut self, name: &str, entries: BTreeMap<String, String>) -> Result<(), Error> {
        let tmp = self.tmp.clone();
        self.w()
            .write_metadata(&Metadata {
                name: name.into(),
                metadata: entries,
            })
            .map_err(|e| io_error(&tmp, e))
    }

    pub fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<(), Error> {
        let tmp = self.tmp.clone();
        self.w()
            .attach(&Attachment {
                log_time: 0,
                create_time: 0,
                name: name.into(),
                media_type: media_type.into(),
                data: Cow::Borrowed(data),
            })
            .map_err(|e| io_error(&tmp, e))
    }

    /// Messages written so far, per topic, and their JSON bytes.
    pub fn counts(&self) -> &BTreeMap<&'static str, u64> {
        &self.counts
    }
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Writes summary and footer and moves the log into place.
    pub fn finish(mut self) -> Result<PathBuf, Error> {
        let tmp = self.tmp.clone();
        let mut w = self.writer.take().expect("log not finished");
        w.finish().map_err(|e| io_error(&tmp, e))?;
        let mut buf = w.into_inner();
        std::io::Write::flush(&mut buf).map_err(|e| io_error(&tmp, e))?;
        buf.get_ref().sync_all().map_err(|e| io_error(&tmp, e))?;
        drop(buf);
        std::fs::rename(&tmp, &self.dest).map_err(|e| io_error(&self.dest, e))?;
        Ok(self.dest.clone())
    }
}

impl Drop for Log {
    /// A log dropped unfinished (an error unwinding past it) leaves nothing behind.
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
