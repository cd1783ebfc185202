//! Publishes `--count` small messages (`rosgraph_msgs/msg/Clock`, 12 bytes serialized; the stamp
//! of message i is i ns, so a bag shows loss and order at a glance) on `--topic` at `--rate`
//! messages per second (0: as fast as the reliable writer allows), for the recorder benchmark
//! (tests/bench/bags.sh). Waits for a subscriber first; prints one JSON line when done.
//!
//! Opens DDS: run it only inside a private network namespace (tests/bench/bags.sh does).

use std::time::{Duration, Instant};

use clap::Parser;
use wagon_msgs::msg::{Clock, Time};
use wagon_ros::raw::{discover_topics, serialize, RawPublisher};
use wagon_ros::ros2_client::qos::{Durability, History, WhenFull};
use wagon_ros::ros2_client::QosProfile;

#[derive(Parser)]
struct Args {
    #[arg(long, default_value = "/bench/flood")]
    topic: String,
    #[arg(long, default_value_t = 1_000_000)]
    count: u64,
    /// Messages per second; 0: unpaced.
    #[arg(long, default_value_t = 100_000.0)]
    rate: f64,
    /// Give up waiting for a subscriber after this long, s.
    #[arg(long, default_value_t = 30.0)]
    wait: f64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let context = wagon_ros::RosEnv::from_env()?.context_for("/flood_publisher")?;
    // Reliable keep-all: the writer waits for the recorder's acknowledgements (RustDDS's send
    // window, 8192 samples) instead of running ahead of it and dropping what it has not taken,
    // so a lost message is the recorder's. (A keep-last writer does not wait for a subscriber:
    // vendor/README.md.)
    let qos = QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Wait(Duration::from_secs(10)))
        .durability(Durability::Volatile)
        .history(History::KeepAll);
    let publisher =
        RawPublisher::new(&context, None, &args.topic, "rosgraph_msgs/msg/Clock", &qos)?;
    let give_up = Instant::now() + Duration::from_secs_f64(args.wait);
    while !discover_topics(&context)
        .iter()
        .any(|t| t.name == args.topic && t.subscription_count > 0)
    {
        if Instant::now() > give_up {
            return Err(format!("no subscriber of {} within {} s", args.topic, args.wait).into());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // Let the match complete on both sides before the first message.
    std::thread::sleep(Duration::from_millis(500));

    let started = Instant::now();
    let mut sent = 0u64;
    smol::block_on(async {
        while sent < args.count {
            let due = if args.rate > 0.0 {
                ((started.elapsed().as_secs_f64() * args.rate) as u64 + 1).min(args.count)
            } else {
                args.count
            };
            if sent >= due {
                smol::Timer::after(Duration::from_micros(100)).await;
                continue;
            }
            while sent < due {
                let data = serialize(&Clock {
                    clock: Time::from_nanos(sent),
                })?;
                publisher.async_publish_at(&data, None).await?;
                sent += 1;
            }
        }
        Ok::<(), Box<dyn std::error::Error>>(())
    })?;
    let elapsed = started.elapsed().as_secs_f64();
    println!(
        "{{\"published\": {sent}, \"seconds\": {elapsed:.3}, \"rate\": {:.0}}}",
        sent as f64 / elapsed
    );
    // Keep the writer up while the recorder acknowledges the last messages.
    std::thread::sleep(Duration::from_secs(2));
    Ok(())
}
