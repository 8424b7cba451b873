//! A small ONNX graph builder over the official protobuf messages (crate `onnx-protobuf`):
//! initialisers named by their state-dict names and stored once however often a graph uses them
//! (the unrolled Euler steps share the decoder's weights), and the handful of ops our models use.

use std::collections::BTreeMap;

use anyhow::{Context, bail};
use candle_core::{DType, Tensor};
use onnx_protobuf::tensor_proto::DataType;
use onnx_protobuf::tensor_shape_proto::{Dimension, dimension};
use onnx_protobuf::type_proto::{self, Value};
use onnx_protobuf::{
    AttributeProto, GraphProto, Message, ModelProto, NodeProto, OperatorSetIdProto, StringStringEntryProto, TensorProto, TensorShapeProto,
    TypeProto, ValueInfoProto, attribute_proto::AttributeType,
};

/// The opset the graphs are written for: LayerNormalization is an op from 17; GELU is written as
/// erf (exact, as ours), so 17 is enough; a higher `--opset` only raises the import.
pub const MIN_OPSET: i64 = 17;

/// One node attribute.
pub enum Attr {
    Int(i64),
    Ints(Vec<i64>),
    Float(f32),
}

/// A dimension of a graph input or output: fixed, or named (dynamic: the batch).
#[derive(Clone)]
pub enum Dim {
    Fixed(usize),
    Named(&'static str),
}

pub struct Graph {
    name: String,
    nodes: Vec<NodeProto>,
    inits: BTreeMap<String, TensorProto>,
    inputs: Vec<ValueInfoProto>,
    outputs: Vec<ValueInfoProto>,
    next: usize,
    /// Transposes and slices of initialisers, made once (`"T weight"` → node output).
    derived: BTreeMap<String, String>,
}

fn value_info(name: &str, elem: DataType, dims: &[Dim]) -> ValueInfoProto {
    let mut shape = TensorShapeProto::new();
    for d in dims {
        let mut dim = Dimension::new();
        dim.value = Some(match d {
            Dim::Fixed(n) => dimension::Value::DimValue(*n as i64),
            Dim::Named(s) => dimension::Value::DimParam(s.to_string()),
        });
        shape.dim.push(dim);
    }
    let mut t = type_proto::Tensor::new();
    t.elem_type = elem as i32;
    t.shape = protobuf::MessageField::some(shape);
    let mut tp = TypeProto::new();
    tp.value = Some(Value::TensorType(t));
    let mut v = ValueInfoProto::new();
    v.name = name.to_string();
    v.type_ = protobuf::MessageField::some(tp);
    v
}

/// A candle tensor (f32, u32 or i64) as an ONNX initialiser (u32 becomes i64).
fn tensor_proto(name: &str, t: &Tensor) -> anyhow::Result<TensorProto> {
    let mut p = TensorProto::new();
    p.name = name.to_string();
    p.dims = t.dims().iter().map(|&d| d as i64).collect();
    let flat = t.flatten_all()?;
    match t.dtype() {
        DType::F32 | DType::F64 | DType::BF16 | DType::F16 => {
            p.data_type = DataType::FLOAT as i32;
            p.raw_data = flat.to_dtype(DType::F32)?.to_vec1::<f32>()?.iter().flat_map(|x| x.to_le_bytes()).collect();
        }
        DType::U32 | DType::I64 | DType::U8 => {
            p.data_type = DataType::INT64 as i32;
            p.raw_data = flat.to_dtype(DType::I64)?.to_vec1::<i64>()?.iter().flat_map(|x| x.to_le_bytes()).collect();
        }
        other => bail!("initialiser {name}: dtype {other:?} cannot be exported"),
    }
    Ok(p)
}

impl Graph {
    pub fn new(name: &str) -> Self {
        let (nodes, inits, inputs, outputs, derived) = Default::default();
        Self { name: name.into(), nodes, inits, inputs, outputs, next: 0, derived }
    }

    pub fn input(&mut self, name: &str, elem: DataType, dims: &[Dim]) -> String {
        self.inputs.push(value_info(name, elem, dims));
        name.to_string()
    }

    /// Names `value` as graph output `name` (an Identity node when it has another name).
    pub fn output(&mut self, value: &str, name: &str, elem: DataType, dims: &[Dim]) {
        if value != name {
            let mut n = NodeProto::new();
            n.op_type = "Identity".into();
            n.input = vec![value.to_string()];
            n.output = vec![name.to_string()];
            n.name = format!("output_{name}");
            self.nodes.push(n);
        }
        self.outputs.push(value_info(name, elem, dims));
    }

    /// The initialiser `name` holding `t` (registered once; later calls return the same name).
    pub fn weight(&mut self, name: &str, t: &Tensor) -> anyhow::Result<String> {
        if !self.inits.contains_key(name) {
            self.inits.insert(name.to_string(), tensor_proto(name, t)?);
        }
        Ok(name.to_string())
    }

    /// The transpose of 2-D initialiser `w` (one node however often it is used).
    pub fn transposed(&mut self, w: &str) -> String {
        let key = format!("T {w}");
        if let Some(t) = self.derived.get(&key) {
            return t.clone();
        }
        let t = self.transpose(w, &[1, 0]);
        self.derived.insert(key, t.clone());
        t
    }

    /// `w[start:start+len]` along `axis` of an initialiser (one node however often it is used).
    pub fn sliced(&mut self, w: &str, axis: i64, start: usize, len: usize) -> anyhow::Result<String> {
        let key = format!("S {w} {axis} {start} {len}");
        if let Some(t) = self.derived.get(&key) {
            return Ok(t.clone());
        }
        let t = self.slice(w, axis, start, len)?;
        self.derived.insert(key, t.clone());
        Ok(t)
    }

    /// A constant initialiser with a generated name.
    pub fn constant(&mut self, t: &Tensor) -> anyhow::Result<String> {
        let name = format!("const_{}", self.next);
        self.next += 1;
        self.weight(&name, t)
    }

    pub fn scalar(&mut self, v: f32) -> anyhow::Result<String> {
        self.constant(&Tensor::new(&[v], &candle_core::Device::Cpu)?)
    }

    pub fn ints(&mut self, v: &[i64]) -> anyhow::Result<String> {
        self.constant(&Tensor::new(v, &candle_core::Device::Cpu)?)
    }

    /// A node `op` of `inputs` with one output (a fresh name, returned).
    pub fn op(&mut self, op: &str, inputs: &[&str], attrs: &[(&str, Attr)]) -> String {
        self.op_n(op, inputs, attrs, 1).remove(0)
    }

    /// A node with `n` outputs.
    pub fn op_n(&mut self, op: &str, inputs: &[&str], attrs: &[(&str, Attr)], n: usize) -> Vec<String> {
        let id = self.next;
        self.next += 1;
        let mut node = NodeProto::new();
        node.op_type = op.into();
        node.name = format!("{op}_{id}");
        node.input = inputs.iter().map(|s| s.to_string()).collect();
        node.output = (0..n).map(|i| format!("{op}_{id}_{i}")).collect();
        for (k, v) in attrs {
            let mut a = AttributeProto::new();
            a.name = k.to_string();
            match v {
                Attr::Int(i) => {
                    a.type_ = AttributeType::INT.into();
                    a.i = *i;
                }
                Attr::Ints(v) => {
                    a.type_ = AttributeType::INTS.into();
                    a.ints = v.clone();
                }
                Attr::Float(f) => {
                    a.type_ = AttributeType::FLOAT.into();
                    a.f = *f;
                }
            }
            node.attribute.push(a);
        }
        let out = node.output.clone();
        self.nodes.push(node);
        out
    }

    /// The serialised model.
    pub fn finish(self, opset: i64, doc: &str, meta: &[(&str, String)]) -> anyhow::Result<Vec<u8>> {
        anyhow::ensure!(opset >= MIN_OPSET, "--opset {opset}: the graphs need opset {MIN_OPSET} or later (LayerNormalization)");
        let mut g = GraphProto::new();
        g.name = self.name;
        g.node = self.nodes;
        g.initializer = self.inits.into_values().collect();
        g.input = self.inputs;
        g.output = self.outputs;
        let mut m = ModelProto::new();
        m.ir_version = 8;
        m.producer_name = "lafm".into();
        m.producer_version = env!("CARGO_PKG_VERSION").into();
        m.doc_string = doc.into();
        let mut op = OperatorSetIdProto::new();
        op.domain = String::new();
        op.version = opset;
        m.opset_import.push(op);
        for (k, v) in meta {
            let mut e = StringStringEntryProto::new();
            e.key = k.to_string();
            e.value = v.clone();
            m.metadata_props.push(e);
        }
        m.graph = protobuf::MessageField::some(g);
        m.write_to_bytes().context("serialising the ONNX model")
    }

    // --- ops ---------------------------------------------------------------------------------

    pub fn add(&mut self, a: &str, b: &str) -> String {
        self.op("Add", &[a, b], &[])
    }
    pub fn sub(&mut self, a: &str, b: &str) -> String {
        self.op("Sub", &[a, b], &[])
    }
    pub fn mul(&mut self, a: &str, b: &str) -> String {
        self.op("Mul", &[a, b], &[])
    }
    pub fn div(&mut self, a: &str, b: &str) -> String {
        self.op("Div", &[a, b], &[])
    }
    pub fn matmul(&mut self, a: &str, b: &str) -> String {
        self.op("MatMul", &[a, b], &[])
    }
    pub fn relu(&mut self, x: &str) -> String {
        self.op("Relu", &[x], &[])
    }
    pub fn exp(&mut self, x: &str) -> String {
        self.op("Exp", &[x], &[])
    }
    pub fn softmax(&mut self, x: &str) -> String {
        self.op("Softmax", &[x], &[("axis", Attr::Int(-1))])
    }
    pub fn transpose(&mut self, x: &str, perm: &[i64]) -> String {
        self.op("Transpose", &[x], &[("perm", Attr::Ints(perm.to_vec()))])
    }
    pub fn concat(&mut self, xs: &[&str], axis: i64) -> String {
        self.op("Concat", xs, &[("axis", Attr::Int(axis))])
    }
    pub fn gather(&mut self, table: &str, idx: &str) -> String {
        self.op("Gather", &[table, idx], &[("axis", Attr::Int(0))])
    }

    pub fn mul_scalar(&mut self, x: &str, v: f32) -> anyhow::Result<String> {
        let c = self.scalar(v)?;
        Ok(self.mul(x, &c))
    }

    pub fn add_scalar(&mut self, x: &str, v: f32) -> anyhow::Result<String> {
        let c = self.scalar(v)?;
        Ok(self.add(x, &c))
    }

    pub fn reshape(&mut self, x: &str, shape: &[i64]) -> anyhow::Result<String> {
        let s = self.ints(shape)?;
        Ok(self.op("Reshape", &[x, &s], &[]))
    }

    pub fn unsqueeze(&mut self, x: &str, axes: &[i64]) -> anyhow::Result<String> {
        let a = self.ints(axes)?;
        Ok(self.op("Unsqueeze", &[x, &a], &[]))
    }

    /// `x[..., start:start+len]` on `axis`.
    pub fn slice(&mut self, x: &str, axis: i64, start: usize, len: usize) -> anyhow::Result<String> {
        let (s, e, a) = (self.ints(&[start as i64])?, self.ints(&[(start + len) as i64])?, self.ints(&[axis])?);
        Ok(self.op("Slice", &[x, &s, &e, &a], &[]))
    }

    /// Exact GELU, 0.5 x (1 + erf(x / sqrt 2)) (opset 17 has no Gelu op).
    pub fn gelu(&mut self, x: &str) -> anyhow::Result<String> {
        let s = self.mul_scalar(x, std::f32::consts::FRAC_1_SQRT_2)?;
        let e = self.op("Erf", &[&s], &[]);
        let one = self.add_scalar(&e, 1.0)?;
        let h = self.mul(x, &one);
        self.mul_scalar(&h, 0.5)
    }

    pub fn silu(&mut self, x: &str) -> String {
        let s = self.op("Sigmoid", &[x], &[]);
        self.mul(x, &s)
    }

    /// Layer normalisation over the last axis; without weight/bias the affine part is 1/0.
    pub fn layer_norm(
        &mut self,
        x: &str,
        dim: usize,
        weight: Option<(&str, &Tensor)>,
        bias: Option<(&str, &Tensor)>,
        eps: f64,
    ) -> anyhow::Result<String> {
        let dev = candle_core::Device::Cpu;
        let w = match weight {
            Some((n, t)) => self.weight(n, t)?,
            None => self.weight(&format!("ones_{dim}"), &Tensor::ones(dim, DType::F32, &dev)?)?,
        };
        let b = match bias {
            Some((n, t)) => self.weight(n, t)?,
            None => self.weight(&format!("zeros_{dim}"), &Tensor::zeros(dim, DType::F32, &dev)?)?,
        };
        Ok(self.op("LayerNormalization", &[x, &w, &b], &[("axis", Attr::Int(-1)), ("epsilon", Attr::Float(eps as f32))]))
    }
}
