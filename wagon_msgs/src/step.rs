//! The messages the plant publishes for one step (docs/DESIGN.md section 8), built once for the
//! plant node and for the simulated bag, so that both give the same bytes.

use wagon_plant::{BodyMotion, BOGIE, COACH};

use crate::msg::{Clock, Imu, JointState, Time, WrenchStamped};
use crate::{topics, wire};

/// What the plant publishes for step k, all stamped t_k: `/clock`, `/coach/accelerometer`,
/// `/wagon/state`, `/bogie/accelerometer`, `/actuator/force`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepMessages {
    /// `/clock`: clock = t_k.
    pub clock: Clock,
    /// `/coach/accelerometer`: the mean coach acceleration over the period that ended at t_k,
    /// frame `coach`.
    pub coach: Imu,
    /// `/wagon/state`: the six bodies' displacements and velocities at t_k, frame `track`.
    pub state: JointState,
    /// `/bogie/accelerometer`: as the coach's, frame `bogie`.
    pub bogie: Imu,
    /// `/actuator/force`: the force applied now, N, frame `coach`.
    pub force: WrenchStamped,
}

impl StepMessages {
    /// The messages of the step of `stamp` with the plant's `motion` at it and the actuator
    /// force it applies.
    pub fn new(stamp: Time, motion: &BodyMotion, applied_force: f64) -> StepMessages {
        StepMessages {
            clock: Clock { clock: stamp },
            coach: wire::accelerometer_message(
                stamp,
                wire::COACH_FRAME,
                motion.acceleration[COACH],
            ),
            state: wire::wagon_state_message(stamp, motion.displacement, motion.velocity),
            bogie: wire::accelerometer_message(
                stamp,
                wire::BOGIE_FRAME,
                motion.acceleration[BOGIE],
            ),
            force: wire::force_message(stamp, applied_force),
        }
    }

    /// The topics of the messages, in the order the plant publishes them: first what the peers
    /// answer to (`/clock` for the track, the coach accelerometer for the controller), so that
    /// they start early.
    pub const TOPICS: [&'static str; 5] = [
        topics::CLOCK.name,
        topics::COACH_ACCELEROMETER.name,
        topics::WAGON_STATE.name,
        topics::BOGIE_ACCELEROMETER.name,
        topics::ACTUATOR_FORCE.name,
    ];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_messages_carry_the_stamp_the_motion_and_the_frames() {
        let mut motion = BodyMotion::default();
        for i in 0..6 {
            motion.displacement[i] = 0.1 * i as f64;
            motion.velocity[i] = -(i as f64);
            motion.acceleration[i] = 10.0 + i as f64;
        }
        let stamp = Time::from_nanos(5_001_000_000);
        let m = StepMessages::new(stamp, &motion, 1234.5);
        assert_eq!(m.clock.clock, stamp);
        assert_eq!(
            wire::parse_accelerometer("c", &m.coach).unwrap(),
            (5_001_000_000, 10.0)
        );
        assert_eq!(m.coach.header.frame_id, wire::COACH_FRAME);
        assert_eq!(
            wire::parse_accelerometer("b", &m.bogie).unwrap(),
            (5_001_000_000, 11.0)
        );
        assert_eq!(m.bogie.header.frame_id, wire::BOGIE_FRAME);
        let (s, x, v) = wire::parse_wagon_state(&m.state).unwrap();
        assert_eq!(
            (s, x, v),
            (5_001_000_000, motion.displacement, motion.velocity)
        );
        assert_eq!(m.state.header.frame_id, wire::TRACK_FRAME);
        assert_eq!(
            wire::parse_force("f", &m.force).unwrap(),
            (5_001_000_000, 1234.5)
        );
        assert_eq!(m.force.header.frame_id, wire::COACH_FRAME);
        assert_eq!(StepMessages::TOPICS[0], topics::CLOCK.name);
    }
}
