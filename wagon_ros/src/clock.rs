//! Following `/clock` (`rosgraph_msgs/msg/Clock`) for `use_sim_time`.
//!
//! ros2-client's own spinner subscribes `/clock` as `builtin_interfaces/msg/Time`, which a
//! standard publisher (type `rosgraph_msgs/msg/Clock`) does not match, so its
//! `Node::time_now()` never sees simulated time. [`SimClock`] is fed by a subscription of the
//! standard type instead.

use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll, Waker};

use futures::StreamExt;
use ros2_client::{Name, Node, Subscription};

use crate::qos::{clock_follow_qos, TopicQos};
use crate::Error;
use wagon_msgs::msg::{Clock, Time};
use wagon_msgs::topics::CLOCK;

#[derive(Default)]
struct State {
    latest: Option<Time>,
    wakers: Vec<Waker>,
}

/// The latest simulation time seen on `/clock`, shared (cheap to clone).
#[derive(Clone, Default)]
pub struct SimClock {
    state: Arc<Mutex<State>>,
}

impl std::fmt::Debug for SimClock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimClock")
            .field("now", &self.now())
            .finish()
    }
}

impl SimClock {
    /// A clock that has not seen `/clock` yet.
    pub fn new() -> SimClock {
        SimClock::default()
    }

    /// The latest time received, `None` before the first `/clock` message.
    pub fn now(&self) -> Option<Time> {
        self.state.lock().unwrap().latest
    }

    /// The latest time, or zero before the first message (what rclpy's ROS clock reads).
    pub fn now_or_zero(&self) -> Time {
        self.now().unwrap_or(Time::ZERO)
    }

    /// Sets the time and wakes waiters (the follower task does this; tests may too).
    pub fn set(&self, t: Time) {
        let wakers = {
            let mut s = self.state.lock().unwrap();
            s.latest = Some(t);
            std::mem::take(&mut s.wakers)
        };
        wakers.into_iter().for_each(Waker::wake);
    }

    /// Resolves with the time once it is at least `t`.
    pub fn wait_until(&self, t: Time) -> impl Future<Output = Time> + Send + 'static {
        self.wait_for(move |now| now >= t)
    }

    /// Resolves with the first time different from `last` (any time at all when `last` is
    /// `None`).
    pub fn changed(&self, last: Option<Time>) -> impl Future<Output = Time> + Send + 'static {
        self.wait_for(move |now| Some(now) != last)
    }

    fn wait_for<F>(&self, pred: F) -> WaitFor<F>
    where
        F: Fn(Time) -> bool + Send + Unpin + 'static,
    {
        WaitFor {
            clock: self.clone(),
            pred,
        }
    }

    /// Subscribes `node` to `/clock` (as resolved after remapping: pass `topic`) with
    /// [`clock_follow_qos`] and returns the clock with the task that feeds it; spawn the task
    /// on the node's executor. The task ends when the subscription
    /// fails.
    pub fn follow(
        node: &mut Node,
        topic: &str,
    ) -> Result<(SimClock, impl Future<Output = ()> + Send + 'static), Error> {
        let sub = subscribe_clock(node, topic)?;
        let clock = SimClock::new();
        let feed = follow_clock(sub, clock.clone());
        Ok((clock, feed))
    }
}

struct WaitFor<F> {
    clock: SimClock,
    pred: F,
}

impl<F: Fn(Time) -> bool + Unpin> Future for WaitFor<F> {
    type Output = Time;
    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Time> {
        let mut s = self.clock.state.lock().unwrap();
        match s.latest {
            Some(t) if (self.pred)(t) => Poll::Ready(t),
            _ => {
                if !s.wakers.iter().any(|w| w.will_wake(cx.waker())) {
                    s.wakers.push(cx.waker().clone());
                }
                Poll::Pending
            }
        }
    }
}

/// A `/clock` subscription of the standard type, with [`clock_follow_qos`].
pub fn subscribe_clock(node: &mut Node, topic: &str) -> Result<Subscription<Clock>, Error> {
    let name = Name::parse(topic).map_err(|e| Error::Name(format!("{topic}: {e:?}")))?;
    let t = node
        .create_topic(
            &name,
            crate::qos::message_type_name::<Clock>(),
            &CLOCK.qos(),
        )
        .map_err(|e| Error::Dds(format!("topic {topic}: {e}")))?;
    node.create_subscription::<Clock>(&t, Some(clock_follow_qos()))
        .map_err(|e| Error::Dds(format!("subscription {topic}: {e}")))
}

/// Feeds `clock` from `sub` until the subscription fails.
pub async fn follow_clock(sub: Subscription<Clock>, clock: SimClock) {
    let mut stream = Box::pin(sub.async_stream());
    while let Some(msg) = stream.next().await {
        match msg {
            Ok((c, _info)) => clock.set(c.clock),
            Err(e) => log::warn!("/clock receive error: {e:?}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waits_until_time_reached() {
        let clock = SimClock::new();
        assert_eq!(clock.now(), None);
        assert_eq!(clock.now_or_zero(), Time::ZERO);
        let c2 = clock.clone();
        let waiter =
            std::thread::spawn(move || smol::block_on(c2.wait_until(Time::from_nanos(3_000_000))));
        for k in 1..=3 {
            std::thread::sleep(std::time::Duration::from_millis(20));
            clock.set(Time::from_step(k, 1_000_000));
        }
        assert_eq!(waiter.join().unwrap(), Time::from_nanos(3_000_000));
        assert_eq!(
            smol::block_on(clock.changed(None)),
            Time::from_nanos(3_000_000)
        );
    }
}
