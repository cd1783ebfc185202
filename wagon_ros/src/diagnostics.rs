//! Publishing a node's refused-input counts ([`wagon_msgs::faults::Faults`]) on `/diagnostics`.

use std::sync::Arc;
use std::time::Duration;

use ros2_client::Publisher;
use wagon_msgs::faults::{wall_time, Faults, Throttle};
use wagon_msgs::msg::DiagnosticArray;

/// Publishes [`Faults::message`], stamped with the system time, once.
pub async fn publish(
    faults: &Faults,
    publisher: &Publisher<DiagnosticArray>,
) -> Result<(), String> {
    publisher
        .async_publish(faults.message(wall_time()))
        .await
        .map_err(|e| format!("cannot publish /diagnostics: {e:?}"))
}

/// [`publish`] now and then once per second of wall time; runs until dropped (spawn it on the
/// node's executor).
pub fn publish_every(
    faults: &Faults,
    publisher: Arc<Publisher<DiagnosticArray>>,
) -> impl std::future::Future<Output = ()> + Send + 'static {
    let faults = faults.clone();
    async move {
        let mut failed = Throttle::default();
        loop {
            if let Err(e) = publish(&faults, &publisher).await {
                failed.warn("publish", e);
            }
            smol::Timer::after(Duration::from_secs(1)).await;
        }
    }
}
