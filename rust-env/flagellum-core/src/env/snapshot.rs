//! Environment snapshots: an environment's whole state as bytes, restored
//! bit for bit (the basis of pickling, checkpoints, tree search and
//! debugging).
//!
//! A snapshot is the environment itself serialized: its config, the robot
//! and its drive (integrator state, gait blend, controllers' memories), the
//! episode (path, waypoint manager, beat ring, clock) and the random
//! generator's state, so a restored environment continues with exactly the
//! numbers the original would have produced. Nothing is re-created from a
//! seed.
//!
//! The format (3) is CBOR (RFC 8949, [`ciborium`]): a header map (magic,
//! format version, kind, a 64-bit FNV-1a checksum of the tables and the
//! body), the shared tables (a CBOR list as a byte string) and the body, the
//! environment's own CBOR, as a byte string. A shared table is a large
//! immutable `Arc` many environments hold (a vessel's flow table, a gait's
//! fitted table; fields marked with [`crate::shared_table`]): it is stored once and the body
//! holds its index, and loading builds it once and hands every reference the
//! same `Arc`, so a batch of N environments saves one table, not 2N, and a
//! restored batch shares it as a freshly built one does. Format 2 (one copy per
//! reference) is refused naming both formats. Binary, so every `f64` (NaN and
//! infinities included) keeps its bits, and self-describing, which the
//! configs' tagged and untagged enums need. A snapshot is meant to be read by
//! the build that wrote it; another build refuses it with a decoding error
//! naming the field that changed, never with wrong numbers. A robot in a
//! custom Rust flow field ([`crate::fluid::Flow::Custom`]) has no serialized
//! form and is refused.
//!
//! **Snapshots are untrusted input** (issue 24): a pickle or a file may come
//! from anywhere, and bytes that decode must still never make an environment
//! panic or carry a NaN on. Loading therefore checks, before anything is
//! replaced: the header, the checksum (accidental corruption: a flipped bit
//! is refused), that no byte trails the snapshot, that every table index
//! exists, and then the tables and the body as data (each table against the
//! fresh environment's, `tables[i]` naming it): its config goes through the normal config checks (by building a
//! fresh environment of that config, reset), and the body must have that
//! environment's shape ([`check_shape`]): the same fields and enum variants,
//! the same array lengths (but the episode's waypoints), the same integers
//! (lengths, indices, dimensions, sub-step counts, integrator limits) except
//! the counters of the state, each checked against its range (ring indices
//! within their ring, the target waypoint within the path, random generator
//! words free), finite floats wherever the fresh environment's are, and a
//! waypoint list that is a valid path. The checksum is not a signature: it
//! catches corruption, the checks catch the rest.

mod shape;

use crate::shared_table::{with_tables_read, with_tables_written};

use ciborium::Value;
use serde::Serialize;
use serde::de::DeserializeOwned;
pub(crate) use shape::{check_shape, check_tables};

use crate::error::{Error, Result};

/// First field of every snapshot.
const MAGIC: &str = "flagellum-state";
/// Layout of the header; raised when it changes (2: checksum, body as bytes;
/// 3: shared tables stored once, the body referring to them by index).
const FORMAT_VERSION: u32 = 3;

/// FNV-1a's offset basis.
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// 64-bit FNV-1a of `h`'s input followed by `bytes`: any one flipped bit
/// changes it.
fn fnv_extend(h: u64, bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// The checksum of a format-3 snapshot: FNV-1a of the tables' bytes followed
/// by the body's.
fn sealed_checksum(tables: &[u8], body: &[u8]) -> u64 {
    fnv_extend(fnv_extend(FNV_OFFSET, tables), body)
}

fn bad(what: impl Into<String>) -> Error {
    Error::input("state", what)
}

/// CBOR bytes of `value`.
fn to_cbor<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    ciborium::into_writer(value, &mut out).map_err(|e| bad(format!("cannot be saved: {e}")))?;
    Ok(out)
}

/// One CBOR item filling `bytes` exactly (`what` names it in errors).
fn read_exact_value(bytes: &[u8], what: &str) -> Result<Value> {
    let mut rest = bytes;
    let v: Value = ciborium::from_reader(&mut rest).map_err(|e| {
        bad(format!(
            "is not a flagellum environment snapshot ({what}: {e})"
        ))
    })?;
    if !rest.is_empty() {
        return Err(bad(format!(
            "has {} trailing bytes after its {what}",
            rest.len()
        )));
    }
    Ok(v)
}

/// `value` as a snapshot of kind `kind`: its shared tables ([`crate::shared_table`])
/// stored once, before the body.
pub(crate) fn encode<T: Serialize>(kind: &str, value: &T) -> Result<Vec<u8>> {
    let (body, tables) = with_tables_written(|| to_cbor(value));
    let body = body?;
    let tables = to_cbor(&Value::Array(tables))?;
    let header = Value::Map(vec![
        (Value::from("magic"), Value::from(MAGIC)),
        (Value::from("version"), Value::from(FORMAT_VERSION)),
        (Value::from("kind"), Value::from(kind)),
        (
            Value::from("checksum"),
            Value::from(sealed_checksum(&tables, &body)),
        ),
        (Value::from("tables"), Value::Bytes(tables)),
        (Value::from("body"), Value::Bytes(body)),
    ]);
    to_cbor(&header)
}

/// A snapshot's contents: the body and the shared tables it refers to.
pub(crate) struct Decoded {
    /// The environment's tree, tables as indices.
    pub body: Value,
    /// The shared tables' trees.
    pub tables: Vec<Value>,
}

/// The body and tables of a snapshot of kind `kind` as CBOR trees, header
/// and checksum checked; names what is wrong otherwise.
pub(crate) fn decode_value(kind: &str, bytes: &[u8]) -> Result<Decoded> {
    let header = read_exact_value(bytes, "header")?;
    let Value::Map(fields) = header else {
        return Err(bad("is not a flagellum environment snapshot (no header)"));
    };
    let field = |name: &str| {
        fields
            .iter()
            .find(|(k, _)| k.as_text() == Some(name))
            .map(|(_, v)| v)
    };
    if field("magic").and_then(Value::as_text) != Some(MAGIC) {
        return Err(bad(
            "is not a flagellum environment snapshot (no `flagellum-state` header)",
        ));
    }
    let version = field("version").and_then(Value::as_integer);
    if version != Some(FORMAT_VERSION.into()) {
        let shown = version.map_or("none".to_string(), |v| i128::from(v).to_string());
        return Err(bad(format!(
            "has snapshot format {shown}, this build reads format {FORMAT_VERSION} only \
             (format 2, before shared tables, is not read: load it with the build that wrote it)"
        )));
    }
    let got_kind = field("kind").and_then(Value::as_text).unwrap_or("?");
    if got_kind != kind {
        let shown: String = got_kind.chars().take(60).collect();
        return Err(bad(format!("is a snapshot of a {shown}, not of a {kind}")));
    }
    let (Some(sum), Some(tables), Some(body)) = (
        field("checksum").and_then(Value::as_integer),
        field("tables").and_then(Value::as_bytes),
        field("body").and_then(Value::as_bytes),
    ) else {
        return Err(bad("has no checksum, no tables or no body"));
    };
    if u64::try_from(sum).ok() != Some(sealed_checksum(tables, body)) || fields.len() != 6 {
        return Err(bad("is corrupt: its checksum does not match its contents"));
    }
    let Value::Array(tables) = read_exact_value(tables, "tables")? else {
        return Err(bad("has tables that are not a list"));
    };
    Ok(Decoded {
        body: read_exact_value(body, "body")?,
        tables,
    })
}

/// The snapshot `d` as `T`, table references resolved (each table built
/// once and shared); names the failing field.
pub(crate) fn read_decoded<T: DeserializeOwned>(d: &Decoded) -> Result<T> {
    with_tables_read(d.tables.clone(), || from_value(&d.body))
}

/// `value` as it is written in a snapshot: its tree (tables as indices)
/// and the tables' trees.
pub(crate) fn to_value_with_tables<T: Serialize + ?Sized>(value: &T) -> Result<Decoded> {
    let (body, tables) = with_tables_written(|| to_value(value));
    Ok(Decoded {
        body: body?,
        tables,
    })
}

/// The body tree as `T`; names the failing field.
pub(crate) fn from_value<T: DeserializeOwned>(body: &Value) -> Result<T> {
    body.deserialized()
        .map_err(|e| bad(format!("cannot be read by this build ({e})")))
}

/// `value` as a CBOR tree.
pub(crate) fn to_value<T: Serialize + ?Sized>(value: &T) -> Result<Value> {
    Value::serialized(value).map_err(|e| bad(format!("cannot be saved: {e}")))
}

/// An environment whose whole state saves to bytes and restores bit for bit.
pub trait Snapshot: Serialize + DeserializeOwned + Sized {
    /// What the header calls this kind of environment.
    const KIND: &'static str;

    /// The config the environment was built from, as bytes: two environments
    /// of one config have the same key.
    fn config_key(&self) -> Result<Vec<u8>>;

    /// A fresh environment of this one's config, reset with seed 0: the
    /// config goes through the normal checks, and the result is what a
    /// loaded state's shape is checked against.
    fn reference(&self) -> Result<Self>;

    /// The whole state as bytes.
    fn save_state(&self) -> Result<Vec<u8>> {
        encode(Self::KIND, self)
    }

    /// An environment from [`Snapshot::save_state`]'s bytes, checked as
    /// untrusted input (module docs); `InvalidInput` on `state` (or the
    /// config's field) naming what is wrong.
    fn load_state(bytes: &[u8]) -> Result<Self> {
        let got = decode_value(Self::KIND, bytes)?;
        let env: Self = read_decoded(&got)?;
        let fresh = env.reference().map_err(invalid_config_in_state)?;
        let want = to_value_with_tables(&fresh)?;
        check_tables(&got.tables, &want.tables)?;
        check_shape("", "", &got.body, &want.body)?;
        Ok(env)
    }

    /// Replaces this environment's state by the snapshot's, which must come
    /// from an environment of the same config (else `InvalidInput` on
    /// `state`, and `self` is unchanged).
    fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        let other = Self::load_state(bytes)?;
        if other.config_key()? != self.config_key()? {
            return Err(Error::input(
                "state",
                format!(
                    "comes from a {} of another config; build the environment from that \
                     config (or unpickle it) instead",
                    Self::KIND
                ),
            ));
        }
        *self = other;
        Ok(())
    }
}

/// A config error inside a snapshot, as an error on `state` that keeps the
/// field and the reason.
pub(crate) fn invalid_config_in_state(e: Error) -> Error {
    match e {
        Error::InvalidConfig { field, reason } | Error::InvalidInput { field, reason } => bad(
            format!("holds an invalid config: field `{field}`: {reason}"),
        ),
        other => bad(format!("holds a config that cannot be built: {other}")),
    }
}

/// The config `cfg` as comparable bytes (see [`Snapshot::config_key`]).
pub(crate) fn config_bytes<C: Serialize>(cfg: &C) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    ciborium::into_writer(cfg, &mut out)
        .map_err(|e| Error::input("state", format!("config cannot be saved: {e}")))?;
    Ok(out)
}

impl Snapshot for super::SwimEnv {
    const KIND: &'static str = "SwimEnv";

    fn config_key(&self) -> Result<Vec<u8>> {
        config_bytes(self.config())
    }

    fn reference(&self) -> Result<Self> {
        let mut env = super::SwimEnv::new(self.config().clone())?;
        let mut obs = vec![0.0f32; env.obs_dim()];
        env.reset(Some(0), &mut obs)?;
        Ok(env)
    }
}

impl Snapshot for super::PathEnv {
    const KIND: &'static str = "PathEnv";

    fn config_key(&self) -> Result<Vec<u8>> {
        config_bytes(self.config())
    }

    fn reference(&self) -> Result<Self> {
        let mut env = super::PathEnv::new(self.config().clone())?;
        let mut obs = vec![0.0f32; env.obs_dim()];
        env.reset(Some(0), &mut obs)?;
        Ok(env)
    }
}
