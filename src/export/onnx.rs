//! The ONNX export: the steps of [`super`] as one ONNX graph (opset 13), written as protobuf by
//! hand (the few message fields below), so no protobuf crate is needed.
//!
//! Input `obs` float32 `[batch, N]`, output `action` float32 `[batch, M]`. Nodes, in order:
//! normalisation `Cast(double) → Sub(mean) → Div(std) → Clip(−10, 10) → Cast(float)` (if the
//! policy normalises; in double as the Rust path), per layer `Gemm(transB = 1)` with the
//! `[out × in]` weights, then `Tanh` or `Relu` on trunk layers, and the squash in double:
//! clip as `Cast → Max(low) → Min(high) → Cast` (per-dimension bounds, which `Clip` cannot take),
//! tanh as `Cast → Tanh → Add(1) → Mul(½) → Mul(high − low) → Add(low) → Cast`.
//!
//! Field numbers are those of `onnx.proto` (ModelProto, GraphProto, NodeProto, AttributeProto,
//! TensorProto, ValueInfoProto, TypeProto, TensorShapeProto, OperatorSetIdProto).

use crate::export::{plain_text, ExportedPolicy};
use crate::io::write_atomic;
use crate::policy::{ActionSquash, Activation};
use crate::Result;
use std::path::Path;

/// The opset the graph is written for.
pub const OPSET: i64 = 13;
/// The IR version matching [`OPSET`] (ONNX 1.8).
pub const IR_VERSION: i64 = 7;
/// `TensorProto.DataType.FLOAT`.
const FLOAT: i64 = 1;
/// `TensorProto.DataType.DOUBLE`.
const DOUBLE: i64 = 11;
/// `AttributeProto.AttributeType.INT`.
const ATTR_INT: i64 = 2;

/// A protobuf message being encoded (wire format: `key = field << 3 | wire type`, then a varint,
/// or a length-prefixed byte string for wire type 2).
#[derive(Default)]
struct Proto(Vec<u8>);

impl Proto {
    fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.0.push((v as u8) | 0x80);
            v >>= 7;
        }
        self.0.push(v as u8);
    }

    fn int(mut self, field: u64, v: i64) -> Self {
        self.varint(field << 3);
        self.varint(v as u64);
        self
    }

    fn bytes(mut self, field: u64, b: &[u8]) -> Self {
        self.varint((field << 3) | 2);
        self.varint(b.len() as u64);
        self.0.extend_from_slice(b);
        self
    }

    fn string(self, field: u64, s: &str) -> Self {
        self.bytes(field, s.as_bytes())
    }

    fn msg(self, field: u64, m: &Proto) -> Self {
        self.bytes(field, &m.0)
    }
}

/// `ValueInfoProto` of a float tensor `[batch, width]`.
fn float_batch(name: &str, width: usize) -> Proto {
    let shape = Proto::default()
        .msg(1, &Proto::default().string(2, "batch"))
        .msg(1, &Proto::default().int(1, width as i64));
    let tensor = Proto::default().int(1, FLOAT).msg(2, &shape);
    Proto::default()
        .string(1, name)
        .msg(2, &Proto::default().msg(1, &tensor))
}

/// Nodes and initializers collected in order.
#[derive(Default)]
struct Graph {
    nodes: Vec<Proto>,
    initializers: Vec<Proto>,
}

impl Graph {
    /// Add node `op(inputs) → output` with integer attributes; returns `output`.
    fn node(&mut self, op: &str, inputs: &[&str], output: &str, ints: &[(&str, i64)]) -> String {
        let mut n = Proto::default();
        for i in inputs {
            n = n.string(1, i);
        }
        n = n
            .string(2, output)
            .string(3, &format!("{op}_{}", self.nodes.len()))
            .string(4, op);
        for (name, v) in ints {
            let a = Proto::default().string(1, name).int(20, ATTR_INT).int(3, *v);
            n = n.msg(5, &a);
        }
        self.nodes.push(n);
        output.to_string()
    }

    /// Add a constant tensor (raw little-endian data); returns its name.
    fn constant(&mut self, name: &str, dims: &[usize], data_type: i64, raw: Vec<u8>) -> String {
        let mut t = Proto::default();
        for &d in dims {
            t = t.int(1, d as i64);
        }
        t = t.int(2, data_type).string(8, name).bytes(9, &raw);
        self.initializers.push(t);
        name.to_string()
    }

    fn f32s(&mut self, name: &str, dims: &[usize], v: &[f32]) -> String {
        let raw = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.constant(name, dims, FLOAT, raw)
    }

    fn f64s(&mut self, name: &str, dims: &[usize], v: &[f64]) -> String {
        let raw = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.constant(name, dims, DOUBLE, raw)
    }
}

/// The ONNX model of `p` as protobuf bytes; `origin` (e.g. the checkpoint path) goes into the
/// graph's doc string as its [`plain_text`].
pub fn model_bytes(p: &ExportedPolicy, origin: &str) -> Vec<u8> {
    let mut g = Graph::default();
    let mut x = "obs".to_string();
    if let Some(norm) = &p.obs_norm {
        let n = p.obs_dim;
        let mean = g.f64s("obs_mean", &[n], &norm.mean);
        let std = g.f64s("obs_std", &[n], &norm.std);
        let lo = g.f64s("obs_clip_min", &[], &[-norm.clip]);
        let hi = g.f64s("obs_clip_max", &[], &[norm.clip]);
        let x64 = g.node("Cast", &[&x], "obs_f64", &[("to", DOUBLE)]);
        let c = g.node("Sub", &[&x64, &mean], "obs_centred", &[]);
        let s = g.node("Div", &[&c, &std], "obs_scaled", &[]);
        let k = g.node("Clip", &[&s, &lo, &hi], "obs_clipped", &[]);
        x = g.node("Cast", &[&k], "obs_normalised", &[("to", FLOAT)]);
    }
    let last = p.layers.len() - 1;
    for (i, l) in p.layers.iter().enumerate() {
        let w = g.f32s(&format!("layer{i}.weight"), &[l.out_dim, l.in_dim], &l.weight);
        let b = g.f32s(&format!("layer{i}.bias"), &[l.out_dim], &l.bias);
        let z = if i == last && p.squash == ActionSquash::None {
            "action".to_string()
        } else if i == last {
            "mean".to_string()
        } else {
            format!("layer{i}.linear")
        };
        x = g.node("Gemm", &[&x, &w, &b], &z, &[("transB", 1)]);
        let op = match l.activation {
            Activation::Tanh => "Tanh",
            Activation::Relu => "Relu",
            Activation::Identity => continue,
        };
        x = g.node(op, &[&x], &format!("layer{i}.out"), &[]);
    }
    match &p.squash {
        ActionSquash::None => {}
        ActionSquash::Clip { low, high } => {
            let m = p.action_dim;
            let lo = g.f64s("action_low", &[m], low);
            let hi = g.f64s("action_high", &[m], high);
            let u = g.node("Cast", &[&x], "mean_f64", &[("to", DOUBLE)]);
            let a = g.node("Max", &[&u, &lo], "action_above_low", &[]);
            let a = g.node("Min", &[&a, &hi], "action_f64", &[]);
            g.node("Cast", &[&a], "action", &[("to", FLOAT)]);
        }
        ActionSquash::Tanh { low, high } => {
            let m = p.action_dim;
            let range: Vec<f64> = low.iter().zip(high).map(|(l, h)| h - l).collect();
            let lo = g.f64s("action_low", &[m], low);
            let span = g.f64s("action_range", &[m], &range);
            let one = g.f64s("one", &[], &[1.0]);
            let half = g.f64s("half", &[], &[0.5]);
            let u = g.node("Cast", &[&x], "mean_f64", &[("to", DOUBLE)]);
            let t = g.node("Tanh", &[&u], "mean_tanh", &[]);
            let t = g.node("Add", &[&t, &one], "mean_tanh_plus_1", &[]);
            let t = g.node("Mul", &[&t, &half], "mean_unit", &[]);
            let t = g.node("Mul", &[&t, &span], "mean_scaled", &[]);
            let a = g.node("Add", &[&lo, &t], "action_f64", &[]);
            g.node("Cast", &[&a], "action", &[("to", FLOAT)]);
        }
    }
    let mut graph = Proto::default();
    for n in &g.nodes {
        graph = graph.msg(1, n);
    }
    graph = graph.string(2, "flyonic_policy");
    for t in &g.initializers {
        graph = graph.msg(5, t);
    }
    let doc = format!("flyonic policy from {}: {}", plain_text(origin), p.describe());
    graph = graph
        .string(10, &doc)
        .msg(11, &float_batch("obs", p.obs_dim))
        .msg(12, &float_batch("action", p.action_dim));
    Proto::default()
        .int(1, IR_VERSION)
        .string(2, "flyonic")
        .string(3, env!("CARGO_PKG_VERSION"))
        .msg(7, &graph)
        .msg(8, &Proto::default().string(1, "").int(2, OPSET))
        .0
}

/// Write the ONNX model of `p` to `path` (atomically).
pub fn write(p: &ExportedPolicy, path: &Path, origin: &str) -> Result<()> {
    write_atomic(path, &model_bytes(p, origin))
}
