//! Reading a log back: what it holds (for `inspect`), the plan it stores (for
//! `simulate`), and one-line errors for files that are not complete project logs.

use super::record::PLAN_METADATA;
use crate::error::Error;
use crate::model::Scenario;
use crate::planner::PlanFile;
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

#[derive(Debug, Clone, Serialize)]
pub struct TopicInfo {
    pub topic: String,
    pub schema: String,
    pub messages: u64,
}

#[derive(Debug, Clone, Serialize)]
pub struct LogContents {
    pub file: String,
    pub messages: u64,
    /// Motion time (s) of the first and last message.
    pub start: f64,
    pub end: f64,
    pub topics: Vec<TopicInfo>,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    pub attachments: Vec<String>,
    /// The last `/summary` message.
    pub summary: Option<Value>,
}

pub fn is_mcap(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

fn bad(file: &str, msg: impl Into<String>) -> Error {
    Error::input(file, "", msg)
}

/// Messages readable from the start of a damaged file.
fn recoverable(bytes: &[u8]) -> u64 {
    let Ok(stream) = mcap::MessageStream::new(bytes) else {
        return 0;
    };
    stream.take_while(|m| m.is_ok()).count() as u64
}

pub fn read_log(path: &Path) -> Result<LogContents, Error> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| bad(&file, format!("cannot read file: {e}")))?;
    if !is_mcap(&bytes) {
        return Err(bad(&file, "not an MCAP file (no MCAP magic at its start)"));
    }
    let summary = match mcap::Summary::read(&bytes) {
        Ok(Some(s)) => s,
        Ok(None) | Err(_) => {
            return Err(bad(
                &file,
                format!(
                    "truncated or unfinished MCAP (no valid summary or footer); {} messages are recoverable",
                    recoverable(&bytes)
                ),
            ))
        }
    };
    let stats = summary.stats.clone();
    let mut topics: Vec<TopicInfo> = summary
        .channels
        .values()
        .map(|c| TopicInfo {
            topic: c.topic.clone(),
            schema: c.schema.as_ref().map_or(String::new(), |s| s.name.clone()),
            messages: stats
                .as_ref()
                .and_then(|s| s.channel_message_counts.get(&c.id).copied())
                .unwrap_or(0),
        })
        .collect();
    topics.sort_by(|a, b| a.topic.cmp(&b.topic));
    if !topics.iter().any(|t| t.topic == "/robot") || !topics.iter().any(|t| t.topic == "/summary")
    {
        return Err(bad(
            &file,
            "an MCAP file, but not a multicontact log (it lacks the /robot and /summary topics)",
        ));
    }
    let mut metadata = BTreeMap::new();
    for idx in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, idx)
            .map_err(|e| bad(&file, format!("metadata record: {e}")))?;
        metadata.insert(m.name, m.metadata);
    }
    let attachments = summary
        .attachment_indexes
        .iter()
        .map(|a| a.name.clone())
        .collect();
    let mut last_summary = None;
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| bad(&file, e.to_string()))?;
    for m in stream {
        let m = m.map_err(|e| bad(&file, format!("corrupt message: {e}")))?;
        if m.channel.topic == "/summary" {
            last_summary = serde_json::from_slice(&m.data).ok();
        }
    }
    Ok(LogContents {
        file,
        messages: stats.as_ref().map_or(0, |s| s.message_count),
        start: stats
            .as_ref()
            .map_or(0.0, |s| s.message_start_time as f64 * 1e-9),
        end: stats
            .as_ref()
            .map_or(0.0, |s| s.message_end_time as f64 * 1e-9),
        topics,
        metadata,
        attachments,
        summary: last_summary,
    })
}

/// The plan stored in a log, and its scenario rebuilt from the stored texts.
pub fn load_plan_from_log(path: &Path) -> Result<(PlanFile, Scenario), Error> {
    let contents = read_log(path)?;
    let file = contents.file.clone();
    let text = contents
        .metadata
        .get(PLAN_METADATA)
        .and_then(|m| m.get("plan"))
        .ok_or_else(|| Error::input(&file, PLAN_METADATA, "this log holds no plan"))?;
    PlanFile::from_json(&file, text)
}

/// A plan from either a log or a JSON plan file, told apart by their first bytes.
pub fn load_plan(path: &Path) -> Result<(PlanFile, Scenario), Error> {
    let file = path.display().to_string();
    let head = {
        use std::io::Read;
        let mut f =
            std::fs::File::open(path).map_err(|e| bad(&file, format!("cannot read file: {e}")))?;
        let mut h = [0u8; 8];
        let n = f.read(&mut h).unwrap_or(0);
        h[..n].to_vec()
    };
    if head.starts_with(MAGIC) {
        load_plan_from_log(path)
    } else {
        PlanFile::load(path)
    }
}
