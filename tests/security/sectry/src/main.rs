//! Two ros2-client participants with (or without) DDS Security: `sectry pub|sub DOMAIN [ENCLAVE_DIR]`.
//! pub publishes std_msgs/String "hello N" on /sec_test every 100 ms for 15 s; sub counts what it
//! receives in 15 s and prints `received N`.
use std::time::{Duration, Instant};

use ros2_client::{
    qos::{Durability, History, WhenFull},
    Context, ContextOptions, MessageTypeName, Name, NodeName, NodeOptions, QosProfile,
};

fn main() {
    env_logger::init();
    let args: Vec<String> = std::env::args().collect();
    let role = args[1].as_str();
    let domain: u16 = args[2].parse().unwrap();
    let mut options = ContextOptions::new().domain_id(domain);
    if let Some(dir) = args.get(3) {
        options = options.enable_security(dir, String::new());
    }
    let context = match Context::with_options(options) {
        Ok(c) => c,
        Err(e) => {
            println!("context error: {e:?}");
            std::process::exit(2);
        }
    };
    let mut node = context
        .new_node(NodeName::new("/", &format!("sec_{role}")).unwrap(), NodeOptions::new())
        .unwrap();
    let qos = QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 });
    let topic = node
        .create_topic(&Name::new("/", "sec_test").unwrap(), MessageTypeName::new("std_msgs", "String"), &qos)
        .unwrap();
    let end = Instant::now() + Duration::from_secs(15);
    match role {
        "pub" => {
            let p = node.create_publisher::<String>(&topic, None).unwrap();
            let mut n = 0;
            while Instant::now() < end {
                n += 1;
                if let Err(e) = p.publish(format!("hello {n}")) {
                    println!("publish error: {e:?}");
                }
                std::thread::sleep(Duration::from_millis(100));
            }
            println!("published {n}");
        }
        _ => {
            let s = node.create_subscription::<String>(&topic, None).unwrap();
            let mut got = 0;
            let mut first = None;
            while Instant::now() < end {
                match s.take() {
                    Ok(Some((m, _))) => {
                        got += 1;
                        first.get_or_insert(m);
                    }
                    Ok(None) => std::thread::sleep(Duration::from_millis(5)),
                    Err(e) => println!("take error: {e:?}"),
                }
            }
            println!("received {got} (first {first:?})");
        }
    }
}
