//! The structure of `flyonic export --format onnx`: the model bytes decoded with a minimal
//! protobuf reader written here (independent of the writer), checked for the opset, the input
//! and output names, types and shapes, the node sequence and the initializers' shapes and
//! values against the policy. The numbers are checked with onnxruntime in
//! python/tests/test_export_onnx.py.
//!
//! Field numbers from onnx.proto: ModelProto ir_version 1, graph 7, opset_import 8
//! (OperatorSetIdProto version 2); GraphProto node 1, initializer 5, input 11, output 12;
//! NodeProto input 1, output 2, op_type 4, attribute 5 (AttributeProto name 1, i 3);
//! TensorProto dims 1, data_type 2, name 8, raw_data 9; ValueInfoProto name 1, type 2;
//! TypeProto tensor_type 1 (elem_type 1, shape 2); TensorShapeProto dim 1 (dim_value 1,
//! dim_param 2).

use flyonic::checkpoint::load_policy;
use flyonic::export::{onnx, ExportedPolicy};
use std::path::Path;

/// One decoded protobuf field value.
#[derive(Clone, Copy, Debug)]
enum Val<'a> {
    Int(u64),
    Bytes(&'a [u8]),
}

fn varint(b: &[u8], i: &mut usize) -> u64 {
    let (mut v, mut shift) = (0u64, 0);
    loop {
        let byte = b[*i];
        *i += 1;
        v |= ((byte & 0x7f) as u64) << shift;
        if byte < 0x80 {
            return v;
        }
        shift += 7;
    }
}

/// All fields of a message, in order (wire types 0 and 2 only: the writer uses no others).
fn fields(b: &[u8]) -> Vec<(u64, Val<'_>)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let key = varint(b, &mut i);
        let v = match key & 7 {
            0 => Val::Int(varint(b, &mut i)),
            2 => {
                let n = varint(b, &mut i) as usize;
                i += n;
                Val::Bytes(&b[i - n..i])
            }
            w => panic!("unexpected wire type {w}"),
        };
        out.push((key >> 3, v));
    }
    out
}

fn all(b: &[u8], field: u64) -> Vec<Val<'_>> {
    fields(b)
        .into_iter()
        .filter(|(f, _)| *f == field)
        .map(|(_, v)| v)
        .collect()
}

fn bytes(b: &[u8], field: u64) -> Vec<&[u8]> {
    all(b, field)
        .into_iter()
        .map(|v| match v {
            Val::Bytes(x) => x,
            other => panic!("field {field}: {other:?}"),
        })
        .collect()
}

pub(crate) fn one(b: &[u8], field: u64) -> &[u8] {
    let v = bytes(b, field);
    assert_eq!(v.len(), 1, "field {field}");
    v[0]
}

fn int(b: &[u8], field: u64) -> u64 {
    match all(b, field).as_slice() {
        [Val::Int(v)] => *v,
        other => panic!("field {field}: {other:?}"),
    }
}

pub(crate) fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).unwrap()
}

/// `(name, elem_type, dims)` of a ValueInfoProto; a dim is its value or its parameter name.
fn value_info(b: &[u8]) -> (String, u64, Vec<String>) {
    let tensor = one(one(b, 2), 1);
    let dims = bytes(one(tensor, 2), 1)
        .into_iter()
        .map(|d| match fields(d).as_slice() {
            [(1, Val::Int(v))] => v.to_string(),
            [(2, Val::Bytes(p))] => text(p),
            other => panic!("dimension {other:?}"),
        })
        .collect();
    (text(one(b, 1)), int(tensor, 1), dims)
}

/// Decode a model and check it against `p`; returns the node op types.
pub(crate) fn check(p: &ExportedPolicy, model: &[u8]) -> Vec<String> {
    assert_eq!(int(model, 1), 7, "ir_version");
    assert_eq!(int(one(model, 8), 2), 13, "opset");
    let g = one(model, 7);
    let (n, m) = (p.obs_dim.to_string(), p.action_dim.to_string());
    assert_eq!(value_info(one(g, 11)), ("obs".into(), 1, vec!["batch".into(), n]));
    assert_eq!(
        value_info(one(g, 12)),
        ("action".into(), 1, vec!["batch".into(), m])
    );
    // Initializers: name → (data_type, dims, raw bytes).
    let inits: Vec<(String, u64, Vec<u64>, &[u8])> = bytes(g, 5)
        .into_iter()
        .map(|t| {
            let dims = all(t, 1)
                .into_iter()
                .map(|d| match d {
                    Val::Int(v) => v,
                    other => panic!("dims {other:?}"),
                })
                .collect();
            (text(one(t, 8)), int(t, 2), dims, one(t, 9))
        })
        .collect();
    let find = |name: &str| {
        inits
            .iter()
            .find(|t| t.0 == name)
            .unwrap_or_else(|| panic!("no {name}"))
    };
    for (i, l) in p.layers.iter().enumerate() {
        let w = find(&format!("layer{i}.weight"));
        assert_eq!((w.1, w.2.clone()), (1, vec![l.out_dim as u64, l.in_dim as u64]));
        let raw: Vec<u8> = l.weight.iter().flat_map(|x| x.to_le_bytes()).collect();
        assert_eq!(w.3, raw.as_slice(), "layer {i} weights");
        let b = find(&format!("layer{i}.bias"));
        assert_eq!((b.1, b.2.clone()), (1, vec![l.out_dim as u64]));
    }
    if let Some(norm) = &p.obs_norm {
        let s = find("obs_std");
        assert_eq!(
            (s.1, s.2.clone()),
            (11, vec![p.obs_dim as u64]),
            "obs_std is double [N]"
        );
        let raw: Vec<u8> = norm.std.iter().flat_map(|x| x.to_le_bytes()).collect();
        assert_eq!(s.3, raw.as_slice());
    }
    // Nodes: every input is the graph input, an initializer or an earlier node's output, and
    // the last node writes `action`.
    let mut known: Vec<String> = inits.iter().map(|t| t.0.clone()).collect();
    known.push("obs".into());
    let mut ops = Vec::new();
    for node in bytes(g, 1) {
        for i in bytes(node, 1) {
            assert!(
                known.contains(&text(i)),
                "input {} used before it is defined",
                text(i)
            );
        }
        known.push(text(one(node, 2)));
        let op = text(one(node, 4));
        if op == "Gemm" {
            let a = one(node, 5);
            assert_eq!((text(one(a, 1)), int(a, 3)), ("transB".into(), 1));
        }
        ops.push(op);
    }
    assert_eq!(known.last().map(String::as_str), Some("action"));
    ops
}

fn export(rel: &str) -> (ExportedPolicy, Vec<u8>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    let p = ExportedPolicy::from_policy(&load_policy(&path).unwrap().policy);
    let bytes = onnx::model_bytes(&p, rel);
    (p, bytes)
}

#[test]
fn improved_3d_policy_normalises_in_double_and_squashes_with_tanh() {
    let (p, model) = export("results/quadrotor3d_slow_improved/checkpoint.safetensors");
    let ops = check(&p, &model);
    let expected = [
        "Cast", "Sub", "Div", "Clip", "Cast", "Gemm", "Tanh", "Gemm", "Tanh", "Gemm", "Cast", "Tanh", "Add",
        "Mul", "Mul", "Add", "Cast",
    ];
    assert_eq!(ops, expected);
}

#[test]
fn faithful_2d_policy_is_three_gemms_and_two_tanh() {
    let (p, model) = export("results/paper/vtol2d_slow/checkpoint.safetensors");
    assert!(p.obs_norm.is_none());
    // The state-dependent head keeps its 2 μ rows of the fused [4 × 128] layer.
    assert_eq!(p.layers.last().map(|l| (l.out_dim, l.in_dim)), Some((2, 128)));
    assert_eq!(check(&p, &model), ["Gemm", "Tanh", "Gemm", "Tanh", "Gemm"]);
}
