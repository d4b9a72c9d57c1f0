//! MCAP output for Foxglove: one channel per channel group (topic `/<group>`, e.g.
//! `/platform`), JSON messages `{"Time":12.5,"PtfmSurge":0.41,...}` described by a
//! `jsonschema` schema (each property's `description` is its unit; the channel metadata maps
//! each channel name to its unit too). `log_time` = `publish_time` = simulation time in
//! nanoseconds. NaN and infinite values are written as JSON `null`.
//!
//! An MCAP file gets its summary and footer in [`OutputSink::finish`]: a process that is killed
//! before that leaves an incomplete file. (If the writer is merely dropped, e.g. while an error
//! propagates, the `mcap` crate finishes it in its destructor but swallows any I/O error.)

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::csv_writer::push_lossless;
use super::{ChannelInfo, OutputError, OutputSink, SinkState};

/// Topic used for channels whose group is empty.
const DEFAULT_GROUP: &str = "fwt";

struct Group {
    channel_id: u16,
    /// Indices into the row's `values`.
    members: Vec<usize>,
    /// JSON-escaped keys with quotes and colon, e.g. `"PtfmSurge":`.
    keys: Vec<String>,
}

/// Writes an MCAP file; see the module documentation.
pub struct McapWriter {
    path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    groups: Vec<Group>,
    state: SinkState,
    sequence: u32,
    message: String,
}

impl McapWriter {
    /// Creates (truncates) the file, LZ4-compressed (several times cheaper than zstd per row,
    /// and read by Foxglove alike). Its parent folder must exist.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, OutputError> {
        let path = path.as_ref().to_owned();
        let file = File::create(&path).map_err(OutputError::io(&path))?;
        // Compression threads would compete with the solver for the cores.
        let writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Lz4))
            .compression_threads(0)
            .profile("")
            .library(concat!("fwt-sim ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|source| OutputError::Mcap {
                path: path.clone(),
                source,
            })?;
        Ok(Self {
            path,
            writer: Some(writer),
            groups: Vec::new(),
            state: SinkState::Created,
            sequence: 0,
            message: String::new(),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn mcap_error(&self) -> impl FnOnce(mcap::McapError) -> OutputError + '_ {
        move |source| OutputError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    fn writer(&mut self) -> Result<&mut mcap::Writer<BufWriter<File>>, OutputError> {
        self.writer.as_mut().ok_or(OutputError::Sequence {
            path: self.path.clone(),
            what: "write after finish()",
        })
    }
}

fn json_key(name: &str) -> String {
    let quoted = serde_json::to_string(name).expect("a string always serialises");
    format!("{quoted}:")
}

impl OutputSink for McapWriter {
    fn begin(&mut self, channels: &[ChannelInfo]) -> Result<(), OutputError> {
        self.state.check_begin(&self.path)?;
        let mut order: Vec<&str> = Vec::new();
        let mut members: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
        for (i, c) in channels.iter().enumerate() {
            let group = if c.group.is_empty() {
                DEFAULT_GROUP
            } else {
                c.group.as_str()
            };
            if c.name == "Time" {
                return Err(OutputError::Channels {
                    path: self.path.clone(),
                    message: "`Time` is written by the writer itself and must not be a channel"
                        .into(),
                });
            }
            let list = members.entry(group).or_default();
            if list.iter().any(|&j| channels[j].name == c.name) {
                return Err(OutputError::Channels {
                    path: self.path.clone(),
                    message: format!("channel {} appears twice in group {group}", c.name),
                });
            }
            if list.is_empty() {
                order.push(group);
            }
            list.push(i);
        }
        for group in order {
            let indices = members.remove(group).unwrap_or_default();
            let mut properties = serde_json::Map::new();
            properties.insert(
                "Time".into(),
                serde_json::json!({"type": "number", "description": "s"}),
            );
            let mut metadata = BTreeMap::new();
            for &i in &indices {
                let c = &channels[i];
                properties.insert(
                    c.name.clone(),
                    serde_json::json!({"type": ["number", "null"], "description": c.unit}),
                );
                metadata.insert(c.name.clone(), c.unit.clone());
            }
            let schema = serde_json::json!({
                "title": format!("fwt.{group}"),
                "type": "object",
                "properties": properties,
            });
            let schema_bytes = serde_json::to_vec(&schema).expect("a JSON value always serialises");
            let path = self.path.clone();
            let mcap_err = |source| OutputError::Mcap {
                path: path.clone(),
                source,
            };
            let writer = self.writer()?;
            let schema_id = writer
                .add_schema(&format!("fwt.{group}"), "jsonschema", &schema_bytes)
                .map_err(mcap_err)?;
            let channel_id = writer
                .add_channel(schema_id, &format!("/{group}"), "json", &metadata)
                .map_err(mcap_err)?;
            let keys = indices
                .iter()
                .map(|&i| json_key(&channels[i].name))
                .collect();
            self.groups.push(Group {
                channel_id,
                members: indices,
                keys,
            });
        }
        self.state = SinkState::Started {
            n_channels: channels.len(),
        };
        Ok(())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError> {
        self.state.check_row(&self.path, values)?;
        if !time.is_finite() || time < 0.0 {
            return Err(OutputError::Time {
                path: self.path.clone(),
                time,
                reason: "MCAP log times are non-negative nanosecond counts",
            });
        }
        let log_time = (time * 1e9).round() as u64;
        let mut writer = self.writer.take().ok_or(OutputError::Sequence {
            path: self.path.clone(),
            what: "write after finish()",
        })?;
        let mut result = Ok(());
        for group in &self.groups {
            self.message.clear();
            self.message.push_str("{\"Time\":");
            push_lossless(&mut self.message, time);
            for (key, &i) in group.keys.iter().zip(&group.members) {
                self.message.push(',');
                self.message.push_str(key);
                let v = values[i];
                if v.is_finite() {
                    push_lossless(&mut self.message, v);
                } else {
                    self.message.push_str("null");
                }
            }
            self.message.push('}');
            let header = mcap::records::MessageHeader {
                channel_id: group.channel_id,
                sequence: self.sequence,
                log_time,
                publish_time: log_time,
            };
            if let Err(source) = writer.write_to_known_channel(&header, self.message.as_bytes()) {
                result = Err(OutputError::Mcap {
                    path: self.path.clone(),
                    source,
                });
                break;
            }
        }
        self.writer = Some(writer);
        self.sequence = self.sequence.wrapping_add(1);
        result
    }

    fn finish(&mut self) -> Result<(), OutputError> {
        self.state = SinkState::Finished;
        let Some(mut writer) = self.writer.take() else {
            return Ok(());
        };
        writer.finish().map_err(self.mcap_error())?;
        let mut buffered = writer.into_inner();
        buffered.flush().map_err(OutputError::io(&self.path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_support::scratch_dir;

    #[test]
    fn one_json_channel_per_group_with_simulation_time_as_log_time() {
        let dir = scratch_dir("mcap-groups");
        let path = dir.join("run.mcap");
        let channels = [
            ChannelInfo::new("PtfmSurge", "m", "platform"),
            ChannelInfo::new("B1HdSFzi", "N", "hydro"),
            ChannelInfo::new("PtfmPitch", "deg", "platform"),
        ];
        let mut w = McapWriter::create(&path).unwrap();
        w.begin(&channels).unwrap();
        let n_rows = 400;
        for k in 0..n_rows {
            let t = 0.05 * k as f64;
            w.row(t, &[t, 6.2e7 + t, if k == 3 { f64::NAN } else { -t }])
                .unwrap();
        }
        w.finish().unwrap();

        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes)
            .unwrap()
            .expect("a finished file has a summary");
        let topics: Vec<_> = summary.channels.values().map(|c| c.topic.clone()).collect();
        assert_eq!(topics.len(), 2);
        assert!(
            topics.contains(&"/platform".to_string()) && topics.contains(&"/hydro".to_string())
        );
        for c in summary.channels.values() {
            let schema = c.schema.as_ref().unwrap();
            assert_eq!(schema.encoding, "jsonschema");
            assert_eq!(c.message_encoding, "json");
        }

        let mut count = 0;
        for message in mcap::MessageStream::new(&bytes).unwrap() {
            let message = message.unwrap();
            let json: serde_json::Value = serde_json::from_slice(&message.data).unwrap();
            let t = json["Time"].as_f64().unwrap();
            assert_eq!(message.log_time, (t * 1e9).round() as u64);
            if message.channel.topic == "/platform" {
                assert_eq!(json["PtfmSurge"].as_f64().unwrap(), t);
                if message.sequence == 3 {
                    assert!(json["PtfmPitch"].is_null());
                } else {
                    assert_eq!(json["PtfmPitch"].as_f64().unwrap(), -t);
                }
                assert_eq!(message.channel.metadata["PtfmPitch"], "deg");
            } else {
                assert_eq!(json["B1HdSFzi"].as_f64().unwrap(), 6.2e7 + t);
            }
            count += 1;
        }
        assert_eq!(count, 2 * n_rows);
    }

    #[test]
    fn duplicate_channel_in_a_group_is_refused() {
        let dir = scratch_dir("mcap-dup");
        let mut w = McapWriter::create(dir.join("d.mcap")).unwrap();
        let err = w
            .begin(&[
                ChannelInfo::new("PtfmSurge", "m", "platform"),
                ChannelInfo::new("PtfmSurge", "m", "platform"),
            ])
            .unwrap_err();
        assert!(err.to_string().contains("appears twice"), "{err}");
    }
}
