//! `wagon simulate --bag DIR`: the bag `wagon run` would record, written from the in-process run.
//!
//! Every topic of a run, each message encoded as the nodes encode it (`wagon_msgs::wire`, CDR;
//! a step's own messages by `wagon_msgs::step::StepMessages`, as the plant node builds them) in
//! the order the nodes publish a step (`/clock`, `/coach/accelerometer`, `/wagon/state`,
//! `/bogie/accelerometer`, `/actuator/force`, then the answers `/track/irregularity` and
//! `/actuator/force_command`, and `/ride/comfort` once per sim second), so `wagon_bag analyze`
//! and any rosbag2 reader see what a DDS run gives. There is no receive time: log and publish time
//! are the wall time the writing started plus the message's sim time.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ride_comfort::PeriodicComfort;
use wagon_bag::{BagWriter, Compression, TopicId, TopicSpec, WriterOptions};
use wagon_msgs::msg::Time;
use wagon_msgs::step::StepMessages;
use wagon_msgs::topics::{self, TopicInfo, BODY_NAMES};
use wagon_msgs::wire;
use wagon_plant::{Coupling, BOGIE, COACH};

use crate::run::{bag_dir, run_info};
use crate::scenario::Scenario;
use crate::simulate::RunTrace;

/// Writes the bag of `trace` to `out_dir/<run>/bag/` (replacing one left there) and returns its
/// directory.
pub fn write_bag(
    scenario: &Scenario,
    trace: &RunTrace,
    out_dir: &Path,
    compression: Compression,
) -> Result<PathBuf, String> {
    let dir = bag_dir(out_dir, &trace.run.name);
    let mut writer = BagWriter::create(
        &dir,
        WriterOptions {
            overwrite: true,
            compression,
            flush_interval: None,
            custom_data: run_info(scenario, &trace.run).to_custom_data(),
            ..WriterOptions::default()
        },
    )
    .map_err(|e| e.to_string())?;
    let controlled = trace.run.coupling != Coupling::Passive;
    let mut wanted: Vec<TopicInfo> = vec![
        topics::CLOCK.info(),
        topics::COACH_ACCELEROMETER.info(),
        topics::WAGON_STATE.info(),
        topics::BOGIE_ACCELEROMETER.info(),
        topics::ACTUATOR_FORCE.info(),
        topics::TRACK_IRREGULARITY.info(),
    ];
    if controlled {
        wanted.push(topics::ACTUATOR_FORCE_COMMAND.info());
    }
    wanted.push(topics::RIDE_COMFORT.info());
    let mut ids: BTreeMap<&str, TopicId> = BTreeMap::new();
    for t in &wanted {
        ids.insert(
            t.name,
            writer
                .add_topic(TopicSpec::wagon(t))
                .map_err(|e| e.to_string())?,
        );
    }
    let mut comfort = PeriodicComfort::new(
        &[BODY_NAMES[COACH], BODY_NAMES[BOGIE]],
        trace.sample_rate(),
        ride_comfort::DEFAULT_COMFORT_WINDOW_S,
        wire::RIDE_COMFORT_PERIOD_NS,
    )
    .ok();
    let origin = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    let encode = |e: wagon_ros::Error| format!("{}: cannot encode a message: {e}", dir.display());
    for s in &trace.samples {
        let stamp_ns = trace.clock.stamp_ns(s.step);
        let stamp = Time::from_nanos(stamp_ns);
        let m = &s.motion;
        let step = StepMessages::new(stamp, m, s.applied_force);
        let mut messages: Vec<(&str, Vec<u8>)> = vec![
            (
                topics::CLOCK.name,
                wagon_ros::raw::serialize(&step.clock).map_err(encode)?,
            ),
            (
                topics::COACH_ACCELEROMETER.name,
                wagon_ros::raw::serialize(&step.coach).map_err(encode)?,
            ),
            (
                topics::WAGON_STATE.name,
                wagon_ros::raw::serialize(&step.state).map_err(encode)?,
            ),
            (
                topics::BOGIE_ACCELEROMETER.name,
                wagon_ros::raw::serialize(&step.bogie).map_err(encode)?,
            ),
            (
                topics::ACTUATOR_FORCE.name,
                wagon_ros::raw::serialize(&step.force).map_err(encode)?,
            ),
            (
                topics::TRACK_IRREGULARITY.name,
                wagon_ros::raw::serialize(&wire::rail_heights_message(stamp, s.rail_heights))
                    .map_err(encode)?,
            ),
        ];
        if controlled {
            messages.push((
                topics::ACTUATOR_FORCE_COMMAND.name,
                wagon_ros::raw::serialize(&wire::force_message(stamp, s.force_command))
                    .map_err(encode)?,
            ));
        }
        if let Some(c) = comfort.as_mut() {
            if let (Some(bodies), _) =
                c.push(stamp_ns, &[m.acceleration[COACH], m.acceleration[BOGIE]])
            {
                messages.push((
                    topics::RIDE_COMFORT.name,
                    wagon_ros::raw::serialize(&wire::ride_comfort_message(stamp, &bodies))
                        .map_err(encode)?,
                ));
            }
        }
        let at = origin + stamp_ns;
        for (topic, mut data) in messages {
            // RustDDS sends serialized payloads padded with zeros to a multiple of 4 bytes, and
            // the recorder stores them as received: pad the same way, so the bags are equal.
            data.resize(data.len().next_multiple_of(4), 0);
            writer
                .write(ids[topic], at, at, &data)
                .map_err(|e| e.to_string())?;
        }
    }
    writer.finish().map_err(|e| e.to_string())?;
    Ok(dir)
}
