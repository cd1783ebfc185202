//! A bag file's messages as columns, one table per topic, decoded by each topic's own message
//! definition (the `ros2msg` text rosbag2 stores with it) and flattened as
//! `wagon_analysis.read_bag` documents: nested fields with dotted names (`wrench.force.z`), an
//! array one column per element (`orientation_covariance.0`), a `sensor_msgs/JointState` one
//! column per joint name (`position.coach`), a `diagnostic_msgs/DiagnosticArray` per status name
//! and key (`status.<name>.level`, `status.<name>.<key>`, the value a number when it is one).
//!
//! For the Python binding: numbers stay in typed vectors, so that a DataFrame is built from
//! arrays instead of a Python object per value. The definition is parsed by `re_ros_msg`; the
//! CDR is read with `re_cdr`'s aligned reader.

use std::collections::{BTreeSet, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::{Arc, OnceLock};

use re_cdr::{BigEndian, ByteOrder, CdrReader, LittleEndian};
use re_ros_msg::message_spec::{ArraySize, BuiltInType, ComplexType, MessageSpecification, Type};
use re_ros_msg::MessageSchema;

use crate::reader::{Bag, ReadOptions};
use crate::BagError;

/// The member the IDL gives a message without fields, which is no column.
const EMPTY_MEMBER: &str = "structure_needs_at_least_one_member";

/// One decoded value.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    F64(f64),
    I64(i64),
    /// An unsigned 64-bit value above `i64::MAX`.
    U64(u64),
    Bool(bool),
    Str(String),
}

/// A column's values: typed while every row gives the same type, else [`Values::Mixed`].
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    F64(Vec<f64>),
    I64(Vec<i64>),
    Bool(Vec<bool>),
    Str(Vec<String>),
    /// `None` where a row has no value.
    Mixed(Vec<Option<Cell>>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::I64(v) => v.len(),
            Values::Bool(v) => v.len(),
            Values::Str(v) => v.len(),
            Values::Mixed(v) => v.len(),
        }
    }

    fn reserve(&mut self, rows: usize) {
        match self {
            Values::F64(v) => v.reserve(rows),
            Values::I64(v) => v.reserve(rows),
            Values::Bool(v) => v.reserve(rows),
            Values::Str(v) => v.reserve(rows),
            Values::Mixed(v) => v.reserve(rows),
        }
    }

    fn shrink_to_fit(&mut self) {
        match self {
            Values::F64(v) => v.shrink_to_fit(),
            Values::I64(v) => v.shrink_to_fit(),
            Values::Bool(v) => v.shrink_to_fit(),
            Values::Str(v) => v.shrink_to_fit(),
            Values::Mixed(v) => v.shrink_to_fit(),
        }
    }

    /// Appends a placeholder for a row without a value (the row is marked absent).
    fn push_absent(&mut self) {
        match self {
            Values::F64(v) => v.push(f64::NAN),
            Values::I64(v) => v.push(0),
            Values::Bool(v) => v.push(false),
            Values::Str(v) => v.push(String::new()),
            Values::Mixed(v) => v.push(None),
        }
    }

    fn into_mixed(self) -> Vec<Option<Cell>> {
        match self {
            Values::F64(v) => v.into_iter().map(|x| Some(Cell::F64(x))).collect(),
            Values::I64(v) => v.into_iter().map(|x| Some(Cell::I64(x))).collect(),
            Values::Bool(v) => v.into_iter().map(|x| Some(Cell::Bool(x))).collect(),
            Values::Str(v) => v.into_iter().map(|x| Some(Cell::Str(x))).collect(),
            Values::Mixed(v) => v,
        }
    }

    /// Appends `cell`, or replaces the last value when `replace` (a name given twice in one
    /// message: the last value counts, as in a dict).
    fn put(&mut self, cell: Cell, replace: bool) {
        let typed = match (&mut *self, cell) {
            (Values::F64(v), Cell::F64(x)) => {
                let _: () = place(v, x, replace);
                Ok(())
            }
            (Values::I64(v), Cell::I64(x)) => {
                let _: () = place(v, x, replace);
                Ok(())
            }
            (Values::Bool(v), Cell::Bool(x)) => {
                let _: () = place(v, x, replace);
                Ok(())
            }
            (Values::Str(v), Cell::Str(x)) => {
                let _: () = place(v, x, replace);
                Ok(())
            }
            (Values::Mixed(v), x) => {
                let _: () = place(v, Some(x), replace);
                Ok(())
            }
            (_, x) => Err(x),
        };
        if let Err(cell) = typed {
            let mut mixed = std::mem::replace(self, Values::Mixed(Vec::new())).into_mixed();
            place(&mut mixed, Some(cell), replace);
            *self = Values::Mixed(mixed);
        }
    }
}

fn place<T>(v: &mut Vec<T>, x: T, replace: bool) {
    if replace {
        if let Some(last) = v.last_mut() {
            *last = x;
            return;
        }
    }
    v.push(x);
}

/// One column of a topic's table.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The flattened field name.
    pub name: String,
    pub values: Values,
    /// Whether each row has a value; `None` when every row has one.
    pub present: Option<Vec<bool>>,
}

/// A topic's messages as a table, rows in log-time order.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicColumns {
    pub topic: String,
    pub type_name: String,
    /// Sim time of each row, ns: `header.stamp`, else the `clock` field
    /// (`rosgraph_msgs/Clock`), else the log time.
    pub stamps_ns: Vec<i64>,
    pub log_times_ns: Vec<i64>,
    pub columns: Vec<Column>,
}

/// Why a file's messages could not be made columns.
#[derive(Debug, thiserror::Error)]
pub enum ColumnsError {
    #[error(transparent)]
    Bag(#[from] BagError),
    /// The topic's definition is missing or not `ros2msg`: a reader with built-in types is needed.
    #[error("topic {topic} of type {type_name} has no ros2msg message definition in the bag")]
    NoDefinition { topic: String, type_name: String },
    #[error("topic {topic}: cannot parse the message definition of {type_name} ({reason})")]
    Definition {
        topic: String,
        type_name: String,
        reason: String,
    },
    #[error(
        "message at log time {log_time} ns on {topic} does not decode as {type_name} ({reason})"
    )]
    Decode {
        topic: String,
        type_name: String,
        log_time: u64,
        reason: String,
    },
}

/// Reads the messages of the bag at `path` (a rosbag2 directory or an MCAP file) on `topics`
/// (all when `None`) into one table per topic that has messages, in the bag's topic order, with
/// the columns named in `fields` only (all when `None`; the others are read past).
pub fn read_columns(
    path: &Path,
    topics: Option<&BTreeSet<String>>,
    fields: Option<&BTreeSet<String>>,
) -> Result<Vec<TopicColumns>, ColumnsError> {
    let fields = fields.map(|f| Arc::new(f.iter().cloned().collect::<HashSet<String>>()));
    let bag = Bag::open(path)?;
    let infos = bag.topics().to_vec();
    let mut tables: Vec<Option<Table>> = (0..infos.len()).map(|_| None).collect();
    let options = ReadOptions {
        topics: topics.cloned(),
        ..ReadOptions::default()
    };
    bag.messages_with(options)
        .for_each(|m| -> Result<(), ColumnsError> {
            let info = &infos[m.topic_index];
            let table = match &mut tables[m.topic_index] {
                Some(table) => table,
                slot => slot.insert(Table::new(
                    Definitions::parse(
                        &info.name,
                        &info.type_name,
                        &info.definition_encoding,
                        &info.definition,
                    )?,
                    fields.clone(),
                    info.message_count,
                )),
            };
            table
                .add(m.data, m.log_time)
                .map_err(|reason| ColumnsError::Decode {
                    topic: info.name.clone(),
                    type_name: info.type_name.clone(),
                    log_time: m.log_time,
                    reason,
                })
        })?;
    Ok(infos
        .iter()
        .zip(tables)
        .filter_map(|(info, table)| {
            table.map(|t| t.finish(info.name.clone(), info.type_name.clone()))
        })
        .collect())
}

/// A topic's message type compiled from its definition: every field's type resolved, so that
/// decoding a message looks nothing up.
struct Definitions {
    messages: Vec<Message>,
    main: usize,
}

struct Message {
    fields: Vec<Field>,
    kind: Kind,
}

struct Field {
    name: String,
    node: Node,
    /// The IDL's member of a message without fields: read, no column.
    placeholder: bool,
}

enum Node {
    Scalar(BuiltInType),
    Array(Box<Node>, ArraySize),
    Message(usize),
}

/// Messages flattened by a rule of their own.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Plain,
    /// No fields: one padding octet on the wire.
    Empty,
    /// `sensor_msgs/JointState`-like: `name` before `position`, `velocity`, `effort`.
    JointState,
    /// `diagnostic_msgs/DiagnosticArray`-like: `header` and a sequence of statuses.
    DiagnosticArray,
}

/// The most rows a table makes room for before its first row (2^24: 128 MiB a number column).
const MAX_RESERVED_ROWS: usize = 1 << 24;

/// How deep message types may nest (ROS 2 types cannot be recursive; a definition that is would
/// otherwise never end).
const MAX_NESTING: usize = 64;

/// `pkg/msg/Type` as `pkg/Type`.
fn short_name(name: &str) -> String {
    match name.split('/').collect::<Vec<_>>().as_slice() {
        [package, "msg", ty] => format!("{package}/{ty}"),
        _ => name.to_owned(),
    }
}

impl Definitions {
    fn parse(
        topic: &str,
        type_name: &str,
        encoding: &str,
        text: &str,
    ) -> Result<Self, ColumnsError> {
        if encoding != "ros2msg" || text.trim().is_empty() {
            return Err(ColumnsError::NoDefinition {
                topic: topic.to_owned(),
                type_name: type_name.to_owned(),
            });
        }
        let refused = |reason: String| ColumnsError::Definition {
            topic: topic.to_owned(),
            type_name: type_name.to_owned(),
            reason,
        };
        let schema =
            MessageSchema::parse(type_name, text).map_err(|e| refused(format!("{e:#}")))?;
        let specs: HashMap<String, &MessageSpecification> = schema
            .dependencies
            .iter()
            .map(|spec| (short_name(&spec.name), spec))
            .collect();
        let mut compiler = Compiler {
            specs,
            compiled: HashMap::new(),
            messages: Vec::new(),
        };
        let main = compiler.message(&schema.spec, 0).map_err(refused)?;
        Ok(Definitions {
            messages: compiler.messages,
            main,
        })
    }
}

struct Compiler<'s> {
    specs: HashMap<String, &'s MessageSpecification>,
    compiled: HashMap<String, usize>,
    messages: Vec<Message>,
}

impl<'s> Compiler<'s> {
    fn resolve(
        &self,
        scope: &MessageSpecification,
        ty: &ComplexType,
    ) -> Result<&'s MessageSpecification, String> {
        let name = match ty {
            ComplexType::Absolute { package, name } => format!("{package}/{name}"),
            ComplexType::Relative { name } => match scope.name.split_once('/') {
                Some((package, _)) => format!("{package}/{name}"),
                None => name.clone(),
            },
        };
        self.specs
            .get(&short_name(&name))
            .copied()
            .ok_or_else(|| format!("{}: no definition of {name} in the schema", scope.name))
    }

    fn message(&mut self, spec: &MessageSpecification, depth: usize) -> Result<usize, String> {
        if let Some(&index) = self.compiled.get(&spec.name) {
            return Ok(index);
        }
        if depth > MAX_NESTING {
            return Err(format!(
                "{}: nested more than {MAX_NESTING} deep",
                spec.name
            ));
        }
        let fields = spec
            .fields
            .iter()
            .map(|f| {
                Ok(Field {
                    name: f.name.clone(),
                    node: self.node(spec, &f.ty, depth)?,
                    placeholder: f.name == EMPTY_MEMBER && matches!(f.ty, Type::BuiltIn(_)),
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        let kind = self.kind(&fields);
        let index = self.messages.len();
        self.messages.push(Message { fields, kind });
        self.compiled.insert(spec.name.clone(), index);
        Ok(index)
    }

    fn node(
        &mut self,
        scope: &MessageSpecification,
        ty: &Type,
        depth: usize,
    ) -> Result<Node, String> {
        Ok(match ty {
            Type::BuiltIn(builtin) => Node::Scalar(builtin.clone()),
            Type::Array { ty, size } => {
                Node::Array(Box::new(self.node(scope, ty, depth)?), size.clone())
            }
            Type::Complex(complex) => {
                let spec = self.resolve(scope, complex)?;
                // A type of constants only is its constants' type on the wire.
                match spec
                    .underlying_type_if_enum_like()
                    .map_err(|e| e.to_string())?
                {
                    Some(builtin) => Node::Scalar(builtin.clone()),
                    None => Node::Message(self.message(spec, depth + 1)?),
                }
            }
        })
    }

    fn kind(&self, fields: &[Field]) -> Kind {
        let position = |name: &str| fields.iter().position(|f| f.name == name);
        let numbers = |name: &str| {
            position(name).is_some_and(|i| {
                matches!(&fields[i].node, Node::Array(element, _)
                    if matches!(**element, Node::Scalar(ref b) if !matches!(b, BuiltInType::String(_) | BuiltInType::WString(_))))
            })
        };
        if fields.is_empty() {
            return Kind::Empty;
        }
        let names_first = match (position("name"), position("position")) {
            (Some(n), Some(p)) => n < p,
            _ => false,
        };
        if names_first
            && matches!(&fields[position("name").unwrap_or(0)].node, Node::Array(e, _) if matches!(**e, Node::Scalar(BuiltInType::String(_))))
            && ["position", "velocity", "effort"]
                .iter()
                .all(|f| numbers(f))
        {
            return Kind::JointState;
        }
        let names: BTreeSet<&str> = fields.iter().map(|f| f.name.as_str()).collect();
        if names == BTreeSet::from(["header", "status"]) {
            let status = &fields[position("status").unwrap_or(0)].node;
            if let Node::Array(element, size) = status {
                if let (Node::Message(m), false) = (&**element, matches!(size, ArraySize::Fixed(_)))
                {
                    if self.is_diagnostic_status(*m) {
                        return Kind::DiagnosticArray;
                    }
                }
            }
        }
        Kind::Plain
    }

    /// `diagnostic_msgs/DiagnosticStatus`: a byte level, strings, and `values` key/value strings.
    fn is_diagnostic_status(&self, index: usize) -> bool {
        let status = &self.messages[index];
        let string = |node: &Node| matches!(node, Node::Scalar(BuiltInType::String(_)));
        let field = |name: &str| {
            status
                .fields
                .iter()
                .find(|f| f.name == name)
                .map(|f| &f.node)
        };
        let strings = ["name", "message", "hardware_id"]
            .iter()
            .all(|f| field(f).is_some_and(string));
        let level = matches!(field("level"), Some(Node::Scalar(_)));
        let values = match field("values") {
            Some(Node::Array(element, _)) => match &**element {
                Node::Message(kv) => {
                    let kv = &self.messages[*kv];
                    kv.fields.len() == 2
                        && kv.fields[0].name == "key"
                        && kv.fields[1].name == "value"
                        && kv.fields.iter().all(|f| string(&f.node))
                }
                _ => false,
            },
            _ => false,
        };
        strings && level && values && status.fields.len() == 5
    }
}

/// A message type whose every value has a fixed place (no sequence, no JointState or
/// diagnostics rule): its scalars in wire order, each with its column, so that a row is read
/// without walking the definition or naming a value.
struct Plan {
    leaves: Vec<Leaf>,
}

struct Leaf {
    ty: BuiltInType,
    /// `None` for what is read and is no column (the IDL's placeholder, an empty message).
    column: Option<usize>,
    stamp: Option<StampPart>,
}

/// The fields a row's sim time is read from.
#[derive(Clone, Copy)]
enum StampPart {
    HeaderSec,
    HeaderNanosec,
    ClockSec,
    ClockNanosec,
}

impl StampPart {
    fn of(path: &str) -> Option<Self> {
        match path {
            "header.stamp.sec" => Some(StampPart::HeaderSec),
            "header.stamp.nanosec" => Some(StampPart::HeaderNanosec),
            "clock.sec" => Some(StampPart::ClockSec),
            "clock.nanosec" => Some(StampPart::ClockNanosec),
            _ => None,
        }
    }
}

/// A scalar in wire order and its flattened name (`None`: no column).
type FlatLeaf = (BuiltInType, Option<String>);

/// The scalars of message `index` in wire order, or `None` when where a value goes depends on
/// the message (a sequence, a rule of its own).
fn flatten(defs: &Definitions, index: usize, path: &mut String) -> Option<Vec<FlatLeaf>> {
    let mut leaves = Vec::new();
    flatten_message(defs, index, path, &mut leaves).then_some(leaves)
}

fn flatten_message(
    defs: &Definitions,
    index: usize,
    path: &mut String,
    leaves: &mut Vec<FlatLeaf>,
) -> bool {
    let message = &defs.messages[index];
    match message.kind {
        Kind::Empty => {
            leaves.push((BuiltInType::UInt8, None));
            return true;
        }
        Kind::JointState | Kind::DiagnosticArray => return false,
        Kind::Plain => {}
    }
    message
        .fields
        .iter()
        .all(|field| match (field.placeholder, &field.node) {
            (true, Node::Scalar(placeholder)) => {
                leaves.push((placeholder.clone(), None));
                true
            }
            _ => {
                let mark = push(path, &field.name);
                let fixed = flatten_node(defs, &field.node, path, leaves);
                path.truncate(mark);
                fixed
            }
        })
}

fn flatten_node(
    defs: &Definitions,
    node: &Node,
    path: &mut String,
    leaves: &mut Vec<FlatLeaf>,
) -> bool {
    match node {
        Node::Scalar(builtin) => {
            leaves.push((builtin.clone(), Some(path.clone())));
            true
        }
        Node::Array(element, ArraySize::Fixed(count)) => (0..*count).all(|i| {
            let mark = push_index(path, i);
            let fixed = flatten_node(defs, element, path, leaves);
            path.truncate(mark);
            fixed
        }),
        Node::Array(..) => false,
        Node::Message(index) => flatten_message(defs, *index, path, leaves),
    }
}

/// The columns of one topic as its messages come.
struct Table {
    definitions: Arc<Definitions>,
    /// Set when the type has one: the columns are then made before the first row.
    plan: Option<Arc<Plan>>,
    /// The names of the columns to keep, all when `None`.
    fields: Option<Arc<HashSet<String>>>,
    /// The rows a column is made with room for: growing by doubling, the columns of an hour's
    /// bag would otherwise be copied and zeroed page by page a dozen times over.
    expected_rows: usize,
    names: HashMap<String, usize>,
    columns: Vec<Column>,
    /// The column of each value of the last message, in the order they came: names are looked
    /// up only where a message differs from the one before.
    layout: Vec<usize>,
    rows: usize,
    stamps_ns: Vec<i64>,
    log_times_ns: Vec<i64>,
}

/// The state of decoding one message.
struct Walk {
    path: String,
    emitted: usize,
    header_sec: Option<i64>,
    header_nanosec: Option<i64>,
    clock_sec: Option<i64>,
    clock_nanosec: Option<i64>,
}

impl Walk {
    fn stamp(&mut self, part: StampPart, cell: &Cell) {
        let value = cell_int(cell);
        match part {
            StampPart::HeaderSec => self.header_sec = value,
            StampPart::HeaderNanosec => self.header_nanosec = value,
            StampPart::ClockSec => self.clock_sec = value,
            StampPart::ClockNanosec => self.clock_nanosec = value,
        }
    }
}

type Decoded<T> = Result<T, String>;

fn cdr(e: re_cdr::Error) -> String {
    e.to_string()
}

impl Table {
    /// A table for `definitions`' messages, room made for the `message_count` the file's
    /// statistics give (a hint: a damaged count reserves at most [`MAX_RESERVED_ROWS`]).
    fn new(
        definitions: Definitions,
        fields: Option<Arc<HashSet<String>>>,
        message_count: u64,
    ) -> Self {
        let flat = flatten(&definitions, definitions.main, &mut String::new());
        let mut table = Table::walking(definitions, fields);
        table.expected_rows = usize::try_from(message_count)
            .unwrap_or(usize::MAX)
            .min(MAX_RESERVED_ROWS);
        table.stamps_ns.reserve(table.expected_rows);
        table.log_times_ns.reserve(table.expected_rows);
        if let Some(flat) = flat {
            table.plan = Some(Arc::new(table.plan_columns(flat)));
        }
        table
    }

    /// A table that decodes every message by walking its definition.
    fn walking(definitions: Definitions, fields: Option<Arc<HashSet<String>>>) -> Self {
        Table {
            definitions: Arc::new(definitions),
            plan: None,
            fields,
            expected_rows: 0,
            names: HashMap::new(),
            columns: Vec::new(),
            layout: Vec::new(),
            rows: 0,
            stamps_ns: Vec::new(),
            log_times_ns: Vec::new(),
        }
    }

    /// The columns of a planned type, in the order the walk would have made them.
    fn plan_columns(&mut self, flat: Vec<FlatLeaf>) -> Plan {
        let leaves = flat
            .into_iter()
            .map(|(ty, name)| {
                let stamp = name.as_deref().and_then(StampPart::of);
                let column = name
                    .filter(|name| self.wanted(name))
                    .map(|name| self.new_column(&name, &zero(&ty)));
                Leaf { ty, column, stamp }
            })
            .collect();
        Plan { leaves }
    }

    /// Decodes one serialized message (its 4-byte CDR encapsulation header first) into a row.
    fn add(&mut self, data: &[u8], log_time: u64) -> Decoded<()> {
        let (header, payload) = data
            .split_at_checked(4)
            .ok_or("shorter than its encapsulation header")?;
        let mut walk = Walk {
            path: String::new(),
            emitted: 0,
            header_sec: None,
            header_nanosec: None,
            clock_sec: None,
            clock_nanosec: None,
        };
        match header[..2] {
            [0x00, 0x01] => self.row(&mut CdrReader::<LittleEndian>::new(payload), &mut walk)?,
            [0x00, 0x00] => self.row(&mut CdrReader::<BigEndian>::new(payload), &mut walk)?,
            _ => {
                return Err(format!(
                    "encapsulation {:02x}{:02x} is not plain CDR",
                    header[0], header[1]
                ))
            }
        }
        for column in &mut self.columns {
            if column.values.len() == self.rows {
                column.values.push_absent();
                column
                    .present
                    .get_or_insert_with(|| vec![true; self.rows])
                    .push(false);
            } else if let Some(present) = &mut column.present {
                present.push(true);
            }
        }
        self.rows += 1;
        let stamp = match (walk.header_sec, walk.header_nanosec) {
            (Some(s), Some(n)) => Some((s, n)),
            _ => walk.clock_sec.zip(walk.clock_nanosec),
        };
        self.stamps_ns.push(match stamp {
            Some((sec, nanosec)) => sec * 1_000_000_000 + nanosec,
            None => log_time as i64,
        });
        self.log_times_ns.push(log_time as i64);
        Ok(())
    }

    /// The values of one message, by the plan when the type has one, else by its definition.
    fn row<B: ByteOrder>(&mut self, r: &mut CdrReader<'_, B>, walk: &mut Walk) -> Decoded<()> {
        let Some(plan) = self.plan.clone() else {
            let definitions = Arc::clone(&self.definitions);
            return self.message(&definitions, definitions.main, r, walk);
        };
        for leaf in &plan.leaves {
            let cell = scalar(&leaf.ty, r)?;
            if let Some(part) = leaf.stamp {
                walk.stamp(part, &cell);
            }
            if let Some(column) = leaf.column {
                self.columns[column].values.put(cell, false);
            }
        }
        Ok(())
    }

    fn emit(&mut self, walk: &mut Walk, cell: Cell) {
        if let Some(part) = StampPart::of(&walk.path) {
            walk.stamp(part, &cell);
        }
        if !self.wanted(&walk.path) {
            return;
        }
        let path = walk.path.as_str();
        let cached = self
            .layout
            .get(walk.emitted)
            .copied()
            .filter(|&c| self.columns[c].name == path);
        let column = match cached {
            Some(c) => c,
            None => {
                let c = match self.names.get(path) {
                    Some(&c) => c,
                    None => self.new_column(path, &cell),
                };
                self.set_layout(walk.emitted, c);
                c
            }
        };
        walk.emitted += 1;
        let values = &mut self.columns[column].values;
        let replace = values.len() > self.rows;
        values.put(cell, replace);
    }

    fn wanted(&self, name: &str) -> bool {
        self.fields.as_ref().is_none_or(|f| f.contains(name))
    }

    /// A column first seen in row `self.rows`: the rows before lack it.
    fn new_column(&mut self, name: &str, like: &Cell) -> usize {
        let mut values = match like {
            Cell::F64(_) => Values::F64(Vec::new()),
            Cell::I64(_) => Values::I64(Vec::new()),
            Cell::Bool(_) => Values::Bool(Vec::new()),
            Cell::Str(_) => Values::Str(Vec::new()),
            Cell::U64(_) => Values::Mixed(Vec::new()),
        };
        values.reserve(self.expected_rows.max(self.rows));
        for _ in 0..self.rows {
            values.push_absent();
        }
        let c = self.columns.len();
        self.names.insert(name.to_owned(), c);
        self.columns.push(Column {
            name: name.to_owned(),
            values,
            present: (self.rows > 0).then(|| vec![false; self.rows]),
        });
        c
    }

    fn set_layout(&mut self, k: usize, column: usize) {
        if k < self.layout.len() {
            self.layout[k] = column;
        } else {
            self.layout.push(column);
        }
    }

    fn message<B: ByteOrder>(
        &mut self,
        defs: &Definitions,
        index: usize,
        r: &mut CdrReader<'_, B>,
        walk: &mut Walk,
    ) -> Decoded<()> {
        let message = &defs.messages[index];
        match message.kind {
            Kind::Empty => {
                r.read_u8().map_err(cdr)?;
                return Ok(());
            }
            Kind::JointState => return self.joint_state(defs, message, r, walk),
            Kind::DiagnosticArray => return self.diagnostic_array(defs, message, r, walk),
            Kind::Plain => {}
        }
        for field in &message.fields {
            match (field.placeholder, &field.node) {
                (true, Node::Scalar(placeholder)) => {
                    scalar(placeholder, r)?;
                }
                _ => self.field(defs, field, r, walk)?,
            }
        }
        Ok(())
    }

    /// A field under its name.
    fn field<B: ByteOrder>(
        &mut self,
        defs: &Definitions,
        field: &Field,
        r: &mut CdrReader<'_, B>,
        walk: &mut Walk,
    ) -> Decoded<()> {
        let mark = push(&mut walk.path, &field.name);
        self.value(defs, &field.node, r, walk)?;
        walk.path.truncate(mark);
        Ok(())
    }

    fn value<B: ByteOrder>(
        &mut self,
        defs: &Definitions,
        node: &Node,
        r: &mut CdrReader<'_, B>,
        walk: &mut Walk,
    ) -> Decoded<()> {
        match node {
            Node::Scalar(builtin) => {
                let cell = scalar(builtin, r)?;
                self.emit(walk, cell);
            }
            Node::Array(element, size) => {
                let count = array_len(size, r)?;
                for i in 0..count {
                    let mark = push_index(&mut walk.path, i);
                    self.value(defs, element, r, walk)?;
                    walk.path.truncate(mark);
                }
            }
            Node::Message(index) => self.message(defs, *index, r, walk)?,
        }
        Ok(())
    }

    /// `sensor_msgs/JointState`: `position`, `velocity` and `effort` one column per joint name
    /// when there is a value per name, else per index; `name` itself is no column.
    fn joint_state<B: ByteOrder>(
        &mut self,
        defs: &Definitions,
        message: &Message,
        r: &mut CdrReader<'_, B>,
        walk: &mut Walk,
    ) -> Decoded<()> {
        let mut names: Vec<String> = Vec::new();
        for field in &message.fields {
            match (field.name.as_str(), &field.node) {
                ("name", Node::Array(_, size)) => {
                    let count = array_len(size, r)?;
                    names = (0..count)
                        .map(|_| r.read_string().map_err(cdr))
                        .collect::<Decoded<_>>()?;
                }
                ("position" | "velocity" | "effort", Node::Array(element, size)) => {
                    let Node::Scalar(element) = &**element else {
                        return Err(format!("{}: not an array of numbers", field.name));
                    };
                    let count = array_len(size, r)?;
                    let values: Vec<Cell> = (0..count)
                        .map(|_| scalar(element, r))
                        .collect::<Decoded<_>>()?;
                    let by_name = values.len() == names.len();
                    let mark = push(&mut walk.path, &field.name);
                    for (i, cell) in values.into_iter().enumerate() {
                        let inner = if by_name {
                            push(&mut walk.path, &names[i])
                        } else {
                            push_index(&mut walk.path, i)
                        };
                        self.emit(walk, cell);
                        walk.path.truncate(inner);
                    }
                    walk.path.truncate(mark);
                }
                _ => self.field(defs, field, r, walk)?,
            }
        }
        Ok(())
    }

    /// `diagnostic_msgs/DiagnosticArray`: per status (by name, else index) its `level`,
    /// `message`, `hardware_id` and each key's value, a number when it parses as one.
    fn diagnostic_array<B: ByteOrder>(
        &mut self,
        defs: &Definitions,
        message: &Message,
        r: &mut CdrReader<'_, B>,
        walk: &mut Walk,
    ) -> Decoded<()> {
        for field in &message.fields {
            let Node::Array(element, _) = &field.node else {
                self.field(defs, field, r, walk)?;
                continue;
            };
            let Node::Message(status) = &**element else {
                return Err("status: not a sequence of statuses".to_owned());
            };
            let status = &defs.messages[*status];
            let count = r.read_sequence_length().map_err(cdr)?;
            for i in 0..count {
                let mut level = Cell::I64(0);
                let (mut name, mut text, mut hardware_id) =
                    (String::new(), String::new(), String::new());
                let mut key_values: Vec<(String, String)> = Vec::new();
                for f in &status.fields {
                    match (f.name.as_str(), &f.node) {
                        ("level", Node::Scalar(b)) => level = scalar(b, r)?,
                        ("name", _) => name = r.read_string().map_err(cdr)?,
                        ("message", _) => text = r.read_string().map_err(cdr)?,
                        ("hardware_id", _) => hardware_id = r.read_string().map_err(cdr)?,
                        _ => {
                            let n = r.read_sequence_length().map_err(cdr)?;
                            for _ in 0..n {
                                let key = r.read_string().map_err(cdr)?;
                                let value = r.read_string().map_err(cdr)?;
                                key_values.push((key, value));
                            }
                        }
                    }
                }
                let base = push(&mut walk.path, "status");
                if name.is_empty() {
                    push_index(&mut walk.path, i);
                } else {
                    push(&mut walk.path, &name);
                }
                for (leaf, cell) in [
                    ("level", level),
                    ("message", Cell::Str(text)),
                    ("hardware_id", Cell::Str(hardware_id)),
                ] {
                    let mark = push(&mut walk.path, leaf);
                    self.emit(walk, cell);
                    walk.path.truncate(mark);
                }
                for (k, v) in key_values {
                    let mark = push(&mut walk.path, &k);
                    self.emit(walk, number(v));
                    walk.path.truncate(mark);
                }
                walk.path.truncate(base);
            }
        }
        Ok(())
    }

    fn finish(mut self, topic: String, type_name: String) -> TopicColumns {
        // Grown by doubling, a column can hold nearly twice its rows; the caller keeps them.
        for column in &mut self.columns {
            column.values.shrink_to_fit();
        }
        TopicColumns {
            topic,
            type_name,
            stamps_ns: self.stamps_ns,
            log_times_ns: self.log_times_ns,
            columns: self.columns,
        }
    }
}

/// Appends `.segment` (or `segment` at the start) to `path`; the length to truncate back to.
fn push(path: &mut String, segment: &str) -> usize {
    let mark = path.len();
    if !path.is_empty() {
        path.push('.');
    }
    path.push_str(segment);
    mark
}

/// [`push`] of an array index (the small ones from a table: formatting is most of the time of a
/// covariance matrix otherwise).
fn push_index(path: &mut String, i: usize) -> usize {
    static SMALL: OnceLock<Vec<String>> = OnceLock::new();
    let small = SMALL.get_or_init(|| (0..256).map(|i| i.to_string()).collect());
    let mark = path.len();
    if !path.is_empty() {
        path.push('.');
    }
    match small.get(i) {
        Some(text) => path.push_str(text),
        None => {
            let _ = write!(path, "{i}");
        }
    }
    mark
}

/// A value of type `ty`, for the type of a column made before its first row.
fn zero(ty: &BuiltInType) -> Cell {
    match ty {
        BuiltInType::Bool => Cell::Bool(false),
        BuiltInType::Float32 | BuiltInType::Float64 => Cell::F64(0.0),
        BuiltInType::String(_) | BuiltInType::WString(_) => Cell::Str(String::new()),
        _ => Cell::I64(0),
    }
}

fn cell_int(cell: &Cell) -> Option<i64> {
    match cell {
        Cell::I64(v) => Some(*v),
        _ => None,
    }
}

/// A diagnostic value: the number it spells (as Python's `float` reads it), else the text.
fn number(text: String) -> Cell {
    match text.trim().parse::<f64>() {
        Ok(v) => Cell::F64(v),
        Err(_) => Cell::Str(text),
    }
}

fn array_len<B: ByteOrder>(size: &ArraySize, r: &mut CdrReader<'_, B>) -> Decoded<usize> {
    match size {
        ArraySize::Fixed(n) => Ok(*n),
        ArraySize::Bounded(_) | ArraySize::Unbounded => r.read_sequence_length().map_err(cdr),
    }
}

fn scalar<B: ByteOrder>(ty: &BuiltInType, r: &mut CdrReader<'_, B>) -> Decoded<Cell> {
    Ok(match ty {
        BuiltInType::Bool => Cell::Bool(r.read_bool().map_err(cdr)?),
        BuiltInType::Byte | BuiltInType::Char | BuiltInType::UInt8 => {
            Cell::I64(i64::from(r.read_u8().map_err(cdr)?))
        }
        BuiltInType::Int8 => Cell::I64(i64::from(r.read_i8().map_err(cdr)?)),
        BuiltInType::Int16 => Cell::I64(i64::from(r.read_i16().map_err(cdr)?)),
        BuiltInType::UInt16 => Cell::I64(i64::from(r.read_u16().map_err(cdr)?)),
        BuiltInType::Int32 => Cell::I64(i64::from(r.read_i32().map_err(cdr)?)),
        BuiltInType::UInt32 => Cell::I64(i64::from(r.read_u32().map_err(cdr)?)),
        BuiltInType::Int64 => Cell::I64(r.read_i64().map_err(cdr)?),
        BuiltInType::UInt64 => {
            let v = r.read_u64().map_err(cdr)?;
            i64::try_from(v).map_or(Cell::U64(v), Cell::I64)
        }
        BuiltInType::Float32 => Cell::F64(f64::from(r.read_f32().map_err(cdr)?)),
        BuiltInType::Float64 => Cell::F64(r.read_f64().map_err(cdr)?),
        BuiltInType::String(_) => Cell::Str(r.read_string().map_err(cdr)?),
        BuiltInType::WString(_) => return Err("wstring fields are not read".to_owned()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use wagon_msgs::msg::{
        geometry_msgs::Vector3, rosgraph_msgs::Clock, sensor_msgs::Imu, RosMessage, Time,
    };

    /// `messages` as one table, by the plan or by the walk.
    fn table<M: RosMessage + serde::Serialize>(messages: &[M], planned: bool) -> TopicColumns {
        table_of(messages, planned, None)
    }

    /// `messages` as one table with the columns named in `fields` only.
    fn table_of<M: RosMessage + serde::Serialize>(
        messages: &[M],
        planned: bool,
        fields: Option<&[&str]>,
    ) -> TopicColumns {
        let definitions =
            Definitions::parse("/topic", M::TYPE_NAME, "ros2msg", &M::full_definition()).unwrap();
        let fields = fields.map(|f| Arc::new(f.iter().map(|s| s.to_string()).collect()));
        let mut table = if planned {
            Table::new(definitions, fields, messages.len() as u64)
        } else {
            Table::walking(definitions, fields)
        };
        assert_eq!(table.plan.is_some(), planned, "{}", M::TYPE_NAME);
        for (i, message) in messages.iter().enumerate() {
            let data = wagon_msgs::cdr::serialize(message).unwrap();
            table.add(&data, 1_000 + i as u64).unwrap();
        }
        table.finish("/topic".into(), M::TYPE_NAME.into())
    }

    fn imus() -> Vec<Imu> {
        (0..5)
            .map(|i| {
                let mut imu = Imu::default();
                imu.header.stamp = time(1_500_000_000 + 250_000_000 * i);
                imu.header.frame_id = format!("coach_{i}");
                imu.linear_acceleration = Vector3 {
                    x: 0.0,
                    y: -0.5,
                    z: 0.1 * i as f64,
                };
                imu.orientation_covariance[4] = i as f64;
                imu
            })
            .collect()
    }

    fn time(ns: i64) -> Time {
        Time::from_secs_f64(ns as f64 * 1e-9).unwrap()
    }

    #[test]
    fn a_planned_imu_reads_as_the_walk_reads_it() {
        let imus = imus();
        let planned = table(&imus, true);
        assert_eq!(planned, table(&imus, false));
        assert_eq!(planned.stamps_ns[1], 1_750_000_000);
        assert_eq!(planned.columns.len(), 40);
        let z = planned
            .columns
            .iter()
            .find(|c| c.name == "linear_acceleration.z")
            .unwrap();
        assert_eq!(
            z.values,
            Values::F64((0..5).map(|i| 0.1 * i as f64).collect())
        );
        assert!(planned.columns.iter().all(|c| c.present.is_none()));
    }

    #[test]
    fn a_planned_clock_stamps_its_rows_by_the_clock_field() {
        let clocks: Vec<Clock> = (0..3)
            .map(|i| Clock {
                clock: time(2_000_000_000 * i + 7),
            })
            .collect();
        let planned = table(&clocks, true);
        assert_eq!(planned, table(&clocks, false));
        assert_eq!(planned.stamps_ns, vec![7, 2_000_000_007, 4_000_000_007]);
    }

    #[test]
    fn a_field_selection_keeps_those_columns_and_the_stamps() {
        let imus = imus();
        let fields = ["linear_acceleration.z", "header.frame_id"];
        for planned in [true, false] {
            let selected = table_of(&imus, planned, Some(&fields));
            let names: Vec<&str> = selected.columns.iter().map(|c| c.name.as_str()).collect();
            assert_eq!(
                names,
                ["header.frame_id", "linear_acceleration.z"],
                "planned {planned}"
            );
            let all = table(&imus, planned);
            assert_eq!(selected.stamps_ns, all.stamps_ns);
            for column in &selected.columns {
                assert!(all.columns.contains(column), "{}", column.name);
            }
        }
    }
}
