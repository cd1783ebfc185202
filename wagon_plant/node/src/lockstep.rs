//! Lockstep: waiting for the answers of one step (docs/DESIGN.md sections 3 and 8).
//!
//! The plant takes an answer only if its stamp is exactly that of the step it waits for; the
//! answer of a step it re-published, which comes again, is expected and not used again; other
//! stamps are refused by the [`StampGate`]. A lost peer (`on_peer_loss: continue`) is not waited
//! for: its fallback stands unless it answers this step, and then it rejoins.

use wagon_msgs::faults::{Reason, StampGate};
use wagon_plant::{seconds, PlantInputs};

use crate::peers::{Peers, FLAT_TRACK};

/// The answers of step `k` the plant has so far.
#[derive(Debug, Clone, PartialEq)]
pub struct StepWait {
    k: u64,
    stamp_ns: u64,
    needs_command: bool,
    /// The rail heights (or the flat track of a lost track node).
    pub rails: Option<[f64; 4]>,
    /// The force command (0 for a passive plant or a lost controller).
    pub command: Option<f64>,
}

impl StepWait {
    /// Step `k`, stamped `stamp_ns`, waits for the rails and, if `needs_command` (the coupling is
    /// not passive), the force command; a lost peer's fallback stands from the start.
    pub fn new(k: u64, stamp_ns: u64, needs_command: bool, peers: &Peers) -> StepWait {
        StepWait {
            k,
            stamp_ns,
            needs_command,
            rails: peers.rails.lost.then_some(FLAT_TRACK),
            command: (!needs_command || peers.command.lost).then_some(0.0),
        }
    }

    /// Whether the step has all its inputs.
    pub fn complete(&self) -> bool {
        self.rails.is_some() && self.command.is_some()
    }

    /// Rail heights stamped `stamp_ns` came. `Err`: refused, with the reason.
    pub fn rails(
        &mut self,
        gate: &mut StampGate,
        peers: &mut Peers,
        stamp_ns: u64,
        heights: [f64; 4],
    ) -> Result<(), (Reason, String)> {
        gate.check(stamp_ns, self.stamp_ns)?;
        if stamp_ns == self.stamp_ns && (self.rails.is_none() || peers.rails.lost) {
            peers.rails.rejoined(self.stamp_ns);
            self.rails = Some(heights);
        } else {
            log::debug!(
                "rail heights for t = {} s again (an answer of a re-published step)",
                seconds(stamp_ns)
            );
        }
        Ok(())
    }

    /// A force command stamped `stamp_ns` came. `Err`: refused, with the reason.
    pub fn command(
        &mut self,
        gate: &mut StampGate,
        peers: &mut Peers,
        stamp_ns: u64,
        force: f64,
    ) -> Result<(), (Reason, String)> {
        gate.check(stamp_ns, self.stamp_ns)?;
        if stamp_ns == self.stamp_ns
            && self.needs_command
            && (self.command.is_none() || peers.command.lost)
        {
            peers.command.rejoined(self.stamp_ns);
            self.command = Some(force);
        } else {
            log::debug!(
                "force command for t = {} s again (an answer of a re-published step)",
                seconds(stamp_ns)
            );
        }
        Ok(())
    }

    /// The step waited `timeout_s` without all its answers. With `continue_on_loss` the silent
    /// peers are lost and their fallbacks taken (the step is then complete); without, the error
    /// that stops the run, naming every silent node and topic.
    pub fn timed_out(
        &mut self,
        peers: &mut Peers,
        timeout_s: f64,
        continue_on_loss: bool,
    ) -> Result<(), String> {
        if continue_on_loss {
            if self.rails.is_none() {
                peers.rails.lose(self.k, self.stamp_ns, timeout_s);
                self.rails = Some(FLAT_TRACK);
            }
            if self.command.is_none() {
                peers.command.lose(self.k, self.stamp_ns, timeout_s);
                self.command = Some(0.0);
            }
            return Ok(());
        }
        let mut missing = Vec::new();
        if self.rails.is_none() {
            missing.push(peers.rails.source());
        }
        if self.command.is_none() {
            missing.push(peers.command.source());
        }
        Err(format!(
            "lockstep: no {} for step {} (t = {} s) within {timeout_s} s; is the node running?",
            missing.join(" and no "),
            self.k,
            seconds(self.stamp_ns),
        ))
    }

    /// The inputs the plant integrates the step with.
    pub fn inputs(&self) -> PlantInputs {
        PlantInputs {
            rail_heights: self.rails.unwrap_or_default(),
            force_command: self.command.unwrap_or_default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;
    const RAILS: [f64; 4] = [0.1, 0.2, 0.3, 0.4];

    fn gate() -> StampGate {
        StampGate::new(MS)
    }

    #[test]
    fn the_answers_of_the_step_complete_it() {
        let (mut rails, mut commands, mut peers) = (gate(), gate(), Peers::default());
        rails.offer(3 * MS);
        commands.offer(3 * MS);
        let mut w = StepWait::new(3, 3 * MS, true, &peers);
        assert!(!w.complete());
        w.rails(&mut rails, &mut peers, 3 * MS, RAILS).unwrap();
        assert!(!w.complete());
        w.command(&mut commands, &mut peers, 3 * MS, -5.0).unwrap();
        assert!(w.complete());
        assert_eq!(
            w.inputs(),
            PlantInputs {
                rail_heights: RAILS,
                force_command: -5.0
            }
        );
    }

    #[test]
    fn a_passive_plant_waits_for_the_rails_only_and_ignores_commands() {
        let (mut rails, mut commands, mut peers) = (gate(), gate(), Peers::default());
        rails.offer(0);
        commands.offer(0);
        let mut w = StepWait::new(0, 0, false, &peers);
        w.command(&mut commands, &mut peers, 0, 1e6).unwrap();
        assert_eq!(w.command, Some(0.0));
        w.rails(&mut rails, &mut peers, 0, RAILS).unwrap();
        assert!(w.complete());
        assert_eq!(w.inputs().force_command, 0.0);
    }

    #[test]
    fn the_answer_of_a_republished_step_is_taken_once_and_other_stamps_refused() {
        let (mut rails, mut peers) = (gate(), Peers::default());
        // Step 2 published twice (a resend), answered twice.
        rails.offer(2 * MS);
        rails.offer(2 * MS);
        let mut w = StepWait::new(2, 2 * MS, false, &peers);
        w.rails(&mut rails, &mut peers, 2 * MS, RAILS).unwrap();
        w.rails(&mut rails, &mut peers, 2 * MS, [9.0; 4]).unwrap();
        assert_eq!(w.rails, Some(RAILS));
        // Step 3: the echo of step 2 was used up, a third is a duplicate.
        rails.offer(3 * MS);
        let mut w = StepWait::new(3, 3 * MS, false, &peers);
        let (reason, _) = w.rails(&mut rails, &mut peers, 2 * MS, RAILS).unwrap_err();
        assert_eq!(reason, Reason::Duplicate);
        let (reason, what) = w.rails(&mut rails, &mut peers, 4 * MS, RAILS).unwrap_err();
        assert_eq!(reason, Reason::Future);
        assert!(what.contains("not reached yet"), "{what}");
        let (reason, _) = w
            .rails(&mut rails, &mut peers, 3 * MS + 1, RAILS)
            .unwrap_err();
        assert_eq!(reason, Reason::OffGrid);
        assert_eq!(w.rails, None);
    }

    #[test]
    fn a_timeout_stops_the_run_naming_the_silent_peers() {
        let (mut rails, mut peers) = (gate(), Peers::default());
        rails.offer(5 * MS);
        let mut w = StepWait::new(5, 5 * MS, true, &peers);
        let e = w.timed_out(&mut peers, 10.0, false).unwrap_err();
        assert_eq!(
            e,
            "lockstep: no /track/irregularity from /track_input and no /actuator/force_command \
             from /pid_controller for step 5 (t = 0.005 s) within 10 s; is the node running?"
        );
        w.rails(&mut rails, &mut peers, 5 * MS, RAILS).unwrap();
        let e = w.timed_out(&mut peers, 60.0, false).unwrap_err();
        assert_eq!(
            e,
            "lockstep: no /actuator/force_command from /pid_controller for step 5 (t = 0.005 s) \
             within 60 s; is the node running?"
        );
    }

    #[test]
    fn a_lost_peer_is_not_waited_for_and_rejoins_when_it_answers() {
        let (mut commands, mut peers) = (gate(), Peers::default());
        let mut w = StepWait::new(5, 5 * MS, true, &peers);
        w.rails = Some(RAILS);
        // on_peer_loss = continue: the controller is lost, the step goes on passive.
        w.timed_out(&mut peers, 10.0, true).unwrap();
        assert!(peers.command.lost && !peers.rails.lost);
        assert!(w.complete());
        assert_eq!(w.inputs().force_command, 0.0);
        // The next step does not wait for it...
        commands.offer(6 * MS);
        let mut w = StepWait::new(6, 6 * MS, true, &peers);
        assert_eq!(w.command, Some(0.0));
        // ...but takes its answer if it comes, and it rejoins.
        w.command(&mut commands, &mut peers, 6 * MS, 42.0).unwrap();
        assert_eq!(w.command, Some(42.0));
        assert!(!peers.command.lost);
        // A lost track node: a flat track.
        let mut peers = Peers::default();
        peers.rails.lost = true;
        assert_eq!(
            StepWait::new(7, 7 * MS, false, &peers).rails,
            Some(FLAT_TRACK)
        );
    }
}
