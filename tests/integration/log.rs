//! The MCAP log: every message valid against its channel's JSON Schema, counts that
//! `inspect` reports, the plan rebuilt from the log, and bad logs refused with exit 2.

use crate::util::{repo, run, temp_dir};
use serde_json::Value;
use std::collections::BTreeMap;

/// The JSON Schema subset our schemas use: type (one or a list), properties, required,
/// items, minItems, maxItems, enum, minimum, additionalProperties.
fn validate(schema: &Value, v: &Value, path: &str) -> Result<(), String> {
    if let Some(t) = schema.get("type") {
        let types: Vec<&str> = match t {
            Value::String(s) => vec![s.as_str()],
            Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
            _ => vec![],
        };
        let ok = types.iter().any(|t| match *t {
            "number" => v.is_number(),
            "integer" => v.is_u64() || v.is_i64(),
            "string" => v.is_string(),
            "boolean" => v.is_boolean(),
            "array" => v.is_array(),
            "object" => v.is_object(),
            "null" => v.is_null(),
            _ => false,
        });
        if !ok {
            return Err(format!("{path}: expected {t}, got {v}"));
        }
    }
    if let Some(e) = schema.get("enum").and_then(Value::as_array) {
        if !e.contains(v) {
            return Err(format!("{path}: {v} not in {e:?}"));
        }
    }
    if let (Some(min), Some(x)) = (schema.get("minimum").and_then(Value::as_f64), v.as_f64()) {
        if x < min {
            return Err(format!("{path}: {x} < {min}"));
        }
    }
    if let Some(o) = v.as_object() {
        for r in schema
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let r = r.as_str().unwrap();
            if !o.contains_key(r) {
                return Err(format!("{path}: missing required '{r}'"));
            }
        }
        let props = schema.get("properties").and_then(Value::as_object);
        for (k, x) in o {
            if let Some(s) = props.and_then(|p| p.get(k)) {
                validate(s, x, &format!("{path}.{k}"))?;
            } else if let Some(s) = schema.get("additionalProperties") {
                validate(s, x, &format!("{path}.{k}"))?;
            }
        }
    }
    if let Some(a) = v.as_array() {
        if let Some(n) = schema.get("minItems").and_then(Value::as_u64) {
            if (a.len() as u64) < n {
                return Err(format!("{path}: {} items < {n}", a.len()));
            }
        }
        if let Some(n) = schema.get("maxItems").and_then(Value::as_u64) {
            if (a.len() as u64) > n {
                return Err(format!("{path}: {} items > {n}", a.len()));
            }
        }
        if let Some(s) = schema.get("items") {
            for (i, x) in a.iter().enumerate() {
                validate(s, x, &format!("{path}[{i}]"))?;
            }
        }
    }
    Ok(())
}

#[test]
fn the_validator_rejects_what_it_should() {
    let s: Value = serde_json::json!({"type": "object", "required": ["t"], "properties": {
        "t": {"type": "number"}, "q": {"type": "array", "items": {"type": "number"}, "maxItems": 2}}});
    assert!(validate(&s, &serde_json::json!({"t": 1.0, "q": [1, 2]}), "m").is_ok());
    assert!(validate(&s, &serde_json::json!({"q": [1]}), "m").is_err());
    assert!(validate(&s, &serde_json::json!({"t": "x"}), "m").is_err());
    assert!(validate(&s, &serde_json::json!({"t": 1, "q": [1, 2, 3]}), "m").is_err());
    assert!(validate(&s, &serde_json::json!({"t": 1, "q": [null]}), "m").is_err());
}

#[test]
fn a_validate_log_is_complete_valid_and_replays_its_plan() {
    let dir = temp_dir("log");
    let fixture = repo().join("tests/fixtures/balance.toml");
    let thresholds = repo().join("validation/thresholds.toml");
    let (code, stdout, err) = run(
        &[
            "validate",
            fixture.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
            "--thresholds",
            thresholds.to_str().unwrap(),
            "--json",
            "-",
            "--quiet",
        ],
        &dir,
    );
    assert_eq!(
        code, 0,
        "the balance fixture passes its thresholds; stderr: {err}"
    );
    let v: Value = serde_json::from_str(&stdout).unwrap();
    let log = dir.join("balance.mcap");
    assert_eq!(v["scenarios"][0]["log"], log.display().to_string());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");

    // Every message validates against its channel's schema.
    let bytes = std::fs::read(&log).unwrap();
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut schemas: BTreeMap<String, (String, Value)> = BTreeMap::new();
    let mut last_t: BTreeMap<String, u64> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(m.channel.message_encoding, "json");
        let s: Value = serde_json::from_slice(&schema.data).unwrap();
        let msg: Value = serde_json::from_slice(&m.data).unwrap();
        validate(&s, &msg, &topic).unwrap_or_else(|e| panic!("{e}"));
        if let Some(t) = msg.get("t").and_then(Value::as_f64) {
            assert_eq!(
                m.log_time,
                (t * 1e9).round() as u64,
                "{topic}: log_time is motion time"
            );
        }
        if topic.starts_with("/plan/") || topic.starts_with("/sim/") {
            assert!(
                last_t.get(&topic).is_none_or(|&p| m.log_time > p),
                "{topic} in time order"
            );
            last_t.insert(topic.clone(), m.log_time);
        }
        *counts.entry(topic.clone()).or_default() += 1;
        schemas.insert(topic, (schema.name.clone(), s));
    }
    for topic in [
        "/robot",
        "/plan/state",
        "/plan/torques",
        "/plan/contacts",
        "/plan/links",
        "/sim/state",
        "/sim/torques",
        "/sim/contacts",
        "/sim/links",
        "/validation/drift",
        "/validation/contacts",
        "/solver/iterations",
        "/summary",
        "/scene",
    ] {
        assert!(
            counts.get(topic).copied().unwrap_or(0) > 0,
            "{topic} has messages: {counts:?}"
        );
    }
    assert_eq!(schemas["/scene"].0, "foxglove.SceneUpdate");
    assert_eq!(counts["/robot"], 1);
    assert_eq!(counts["/summary"], 1);
    // 1 kHz plan over a 0.5 s motion, ends included; one replay message per 1 ms step.
    let duration = v["scenarios"][0]["replay"]["duration"].as_f64().unwrap();
    assert_eq!(
        counts["/plan/state"],
        (duration * 1000.0).floor() as u64 + 1
    );
    assert_eq!(
        counts["/sim/state"],
        v["scenarios"][0]["replay"]["steps"].as_u64().unwrap()
    );

    // inspect reports the same counts, the summary and the verdict.
    let (code, out, err) = run(
        &["inspect", log.to_str().unwrap(), "--json", "-", "--quiet"],
        &dir,
    );
    assert_eq!(code, 0, "{err}");
    let i: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        i["messages"].as_u64().unwrap(),
        counts.values().sum::<u64>()
    );
    for t in i["topics"].as_array().unwrap() {
        assert_eq!(
            t["messages"].as_u64().unwrap(),
            counts[t["topic"].as_str().unwrap()],
            "{t}"
        );
    }
    assert_eq!(i["summary"]["overall"], "pass");
    assert_eq!(i["summary"]["command"], "validate");
    assert_eq!(i["summary"]["ended"], "finished");
    assert!(i["attachments"]
        .as_array()
        .unwrap()
        .iter()
        .any(|a| a == "balance.toml"));

    // simulate rebuilds the plan from the log alone and replays it identically.
    let sim = dir.join("again.mcap");
    let (code, out, err) = run(
        &[
            "simulate",
            log.to_str().unwrap(),
            "-o",
            sim.to_str().unwrap(),
            "--json",
            "-",
            "--quiet",
        ],
        &dir,
    );
    assert_eq!(code, 0, "{err}");
    let s: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(s["metrics"], v["scenarios"][0]["metrics"]);
    assert!(sim.exists());
}

fn expect_inspect_error(test: &str, bytes: &[u8], needles: &[&str]) {
    let dir = temp_dir(test);
    let path = dir.join("x.mcap");
    std::fs::write(&path, bytes).unwrap();
    let (code, _out, err) = run(&["inspect", path.to_str().unwrap()], &dir);
    assert_eq!(code, 2, "stderr: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("x.mcap"), "{err}");
    for n in needles {
        assert!(err.contains(n), "mentions '{n}': {err}");
    }
}

#[test]
fn inspect_refuses_what_is_not_a_complete_project_log() {
    expect_inspect_error("inspect-text", b"hello, not a log", &["not an MCAP file"]);
    // A foreign MCAP: valid, but without the project's topics.
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut w = mcap::Writer::new(&mut buf).unwrap();
        let sid = w.add_schema("x", "jsonschema", b"{}").unwrap();
        let cid = w
            .add_channel(sid, "/other", "json", &BTreeMap::new())
            .unwrap();
        for i in 0..10 {
            let h = mcap::records::MessageHeader {
                channel_id: cid,
                sequence: i,
                log_time: i as u64,
                publish_time: 0,
            };
            w.write_to_known_channel(&h, b"{}").unwrap();
        }
        w.finish().unwrap();
    }
    let foreign = buf.into_inner();
    expect_inspect_error(
        "inspect-foreign",
        &foreign,
        &["not a multicontact log", "/robot"],
    );
    // The same file cut short: no summary, some messages recoverable.
    let cut = &foreign[..foreign.len() * 2 / 3];
    expect_inspect_error("inspect-truncated", cut, &["truncated", "recoverable"]);
}

#[test]
fn a_non_finite_value_is_refused_and_leaves_no_file() {
    use multicontact::log::{topics, writer::Log};
    let dir = temp_dir("nan");
    let dest = dir.join("nan.mcap");
    {
        let mut log = Log::create(&dest).unwrap();
        log.write(
            &topics::PLAN_TORQUES,
            0,
            &serde_json::json!({"t": 0.0, "tau": [1.0]}),
        )
        .unwrap();
        let e = log
            .write(
                &topics::PLAN_TORQUES,
                1,
                &serde_json::json!({"t": 0.001, "tau": [1.0, f64::NAN]}),
            )
            .unwrap_err();
        assert!(
            e.to_string().contains("/plan/torques") && e.to_string().contains("tau[1]"),
            "{e}"
        );
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .collect();
    assert!(
        left.is_empty(),
        "an unfinished log leaves nothing: {left:?}"
    );
}

#[test]
fn ctrl_c_still_finishes_the_log_with_a_summary() {
    let dir = temp_dir("sigint");
    let log = dir.join("cartwheel.mcap");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_multicontact"))
        .args([
            "plan",
            repo().join("scenarios/cartwheel.toml").to_str().unwrap(),
            "-o",
            log.to_str().unwrap(),
            "--quiet",
        ])
        .current_dir(&dir)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(3));
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    // Not converged: the verdict is against the run, and the log is complete.
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (code, stdout, err) = run(
        &["inspect", log.to_str().unwrap(), "--json", "-", "--quiet"],
        &dir,
    );
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["summary"]["ended"], "interrupted");
    assert_eq!(v["summary"]["command"], "plan");
    assert!(
        v["metadata"]["multicontact.plan"]["plan"].is_string(),
        "the plan is stored"
    );
}
