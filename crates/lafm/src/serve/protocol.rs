//! The openpi websocket wire format (SPEC §4): msgpack maps whose ndarrays are maps with **bin**
//! keys `__ndarray__`, `data` (raw C-order bytes), `dtype` (numpy dtype string), `shape`.

use anyhow::{Context, bail, ensure};
use rmpv::Value;

use super::ServeConfig;
use crate::data::DatasetSpec;

/// One decoded observation: raw images (as sent), state and prompt.
#[derive(Clone, Debug)]
pub struct Request {
    /// Per camera of the checkpoint, in its order.
    pub images: Vec<RawImage>,
    pub state: Vec<f32>,
    pub prompt: String,
    /// Optional keys of lafm's own: [`LATENT_CODE`], [`RTC_EXECUTED`], [`RTC_DELAY`].
    pub extra: Extra,
}

/// Request key fixing the latent action (lafm, fm_lac) instead of the classifier's argmax: an int.
pub const LATENT_CODE: &str = "latent_code";
/// Request key (real-time chunking): actions s executed since the previous chunk was made, an int.
pub const RTC_EXECUTED: &str = "rtc_executed";
/// Request key (real-time chunking): actions d that run before this chunk can start, an int.
pub const RTC_DELAY: &str = "rtc_delay";

/// The optional request keys, as sent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Extra {
    pub latent_code: Option<u64>,
    pub rtc_executed: Option<u64>,
    pub rtc_delay: Option<u64>,
}

/// A request error that leaves the connection open: the client gets the message as a text frame
/// (openpi-client raises it) and may send the next request (bad optional keys).
#[derive(Debug)]
pub struct Recoverable(pub String);

impl std::fmt::Display for Recoverable {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Recoverable {}

/// An HWC uint8 RGB image.
#[derive(Clone, Debug)]
pub struct RawImage {
    pub height: usize,
    pub width: usize,
    pub data: Vec<u8>,
}

/// A numpy array as sent: dtype string, shape and raw bytes.
pub struct NdArray<'a> {
    pub dtype: &'a str,
    pub shape: Vec<usize>,
    pub data: &'a [u8],
}

fn key_name(v: &Value) -> Option<&str> {
    match v {
        Value::String(s) => s.as_str(),
        Value::Binary(b) => std::str::from_utf8(b).ok(),
        _ => None,
    }
}

fn lookup<'a>(map: &'a [(Value, Value)], name: &str) -> Option<&'a Value> {
    map.iter().find(|(k, _)| key_name(k) == Some(name)).map(|(_, v)| v)
}

/// The array in `v`, or None when `v` is not an ndarray map.
pub fn as_ndarray(v: &Value) -> anyhow::Result<Option<NdArray<'_>>> {
    let Value::Map(m) = v else { return Ok(None) };
    if !matches!(lookup(m, "__ndarray__"), Some(Value::Boolean(true))) {
        return Ok(None);
    }
    let dtype = lookup(m, "dtype").and_then(key_name).context("ndarray without a dtype string")?;
    let shape = match lookup(m, "shape") {
        Some(Value::Array(dims)) => dims
            .iter()
            .map(|d| d.as_u64().map(|x| x as usize).context("ndarray shape holds a non-integer"))
            .collect::<anyhow::Result<Vec<_>>>()?,
        _ => bail!("ndarray without a shape list"),
    };
    let data = match lookup(m, "data") {
        Some(Value::Binary(b)) => b.as_slice(),
        _ => bail!("ndarray without binary data"),
    };
    let item = dtype_size(dtype)?;
    let want = shape.iter().try_fold(item, |n, &d| n.checked_mul(d)).context("ndarray shape overflows")?;
    ensure!(data.len() == want, "ndarray {dtype} {shape:?} needs {want} bytes, got {}", data.len());
    Ok(Some(NdArray { dtype, shape, data }))
}

fn dtype_size(dtype: &str) -> anyhow::Result<usize> {
    let (order, kind) = dtype.split_at(dtype.len().min(1));
    ensure!(matches!(order, "<" | "|" | "="), "dtype '{dtype}': only little-endian arrays are read");
    Ok(match kind {
        "u1" | "i1" | "b1" => 1,
        "u2" | "i2" | "f2" => 2,
        "u4" | "i4" | "f4" => 4,
        "u8" | "i8" | "f8" => 8,
        _ => bail!("dtype '{dtype}' is not a numeric dtype"),
    })
}

impl NdArray<'_> {
    /// The values as f32 (any numeric dtype but float16).
    pub fn to_f32(&self) -> anyhow::Result<Vec<f32>> {
        let d = self.data;
        macro_rules! conv {
            ($t:ty, $n:expr) => {
                d.chunks_exact($n).map(|c| <$t>::from_le_bytes(c.try_into().unwrap()) as f32).collect()
            };
        }
        Ok(match &self.dtype[1..] {
            "u1" | "b1" => d.iter().map(|&x| x as f32).collect(),
            "i1" => d.iter().map(|&x| x as i8 as f32).collect(),
            "u2" => conv!(u16, 2),
            "i2" => conv!(i16, 2),
            "u4" => conv!(u32, 4),
            "i4" => conv!(i32, 4),
            "f4" => conv!(f32, 4),
            "u8" => conv!(u64, 8),
            "i8" => conv!(i64, 8),
            "f8" => conv!(f64, 8),
            other => bail!("dtype '{other}' cannot be read as float"),
        })
    }
}

/// An ndarray map as the Python client writes it.
pub fn ndarray(dtype: &str, shape: &[usize], data: Vec<u8>) -> Value {
    let bin = |s: &str| Value::Binary(s.as_bytes().to_vec());
    Value::Map(vec![
        (bin("__ndarray__"), Value::Boolean(true)),
        (bin("data"), Value::Binary(data)),
        (bin("dtype"), Value::from(dtype)),
        (bin("shape"), Value::Array(shape.iter().map(|&d| Value::from(d as u64)).collect())),
    ])
}

pub fn f32_array(shape: &[usize], values: &[f32]) -> Value {
    ndarray("<f4", shape, values.iter().flat_map(|x| x.to_le_bytes()).collect())
}

pub fn pack(v: &Value) -> Vec<u8> {
    let mut out = Vec::new();
    rmpv::encode::write_value(&mut out, v).expect("writing to a Vec cannot fail");
    out
}

pub fn unpack(bytes: &[u8]) -> anyhow::Result<Value> {
    let mut r = bytes;
    let v = rmpv::decode::read_value(&mut r).context("request is not valid msgpack")?;
    ensure!(r.is_empty(), "request has {} bytes after its msgpack value", r.len());
    Ok(v)
}

/// A map with string keys.
pub fn str_map(entries: Vec<(&str, Value)>) -> Value {
    Value::Map(entries.into_iter().map(|(k, v)| (Value::from(k), v)).collect())
}

/// The answer to a control message.
#[derive(Debug, PartialEq)]
pub struct ControlAck {
    /// `{"__ack__": <name>}`.
    pub reply: Value,
    /// episode_start or episode_end: the connection's episode state (temporal ensembling) resets.
    pub episode_boundary: bool,
}

/// Current openpi clients (`examples/libero/main.py`) bracket each episode with control messages
/// `{"__ctrl__": "episode_start" | "episode_end", ...}`; openpi's server answers `{"__ack__": <name>}`
/// (`"ignored"` for other names). The answer to such a message, `None` for an observation.
pub fn control_ack(bytes: &[u8]) -> Option<ControlAck> {
    // Control messages are a few short fields; observations with images are far larger.
    if bytes.len() > 4096 {
        return None;
    }
    let Ok(Value::Map(m)) = unpack(bytes) else { return None };
    let (ack, episode_boundary) = match lookup(&m, "__ctrl__").map(key_name)? {
        Some(name @ ("episode_start" | "episode_end")) => (name.to_string(), true),
        _ => ("ignored".into(), false),
    };
    Some(ControlAck { reply: str_map(vec![("__ack__", Value::from(ack))]), episode_boundary })
}

/// Decodes an observation per `cfg`: every mapped camera, the state and the prompt must be there.
pub fn parse_request(bytes: &[u8], cfg: &ServeConfig, spec: &DatasetSpec) -> anyhow::Result<Request> {
    let v = unpack(bytes)?;
    let Value::Map(m) = &v else { bail!("request must be a msgpack map of observation keys, got {}", kind(&v)) };
    let get = |name: &str| {
        lookup(m, name).with_context(|| {
            let keys: Vec<&str> = m.iter().filter_map(|(k, _)| key_name(k)).collect();
            format!("missing key '{name}' (request keys: {})", keys.join(", "))
        })
    };
    let mut images = Vec::with_capacity(spec.cameras.len());
    for feature in &spec.cameras {
        let key = cfg.request_key(feature);
        let a =
            as_ndarray(get(key)?).with_context(|| format!("'{key}'"))?.with_context(|| format!("'{key}': expected an image ndarray"))?;
        images.push(image(&a).with_context(|| format!("'{key}'"))?);
    }
    let sv = get(&cfg.state_key)?;
    let state = match as_ndarray(sv).with_context(|| format!("'{}'", cfg.state_key))? {
        Some(a) => {
            ensure!(
                a.shape.len() <= 1 || a.shape.iter().rev().skip(1).all(|&d| d == 1),
                "'{}': state shape {:?} is not a vector",
                cfg.state_key,
                a.shape
            );
            a.to_f32()?
        }
        None => match sv {
            Value::Array(xs) => {
                xs.iter().map(|x| x.as_f64().map(|f| f as f32).context("state list holds a non-number")).collect::<anyhow::Result<_>>()?
            }
            other => bail!("'{}': expected a state ndarray, got {}", cfg.state_key, kind(other)),
        },
    };
    ensure!(state.len() == spec.state_dim, "'{}': {} state values, the checkpoint expects {}", cfg.state_key, state.len(), spec.state_dim);
    ensure!(state.iter().all(|x| x.is_finite()), "'{}': state holds NaN or infinity", cfg.state_key);
    let prompt = match get(&cfg.prompt_key)? {
        Value::String(s) => s.as_str().context("prompt is not UTF-8")?.to_string(),
        Value::Binary(b) => String::from_utf8(b.clone()).context("prompt is not UTF-8")?,
        other => bail!("'{}': expected a prompt string, got {}", cfg.prompt_key, kind(other)),
    };
    let int = |name: &str| -> anyhow::Result<Option<u64>> {
        match lookup(m, name) {
            None | Some(Value::Nil) => Ok(None),
            Some(Value::Integer(i)) => match i.as_u64() {
                Some(u) => Ok(Some(u)),
                None => Err(Recoverable(format!("'{name}': must be a non-negative integer, got {i}")).into()),
            },
            Some(other) => Err(Recoverable(format!("'{name}': must be a non-negative integer, got {}", kind(other))).into()),
        }
    };
    let extra = Extra { latent_code: int(LATENT_CODE)?, rtc_executed: int(RTC_EXECUTED)?, rtc_delay: int(RTC_DELAY)? };
    Ok(Request { images, state, prompt, extra })
}

fn image(a: &NdArray) -> anyhow::Result<RawImage> {
    ensure!(a.dtype == "|u1", "images must be uint8 (dtype |u1), got {}", a.dtype);
    match a.shape[..] {
        [h, w, 3] if h > 0 && w > 0 => Ok(RawImage { height: h, width: w, data: a.data.to_vec() }),
        [3, h, w] if h > 0 && w > 0 => {
            let plane = h * w;
            let data = (0..plane).flat_map(|p| (0..3).map(move |c| (c, p))).map(|(c, p)| a.data[c * plane + p]).collect();
            Ok(RawImage { height: h, width: w, data })
        }
        _ => bail!("image shape {:?} is neither HWC [H, W, 3] nor CHW [3, H, W]", a.shape),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Nil => "nil",
        Value::Boolean(_) => "a boolean",
        Value::Integer(_) | Value::F32(_) | Value::F64(_) => "a number",
        Value::String(_) => "a string",
        Value::Binary(_) => "bytes",
        Value::Array(_) => "a list",
        Value::Map(_) => "a map",
        Value::Ext(..) => "an extension value",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ndarrays_round_trip_and_bad_ones_are_named() {
        let v = unpack(&pack(&f32_array(&[2, 3], &[1.0, -2.0, 3.5, 0.0, 1e-3, 7.0]))).unwrap();
        let a = as_ndarray(&v).unwrap().unwrap();
        assert_eq!((a.dtype, a.shape.clone()), ("<f4", vec![2, 3]));
        assert_eq!(a.to_f32().unwrap(), vec![1.0, -2.0, 3.5, 0.0, 1e-3, 7.0]);
        let f64s: Vec<u8> = [0.25f64, -4.0].iter().flat_map(|x| x.to_le_bytes()).collect();
        assert_eq!(as_ndarray(&ndarray("<f8", &[2], f64s)).unwrap().unwrap().to_f32().unwrap(), vec![0.25, -4.0]);
        let e = as_ndarray(&ndarray("<f4", &[3], vec![0; 8])).err().unwrap();
        assert!(format!("{e:#}").contains("needs 12 bytes, got 8"), "{e:#}");
        let e = as_ndarray(&ndarray(">f4", &[1], vec![0; 4])).err().unwrap();
        assert!(format!("{e:#}").contains("little-endian"), "{e:#}");
        assert!(as_ndarray(&Value::from("x")).unwrap().is_none());
    }

    #[test]
    fn control_messages_are_acknowledged_observations_are_not() {
        let start = str_map(vec![("__ctrl__", Value::from("episode_start")), ("__episode_id__", Value::from(3))]);
        let ack = |v: &Value| control_ack(&pack(v)).map(|a| pack(&a.reply));
        assert_eq!(ack(&start), Some(pack(&str_map(vec![("__ack__", Value::from("episode_start"))]))));
        let boundary = |v: &Value| control_ack(&pack(v)).map(|a| a.episode_boundary);
        assert_eq!(boundary(&start), Some(true));
        assert_eq!(boundary(&str_map(vec![("__ctrl__", Value::from("reset"))])), Some(false));
        let end = str_map(vec![("__ctrl__", Value::from("episode_end")), ("__success__", Value::Boolean(true))]);
        assert_eq!(ack(&end), Some(pack(&str_map(vec![("__ack__", Value::from("episode_end"))]))));
        assert_eq!(
            ack(&str_map(vec![("__ctrl__", Value::from("reset"))])),
            Some(pack(&str_map(vec![("__ack__", Value::from("ignored"))])))
        );
        assert_eq!(ack(&str_map(vec![("observation/state", f32_array(&[8], &[0.0; 8])), ("prompt", Value::from("x"))])), None);
        assert_eq!(control_ack(b"\xc1"), None);
    }

    #[test]
    fn chw_images_become_hwc() {
        let chw: Vec<u8> = (0..12).collect();
        let im = image(&NdArray { dtype: "|u1", shape: vec![3, 2, 2], data: &chw }).unwrap();
        assert_eq!((im.height, im.width), (2, 2));
        assert_eq!(im.data, vec![0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11]);
    }
}
