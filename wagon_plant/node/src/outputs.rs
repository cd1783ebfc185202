//! What the plant publishes: the messages of a step ([`StepMessages`], built as the simulated bag
//! builds them), `/ride/comfort`, and the `/diagnostics` status of a tripped divergence guard
//! ([`divergence_status`]).

use ride_comfort::PeriodicComfort;
use wagon_msgs::msg::{
    Clock, DiagnosticArray, DiagnosticStatus, Header, Imu, JointState, KeyValue, Time,
    WrenchStamped,
};
use wagon_msgs::step::StepMessages;
use wagon_msgs::{topics, wire};
use wagon_plant::{seconds, Divergence, OnDivergence, Plant, BODY_NAMES, BOGIE, COACH};
use wagon_ros::ros2_client::Publisher;

/// The publishers of a step's messages.
pub struct Outputs {
    pub clock: Publisher<Clock>,
    pub state: Publisher<JointState>,
    pub coach: Publisher<Imu>,
    pub bogie: Publisher<Imu>,
    pub force: Publisher<WrenchStamped>,
}

impl Outputs {
    /// Publishes everything of the current step, stamped `stamp`, in the order of
    /// [`StepMessages::TOPICS`]: first what the peers answer to (`/clock` for the track, the
    /// coach accelerometer for the controller), so they start early.
    pub async fn publish(&self, plant: &Plant, stamp: Time) -> Result<(), String> {
        let m = StepMessages::new(stamp, &plant.motion(), plant.applied_force());
        let failed =
            |topic: &str, e: &dyn std::fmt::Debug| format!("cannot publish {topic}: {e:?}");
        self.clock
            .async_publish(m.clock)
            .await
            .map_err(|e| failed(topics::CLOCK.name, &e))?;
        self.coach
            .async_publish(m.coach)
            .await
            .map_err(|e| failed(topics::COACH_ACCELEROMETER.name, &e))?;
        self.state
            .async_publish(m.state)
            .await
            .map_err(|e| failed(topics::WAGON_STATE.name, &e))?;
        self.bogie
            .async_publish(m.bogie)
            .await
            .map_err(|e| failed(topics::BOGIE_ACCELEROMETER.name, &e))?;
        self.force
            .async_publish(m.force)
            .await
            .map_err(|e| failed(topics::ACTUATOR_FORCE.name, &e))?;
        Ok(())
    }
}

/// `/ride/comfort`: running comfort figures of the coach and the bogie accelerometers (the samples
/// the plant publishes, one per control step), published once per second of sim time.
pub struct ComfortMonitor {
    figures: PeriodicComfort,
    publisher: Publisher<DiagnosticArray>,
}

impl ComfortMonitor {
    /// `None` (with a warning) when the control rate is too low for the Wk filter.
    pub fn new(
        publisher: Publisher<DiagnosticArray>,
        sample_rate_hz: f64,
        window_s: f64,
    ) -> Result<Option<ComfortMonitor>, String> {
        let bodies = [BODY_NAMES[COACH], BODY_NAMES[BOGIE]];
        match PeriodicComfort::new(
            &bodies,
            sample_rate_hz,
            window_s,
            wire::RIDE_COMFORT_PERIOD_NS,
        ) {
            Ok(figures) => Ok(Some(ComfortMonitor { figures, publisher })),
            Err(ride_comfort::ComfortError::SampleRateTooLow { .. }) => {
                log::warn!(
                    "{}: not published: the control rate {sample_rate_hz} Hz is too low for the ISO 2631-1 Wk filter",
                    topics::RIDE_COMFORT.name
                );
                Ok(None)
            }
            Err(e) => Err(format!("parameter `comfort_window`: {e}")),
        }
    }

    /// Adds step `stamp_ns`'s accelerations and publishes once a whole second of sim time is done.
    pub async fn sample(&mut self, plant: &Plant, stamp_ns: u64) -> Result<(), String> {
        let a = plant.motion().acceleration;
        let (due, refused) = self.figures.push(stamp_ns, &[a[COACH], a[BOGIE]]);
        for (body, e) in refused {
            log::warn!(
                "{}: {body} sample at t = {} s left out: {e}",
                topics::RIDE_COMFORT.name,
                seconds(stamp_ns)
            );
        }
        let Some(bodies) = due else {
            return Ok(());
        };
        self.publisher
            .async_publish(wire::ride_comfort_message(
                Time::from_nanos(stamp_ns),
                &bodies,
            ))
            .await
            .map_err(|e| format!("cannot publish {}: {e:?}", topics::RIDE_COMFORT.name))
    }
}

/// The `/diagnostics` message of node `node` (its fully qualified name) whose divergence guard
/// tripped with `divergence`, handled by `on_divergence`, stamped `stamp`: one status at ERROR
/// level named `<node>: divergence`, with the body, quantity, value, bound, step and time.
pub fn divergence_status(
    node: &str,
    divergence: &Divergence,
    on_divergence: OnDivergence,
    stamp: Time,
) -> DiagnosticArray {
    let d = divergence;
    let outcome = match on_divergence {
        OnDivergence::Stop => "run stopped",
        OnDivergence::Passive => "actuator force zero, continuing passive",
    };
    DiagnosticArray {
        header: Header::new(stamp, ""),
        status: vec![DiagnosticStatus {
            level: DiagnosticStatus::ERROR,
            name: format!("{node}: divergence"),
            message: format!("the closed loop diverged: {d}; {outcome}"),
            hardware_id: node.to_owned(),
            values: vec![
                KeyValue::new("body", d.body),
                KeyValue::new("quantity", d.quantity.name()),
                KeyValue::new("value", d.value.to_string()),
                KeyValue::new("bound", d.bound.to_string()),
                KeyValue::new("unit", d.quantity.unit()),
                KeyValue::new("step", d.step.to_string()),
                KeyValue::new("time_s", d.time.to_string()),
                KeyValue::new("on_divergence", on_divergence.name()),
            ],
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wagon_plant::Quantity;

    #[test]
    fn a_divergence_is_an_error_status_naming_the_body_and_the_step() {
        let d = Divergence {
            body: "bogie",
            quantity: Quantity::Displacement,
            value: 10.03,
            bound: 10.0,
            step: 5741,
            time: 5.741,
        };
        let m = divergence_status(
            "/wagon_plant",
            &d,
            OnDivergence::Passive,
            Time::from_nanos(7),
        );
        let s = &m.status[0];
        assert_eq!(s.level, DiagnosticStatus::ERROR);
        assert_eq!(s.name, "/wagon_plant: divergence");
        assert!(
            s.message.contains("bogie displacement") && s.message.contains("step 5741"),
            "{}",
            s.message
        );
        let value = |k: &str| s.values.iter().find(|v| v.key == k).unwrap().value.clone();
        assert_eq!(
            (value("body"), value("step"), value("on_divergence")),
            ("bogie".into(), "5741".into(), "passive".into())
        );
    }
}
