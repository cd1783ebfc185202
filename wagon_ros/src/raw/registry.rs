//! Registry of raw endpoints by node, for `ros_discovery_info` (see the module docs of
//! [`crate::raw`], "Belonging to a node").

use std::sync::Mutex;

use ros2_client::dds::rustdds::RTPSEntity;
use ros2_client::entities_info::{NodeEntitiesInfo, ParticipantEntitiesInfo};
use ros2_client::{Context, Gid, Node, NodeName};

#[derive(Debug, Clone)]
struct RawEndpoint {
    participant: Gid,
    namespace: String,
    name: String,
    gid: Gid,
    reader: bool,
}

static REGISTRY: Mutex<Vec<RawEndpoint>> = Mutex::new(Vec::new());

/// Removes its endpoint from the registry when dropped.
#[derive(Debug)]
pub(super) struct Registration(Gid);

impl Registration {
    pub(super) fn new(context: &Context, node: &Node, gid: Gid, reader: bool) -> Registration {
        let participant = Gid::from(context.domain_participant().guid());
        let fqn = node.fully_qualified_name();
        let name = fqn.rsplit('/').next().unwrap_or_default().to_string();
        let entry = RawEndpoint {
            participant,
            namespace: node.namespace().to_string(),
            name,
            gid,
            reader,
        };
        REGISTRY
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(entry);
        Registration(gid)
    }

    /// Registers `gid` under the same node as this endpoint (the big-endian writer of a
    /// publisher, beside its little-endian one); `None` if this endpoint is gone.
    pub(super) fn same_node(&self, gid: Gid) -> Option<Registration> {
        let mut registry = REGISTRY.lock().unwrap_or_else(|e| e.into_inner());
        let mut entry = registry.iter().find(|e| e.gid == self.0).cloned()?;
        entry.gid = gid;
        registry.push(entry);
        Some(Registration(gid))
    }
}

impl Drop for Registration {
    fn drop(&mut self) {
        REGISTRY
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .retain(|e| e.gid != self.0);
    }
}

/// `entities` with the raw readers and writers of its participant added to their nodes.
pub fn with_raw_endpoints(entities: &ParticipantEntitiesInfo) -> ParticipantEntitiesInfo {
    let mut nodes: Vec<NodeEntitiesInfo> = entities.nodes().clone();
    let registry = REGISTRY.lock().unwrap_or_else(|e| e.into_inner());
    for e in registry.iter().filter(|e| e.participant == entities.gid()) {
        let i = match nodes
            .iter()
            .position(|n| n.namespace() == e.namespace && n.name() == e.name)
        {
            Some(i) => i,
            None => match NodeName::new(&e.namespace, &e.name) {
                Ok(name) => {
                    nodes.push(NodeEntitiesInfo::new(name));
                    nodes.len() - 1
                }
                Err(_) => continue,
            },
        };
        if e.reader {
            nodes[i].add_reader(e.gid);
        } else {
            nodes[i].add_writer(e.gid);
        }
    }
    ParticipantEntitiesInfo::new(entities.gid(), nodes)
}

/// What this process should publish on `ros_discovery_info`: the context's
/// [`Context::participant_entities_info`] plus the raw readers and writers created with a node,
/// listed under that node (so `ros2 node info` shows them).
///
/// Whatever re-publishes the participant's entities (wagon_ros's node announcer) must publish
/// this instead of `context.participant_entities_info()` for raw endpoints to appear under
/// their node; publishing it from a second writer would make peers flip between the two.
pub fn participant_entities_info(context: &Context) -> ParticipantEntitiesInfo {
    with_raw_endpoints(&context.participant_entities_info())
}

#[cfg(test)]
mod tests {
    use ros2_client::dds::rustdds::GUID;

    use super::*;

    #[test]
    fn raw_endpoints_join_their_node() {
        let participant = Gid::from(GUID::from_bytes([7; 16]));
        let other = Gid::from(GUID::from_bytes([8; 16]));
        let g = |b: u8| Gid::from(GUID::from_bytes([b; 16]));
        let push = |participant, namespace: &str, name: &str, gid, reader| {
            REGISTRY.lock().unwrap().push(RawEndpoint {
                participant,
                namespace: namespace.into(),
                name: name.into(),
                gid,
                reader,
            });
            Registration(gid)
        };
        let _a = push(participant, "/", "wagon_recorder", g(1), true);
        let _b = push(participant, "/", "wagon_recorder", g(2), false);
        let _c = push(participant, "/ns", "other_node", g(3), true);
        let _d = push(other, "/", "wagon_recorder", g(4), true);
        let mut recorder = NodeEntitiesInfo::new(NodeName::new("/", "wagon_recorder").unwrap());
        recorder.add_writer(g(9));
        let info = ParticipantEntitiesInfo::new(participant, vec![recorder]);
        let merged = with_raw_endpoints(&info);
        assert_eq!(merged.gid(), participant);
        let nodes = merged.nodes();
        assert_eq!(nodes.len(), 2);
        let json = |n: &NodeEntitiesInfo| serde_json::to_value(n).unwrap();
        let r = json(&nodes[0]);
        assert_eq!(r["node_name"], "wagon_recorder");
        assert_eq!(r["reader_gid_seq"].as_array().unwrap().len(), 1);
        assert_eq!(r["writer_gid_seq"].as_array().unwrap().len(), 2);
        let o = json(&nodes[1]);
        assert_eq!(o["node_namespace"], "/ns");
        assert_eq!(o["node_name"], "other_node");
        drop(_a);
        drop(_c);
        let merged = with_raw_endpoints(&info);
        assert_eq!(merged.nodes().len(), 1);
        assert_eq!(
            json(&merged.nodes()[0])["reader_gid_seq"]
                .as_array()
                .unwrap()
                .len(),
            0
        );
    }
}
