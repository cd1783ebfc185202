//! The standard parameter services (`ros2 param list/get/set/describe/dump`) for a node, with
//! declared, typed and validated parameters.
//!
//! Why not ros2-client's own? Its services run inside `Spinner::spin()`, and that spinner also
//! subscribes `/clock` as `builtin_interfaces/msg/Time`: the ROS graph then shows `/clock` with
//! two types, which makes `ros2 topic echo /clock` and `ros2 bag record` skip or refuse it.
//! This server answers the same six `rcl_interfaces` services (with ros2-client's public
//! `Server` API) and publishes `/parameter_events`, without the spinner.

use std::collections::BTreeMap;
use std::future::Future;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use futures::StreamExt;
use ros2_client::parameters::raw;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::rcl_interfaces::*;
use ros2_client::{
    MessageTypeName, Name, Node, ParameterValue, Publisher, QosProfile, Server, ServiceMapping,
    ServiceTypeName,
};

use crate::node::{Allowed, ParamDecl, USE_SIM_TIME};
use crate::params::ParamValue;
use crate::Error;

/// A check of a whole candidate parameter set (every value, after a set): `Err(reason)` refuses
/// the set, and the reason reaches `ros2 param set`. For rules across parameters.
pub type SetValidator =
    Arc<dyn Fn(&BTreeMap<String, ParamValue>) -> Result<(), String> + Send + Sync>;

struct Inner {
    fqn: String,
    decls: Vec<ParamDecl>,
    validator: std::sync::OnceLock<SetValidator>,
    values: Mutex<BTreeMap<String, ParamValue>>,
    version: AtomicU64,
    events: Publisher<raw::ParameterEvent>,
}

/// A node's parameters: the values, the rules, and the services that serve them (cheap to
/// clone; clones share the values).
#[derive(Clone)]
pub struct ParamServer {
    inner: Arc<Inner>,
}

impl std::fmt::Debug for ParamServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParamServer")
            .field("node", &self.inner.fqn)
            .field("values", &*self.inner.values.lock().unwrap())
            .finish()
    }
}

/// QoS of the parameter services (rmw's services default: reliable, volatile, keep last 10).
fn service_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// QoS of `/parameter_events` (rclcpp's `ParameterEventsQoS`: reliable, keep last 1000).
fn events_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1000 })
}

impl ParamServer {
    /// The parameters of `node` with the start `values` (from [`crate::node::resolve_params`];
    /// `use_sim_time` is added when missing).
    pub fn new(
        node: &mut Node,
        decls: &[ParamDecl],
        mut values: BTreeMap<String, ParamValue>,
    ) -> Result<ParamServer, Error> {
        values
            .entry(USE_SIM_TIME.to_string())
            .or_insert(ParamValue::Bool(false));
        let name = Name::new("/", "parameter_events").unwrap();
        let topic = node
            .create_topic(
                &name,
                MessageTypeName::new("rcl_interfaces", "ParameterEvent"),
                &events_qos(),
            )
            .map_err(|e| Error::Dds(format!("topic /parameter_events: {e}")))?;
        let events = node
            .create_publisher(&topic, Some(events_qos()))
            .map_err(|e| Error::Dds(format!("publisher /parameter_events: {e}")))?;
        Ok(ParamServer {
            inner: Arc::new(Inner {
                fqn: node.fully_qualified_name(),
                decls: decls.to_vec(),
                validator: std::sync::OnceLock::new(),
                values: Mutex::new(values),
                version: AtomicU64::new(0),
                events,
            }),
        })
    }

    /// A parameter's current value.
    pub fn get(&self, name: &str) -> Option<ParamValue> {
        self.inner.values.lock().unwrap().get(name).cloned()
    }

    /// All parameter names, sorted.
    pub fn names(&self) -> Vec<String> {
        self.inner.values.lock().unwrap().keys().cloned().collect()
    }

    /// Increases with every change, local or remote (cheap change detection).
    pub fn version(&self) -> u64 {
        self.inner.version.load(Ordering::SeqCst)
    }

    /// Whether `value` is acceptable for `name` (declared, same type, check passes).
    pub fn validate(&self, name: &str, value: &ParamValue) -> Result<(), String> {
        if name == USE_SIM_TIME {
            return match value {
                ParamValue::Bool(_) => Ok(()),
                other => Err(format!(
                    "parameter '{USE_SIM_TIME}' is of type boolean, not {} ({other})",
                    other.type_name()
                )),
            };
        }
        match self.inner.decls.iter().find(|d| d.name == name) {
            Some(d) if d.read_only => Err(format!(
                "parameter '{name}' of node {} is read-only: the node reads it at start only",
                self.inner.fqn
            )),
            Some(d) => d.validate(value),
            None => Err(format!(
                "node {} has no parameter '{name}' (undeclared parameters are not allowed)",
                self.inner.fqn
            )),
        }
    }

    /// Installs the check of whole candidate sets (once per server): every later set is refused
    /// unless the values it would leave pass it.
    pub fn set_validator(
        &self,
        validator: impl Fn(&BTreeMap<String, ParamValue>) -> Result<(), String> + Send + Sync + 'static,
    ) -> Result<(), Error> {
        self.inner
            .validator
            .set(Arc::new(validator))
            .map_err(|_| Error::Param(format!("{}: validator set twice", self.inner.fqn)))
    }

    /// Sets parameters all or nothing, as a remote set does (and publishes the change). Each
    /// value must pass its declaration, and the whole set the validator, if there is one.
    pub fn set_all(&self, params: &[(String, ParamValue)]) -> Result<(), String> {
        for (name, value) in params {
            self.validate(name, value)?;
        }
        let changed: Vec<raw::Parameter> = {
            let mut values = self.inner.values.lock().unwrap();
            if let Some(validator) = self.inner.validator.get() {
                let mut candidate = values.clone();
                for (name, value) in params {
                    candidate.insert(name.clone(), value.clone());
                }
                validator(&candidate)?;
            }
            params
                .iter()
                .map(|(name, value)| {
                    values.insert(name.clone(), value.clone());
                    raw::Parameter {
                        name: name.clone(),
                        value: ParameterValue::from(value.clone()).into(),
                    }
                })
                .collect()
        };
        self.inner.version.fetch_add(1, Ordering::SeqCst);
        let event = raw::ParameterEvent {
            stamp: ros2_client::builtin_interfaces::Time::now(),
            node: self.inner.fqn.clone(),
            new_parameters: vec![],
            changed_parameters: changed,
            deleted_parameters: vec![],
        };
        if let Err(e) = self.inner.events.publish(event) {
            log::warn!(
                "{}: /parameter_events publish failed: {e:?}",
                self.inner.fqn
            );
        }
        Ok(())
    }

    /// Sets one parameter (validated, published).
    pub fn set(&self, name: &str, value: ParamValue) -> Result<(), String> {
        self.set_all(&[(name.to_string(), value)])
    }

    /// A remote parameter (wire form) as a local one; `NotSet` (a delete) is refused.
    fn local_param(&self, p: raw::Parameter) -> Result<(String, ParamValue), String> {
        let value = ParamValue::try_from(ParameterValue::from(p.value)).map_err(|_| {
            format!(
                "parameter '{}' of node {} cannot be deleted",
                p.name, self.inner.fqn
            )
        })?;
        Ok((p.name, value))
    }

    fn raw_value(&self, name: &str) -> raw::ParameterValue {
        self.get(name)
            .map(ParameterValue::from)
            .unwrap_or(ParameterValue::NotSet)
            .into()
    }

    fn describe(&self, name: &str) -> raw::ParameterDescriptor {
        let decl = self.inner.decls.iter().find(|d| d.name == name);
        let (mut floating_point_range, mut integer_range) = (vec![], vec![]);
        match decl.and_then(|d| d.allowed.as_ref()) {
            Some(Allowed::Double { min, max, .. }) => {
                floating_point_range.push(raw::FloatingPointRange {
                    from_value: *min,
                    to_value: if max.is_finite() { *max } else { f64::MAX },
                    step: 0.0,
                })
            }
            Some(Allowed::Integer { min, max }) => integer_range.push(raw::IntegerRange {
                from_value: *min,
                to_value: *max,
                step: 0,
            }),
            _ => {}
        }
        let additional_constraints = decl.map(|d| d.constraint_text()).unwrap_or_default();
        let (ptype, description) = match self.get(name) {
            Some(v) => {
                let t = ParameterValue::from(v).to_parameter_type() as u8;
                let d = if name == USE_SIM_TIME {
                    "follow /clock (rosgraph_msgs/msg/Clock) instead of the system clock".into()
                } else {
                    self.inner
                        .decls
                        .iter()
                        .find(|d| d.name == name)
                        .map(|d| d.description.clone())
                        .unwrap_or_default()
                };
                (t, d)
            }
            None => (raw::ParameterType::NOT_SET, String::new()),
        };
        raw::ParameterDescriptor {
            name: name.to_string(),
            r#type: ptype,
            description,
            additional_constraints,
            read_only: decl.is_some_and(|d| d.read_only),
            dynamic_typing: false,
            floating_point_range,
            integer_range,
        }
    }

    /// `list_parameters` as rclcpp answers it: with no prefixes, names with fewer than `depth`
    /// dots (0: all); else names equal to a prefix or under `prefix.` within `depth` levels.
    fn list(&self, prefixes: &[String], depth: u64) -> ListParametersResult {
        let within = |s: &str| depth == 0 || (s.matches('.').count() as u64) < depth;
        let mut result = ListParametersResult {
            names: vec![],
            prefixes: vec![],
        };
        for name in self.names() {
            let all = prefixes.is_empty() && within(&name);
            let under = prefixes.iter().any(|p| {
                name == *p
                    || name
                        .strip_prefix(p.as_str())
                        .and_then(|r| r.strip_prefix('.'))
                        .is_some_and(|r| within(&format!(".{r}")))
            });
            if all || under {
                if let Some((ns, _)) = name.rsplit_once('.') {
                    if !result.prefixes.iter().any(|p| p == ns) {
                        result.prefixes.push(ns.to_string());
                    }
                }
                result.names.push(name);
            }
        }
        result
    }

    /// Creates the six services on `node` and returns the task that answers them; spawn it
    /// on an executor. It runs until a service fails.
    pub fn serve(
        &self,
        node: &mut Node,
    ) -> Result<impl Future<Output = ()> + Send + 'static, Error> {
        fn server<Req, Resp>(
            node: &mut Node,
            fqn: &str,
            service: &str,
            ty: &str,
        ) -> Result<Server<Req, Resp>, Error>
        where
            Req: ros2_client::Message + Clone + 'static,
            Resp: ros2_client::Message + 'static,
        {
            let name = Name::new(fqn, service)
                .map_err(|e| Error::Name(format!("{fqn}/{service}: {e:?}")))?;
            node.create_server(
                ServiceMapping::Enhanced,
                &name,
                &ServiceTypeName::new("rcl_interfaces", ty),
                service_qos(),
                service_qos(),
            )
            .map_err(|e| Error::Dds(format!("service {fqn}/{service}: {e}")))
        }
        let fqn = self.inner.fqn.clone();
        let get = server::<GetParametersRequest, GetParametersResponse>(
            node,
            &fqn,
            "get_parameters",
            "GetParameters",
        )?;
        let types = server::<GetParameterTypesRequest, GetParameterTypesResponse>(
            node,
            &fqn,
            "get_parameter_types",
            "GetParameterTypes",
        )?;
        let set = server::<SetParametersRequest, SetParametersResponse>(
            node,
            &fqn,
            "set_parameters",
            "SetParameters",
        )?;
        let set_atomic = server::<SetParametersRequest, SetParametersAtomicallyResponse>(
            node,
            &fqn,
            "set_parameters_atomically",
            "SetParametersAtomically",
        )?;
        let list = server::<ListParametersRequest, ListParametersResponse>(
            node,
            &fqn,
            "list_parameters",
            "ListParameters",
        )?;
        let describe = server::<DescribeParametersRequest, DescribeParametersResponse>(
            node,
            &fqn,
            "describe_parameters",
            "DescribeParameters",
        )?;
        let this = self.clone();
        Ok(async move {
            let mut get_s = get.receive_request_stream();
            let mut types_s = types.receive_request_stream();
            let mut set_s = set.receive_request_stream();
            let mut atomic_s = set_atomic.receive_request_stream();
            let mut list_s = list.receive_request_stream();
            let mut describe_s = describe.receive_request_stream();
            let to_result = |r: Result<(), String>| match r {
                Ok(()) => raw::SetParametersResult {
                    successful: true,
                    reason: String::new(),
                },
                Err(reason) => raw::SetParametersResult {
                    successful: false,
                    reason,
                },
            };
            loop {
                let sent = futures::select! {
                    r = get_s.select_next_some() => match r {
                        Ok((id, req)) => {
                            let values = req.names.iter().map(|n| this.raw_value(n)).collect();
                            get.async_send_response(id, GetParametersResponse { values }).await
                        }
                        Err(e) => { log::warn!("get_parameters: {e:?}"); Ok(()) }
                    },
                    r = types_s.select_next_some() => match r {
                        Ok((id, req)) => {
                            let values = req.names.iter().map(|n| {
                                this.get(n)
                                    .map(|v| ParameterValue::from(v).to_parameter_type() as u8)
                                    .unwrap_or(raw::ParameterType::NOT_SET)
                            }).collect();
                            types.async_send_response(id, GetParameterTypesResponse { values }).await
                        }
                        Err(e) => { log::warn!("get_parameter_types: {e:?}"); Ok(()) }
                    },
                    r = set_s.select_next_some() => match r {
                        Ok((id, req)) => {
                            let results = req.parameter.into_iter().map(|p| {
                                to_result(this.local_param(p).and_then(|(n, v)| this.set(&n, v)))
                            }).collect();
                            set.async_send_response(id, SetParametersResponse { results }).await
                        }
                        Err(e) => { log::warn!("set_parameters: {e:?}"); Ok(()) }
                    },
                    r = atomic_s.select_next_some() => match r {
                        Ok((id, req)) => {
                            let params: Result<Vec<_>, String> =
                                req.parameter.into_iter().map(|p| this.local_param(p)).collect();
                            let result = to_result(params.and_then(|ps| this.set_all(&ps)));
                            set_atomic
                                .async_send_response(id, SetParametersAtomicallyResponse { result })
                                .await
                        }
                        Err(e) => { log::warn!("set_parameters_atomically: {e:?}"); Ok(()) }
                    },
                    r = list_s.select_next_some() => match r {
                        Ok((id, req)) => {
                            let result = this.list(&req.prefixes, req.depth);
                            list.async_send_response(id, ListParametersResponse { result }).await
                        }
                        Err(e) => { log::warn!("list_parameters: {e:?}"); Ok(()) }
                    },
                    r = describe_s.select_next_some() => match r {
                        Ok((id, req)) => {
                            let values = req.names.iter().map(|n| this.describe(n)).collect();
                            describe
                                .async_send_response(id, DescribeParametersResponse { values })
                                .await
                        }
                        Err(e) => { log::warn!("describe_parameters: {e:?}"); Ok(()) }
                    },
                };
                if let Err(e) = sent {
                    log::warn!(
                        "{}: parameter service response failed: {e:?}",
                        this.inner.fqn
                    );
                }
            }
        })
    }
}
