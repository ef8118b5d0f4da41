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
//! The format is CBOR (RFC 8949, [`ciborium`]) behind a small header (magic,
//! format version, kind): binary, so every `f64` (NaN and infinities
//! included) keeps its bits, and self-describing, which the configs' tagged
//! and untagged enums need. A snapshot is meant to be read by the build that
//! wrote it; another build refuses it with a decoding error naming the field
//! that changed, never with wrong numbers. A robot in a custom Rust flow field
//! ([`crate::fluid::Flow::Custom`]) has no serialized form and is refused.

use serde::de::{DeserializeOwned, IgnoredAny};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// First field of every snapshot.
const MAGIC: &str = "flagellum-state";
/// Layout of the header; raised when it changes.
const FORMAT_VERSION: u32 = 1;

/// The header and body as written.
#[derive(Serialize)]
struct Written<'a, T> {
    magic: &'a str,
    version: u32,
    kind: &'a str,
    body: &'a T,
}

/// The header as read, the body skipped.
#[derive(Deserialize)]
struct Header {
    magic: String,
    version: u32,
    kind: String,
    #[allow(dead_code)]
    body: IgnoredAny,
}

/// The header and body as read.
#[derive(Deserialize)]
struct Read<T> {
    body: T,
}

/// `value` as a snapshot of kind `kind`.
pub(crate) fn encode<T: Serialize>(kind: &str, value: &T) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let written = Written {
        magic: MAGIC,
        version: FORMAT_VERSION,
        kind,
        body: value,
    };
    ciborium::into_writer(&written, &mut out)
        .map_err(|e| Error::input("state", format!("cannot be saved: {e}")))?;
    Ok(out)
}

/// The value of a snapshot of kind `kind`; names what is wrong otherwise.
pub(crate) fn decode<T: DeserializeOwned>(kind: &str, bytes: &[u8]) -> Result<T> {
    let bad = |what: String| Error::input("state", what);
    let header: Header = ciborium::from_reader(bytes)
        .map_err(|e| bad(format!("is not a flagellum environment snapshot ({e})")))?;
    if header.magic != MAGIC {
        return Err(bad(format!(
            "is not a flagellum environment snapshot (starts with {:?})",
            header.magic
        )));
    }
    if header.version != FORMAT_VERSION {
        return Err(bad(format!(
            "has snapshot format {}, this build reads format {FORMAT_VERSION}",
            header.version
        )));
    }
    if header.kind != kind {
        return Err(bad(format!(
            "is a snapshot of a {}, not of a {kind}",
            header.kind
        )));
    }
    let read: Read<T> = ciborium::from_reader(bytes)
        .map_err(|e| bad(format!("cannot be read by this build ({e})")))?;
    Ok(read.body)
}

/// An environment whose whole state saves to bytes and restores bit for bit.
pub trait Snapshot: Serialize + DeserializeOwned + Sized {
    /// What the header calls this kind of environment.
    const KIND: &'static str;

    /// The config the environment was built from, as bytes: two environments
    /// of one config have the same key.
    fn config_key(&self) -> Result<Vec<u8>>;

    /// The whole state as bytes.
    fn save_state(&self) -> Result<Vec<u8>> {
        encode(Self::KIND, self)
    }

    /// An environment from [`Snapshot::save_state`]'s bytes.
    fn load_state(bytes: &[u8]) -> Result<Self> {
        decode(Self::KIND, bytes)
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
}

impl Snapshot for super::PathEnv {
    const KIND: &'static str = "PathEnv";

    fn config_key(&self) -> Result<Vec<u8>> {
        config_bytes(self.config())
    }
}
