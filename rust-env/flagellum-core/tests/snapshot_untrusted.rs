//! Snapshots are untrusted input (issue 24): corrupt, trailing or tampered
//! bytes are refused with an `InvalidInput` on `state` naming what is wrong,
//! and whatever is accepted continues without a panic. The tampering tests
//! re-seal the body with a correct checksum (as a deliberate edit would), so
//! they exercise the checks behind the checksum.

mod common;

use ciborium::Value;
use common::Bufs;
use flagellum_core::env::{
    ActionMode, AutoresetMode, BatchEnv, BatchTask, PathEnv, PathFollowingConfig, Snapshot,
    SwimConfig, SwimEnv,
};
use flagellum_core::error::Error;
use proptest::prelude::*;
use std::sync::Arc;

/// The format's checksum (64-bit FNV-1a), written out here to pin it.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn header(bytes: &[u8]) -> Vec<(Value, Value)> {
    match ciborium::from_reader::<Value, _>(bytes).unwrap() {
        Value::Map(m) => m,
        other => panic!("header {other:?}"),
    }
}

fn entry<'a>(m: &'a mut [(Value, Value)], key: &str) -> &'a mut Value {
    &mut m
        .iter_mut()
        .find(|(k, _)| k.as_text() == Some(key))
        .unwrap()
        .1
}

/// The CBOR tree stored as bytes in the header's field `key`.
fn part(bytes: &[u8], key: &str) -> Value {
    let mut h = header(bytes);
    let b = entry(&mut h, key).as_bytes().unwrap().clone();
    ciborium::from_reader(&b[..]).unwrap()
}

/// The body of a snapshot as a CBOR tree.
fn body(bytes: &[u8]) -> Value {
    part(bytes, "body")
}

/// The shared tables of a snapshot (a CBOR array of trees).
fn tables(bytes: &[u8]) -> Value {
    part(bytes, "tables")
}

fn cbor(v: &Value) -> Vec<u8> {
    let mut b = Vec::new();
    ciborium::into_writer(v, &mut b).unwrap();
    b
}

/// `bytes` with its tables and body replaced and the checksum (FNV-1a of the
/// tables' bytes followed by the body's) recomputed.
fn reseal_all(bytes: &[u8], tables: &Value, body: &Value) -> Vec<u8> {
    let (t, b) = (cbor(tables), cbor(body));
    let mut h = header(bytes);
    *entry(&mut h, "checksum") = Value::from(fnv1a(&[t.as_slice(), b.as_slice()].concat()));
    *entry(&mut h, "tables") = Value::Bytes(t);
    *entry(&mut h, "body") = Value::Bytes(b);
    cbor(&Value::Map(h))
}

/// `bytes` with its body replaced by `body` and the checksum recomputed.
fn reseal(bytes: &[u8], body: &Value) -> Vec<u8> {
    reseal_all(bytes, &tables(bytes), body)
}

/// The tree node at a dotted path (`a.b.3.c`).
fn node<'a>(v: &'a mut Value, path: &str) -> &'a mut Value {
    let mut cur = v;
    for part in path.split('.') {
        cur = match cur {
            Value::Map(m) => entry(m, part),
            Value::Array(a) => &mut a[part.parse::<usize>().unwrap()],
            other => panic!("{part} in {other:?}"),
        };
    }
    cur
}

/// An edit of a snapshot's body tree.
type Tamper = Box<dyn Fn(&mut Value)>;

fn stepped_path(mode: ActionMode) -> PathEnv {
    let mut env = PathEnv::new(PathFollowingConfig {
        action_mode: mode,
        ..PathFollowingConfig::default()
    })
    .unwrap();
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(Some(3), &mut obs).unwrap();
    for _ in 0..2 {
        env.step(&vec![0.4; env.action_dim()], &mut obs).unwrap();
    }
    env
}

fn refused(r: Result<impl Sized, Error>) -> String {
    match r {
        Err(e @ Error::InvalidInput { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("`state`") && msg.len() < 400, "{msg}");
            msg
        }
        Err(other) => panic!("expected InvalidInput, got {other}"),
        Ok(_) => panic!("accepted"),
    }
}

#[test]
fn a_saved_state_loads_and_a_corrupt_or_padded_one_is_refused() {
    let env = stepped_path(ActionMode::Waveform);
    let bytes = env.save_state().unwrap();
    PathEnv::load_state(&bytes).unwrap();
    // Trailing garbage (it was accepted).
    let mut padded = bytes.clone();
    padded.extend_from_slice(b"junk");
    assert!(refused(PathEnv::load_state(&padded)).contains("trailing"));
    // A flipped bit anywhere in the body fails the checksum (or the header).
    let n = bytes.len();
    for i in [n / 3, n / 2, n - 9, n - 1] {
        let mut flipped = bytes.clone();
        flipped[i] ^= 0x10;
        refused(PathEnv::load_state(&flipped));
    }
    let mut flipped = bytes.clone();
    flipped[n - 1] ^= 0x01;
    assert!(refused(PathEnv::load_state(&flipped)).contains("checksum"));
}

#[test]
fn a_tampered_waypoint_index_is_refused() {
    let env = stepped_path(ActionMode::Waveform);
    let bytes = env.save_state().unwrap();
    let mut b = body(&bytes);
    *node(&mut b, "ep.wm.target") = Value::from(u64::MAX);
    let msg = refused(PathEnv::load_state(&reseal(&bytes, &b)));
    assert!(
        msg.contains("ep.wm.target") && msg.contains("[1, 5]"),
        "{msg}"
    );
    *node(&mut b, "ep.wm.target") = Value::from(0u64);
    refused(PathEnv::load_state(&reseal(&bytes, &b)));
    // In range it is accepted and the episode continues.
    *node(&mut b, "ep.wm.target") = Value::from(4u64);
    let mut env = PathEnv::load_state(&reseal(&bytes, &b)).unwrap();
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.step(&[0.0, 0.0], &mut obs).unwrap();
}

#[test]
fn wrong_lengths_dimensions_and_ring_indices_are_refused() {
    let env = stepped_path(ActionMode::Torque);
    let bytes = env.save_state().unwrap();
    let cases: Vec<(&str, Tamper)> = vec![
        (
            "alpha",
            Box::new(|b| {
                node(b, "alpha").as_array_mut().unwrap().pop();
            }),
        ),
        (
            "obs_dim",
            Box::new(|b| *node(b, "obs_dim") = Value::from(3u64)),
        ),
        ("n_sub", Box::new(|b| *node(b, "n_sub") = Value::from(0u64))),
        (
            "ep.next",
            Box::new(|b| *node(b, "ep.next") = Value::from(99u64)),
        ),
        (
            "ep.filled",
            Box::new(|b| *node(b, "ep.filled") = Value::from(99u64)),
        ),
        (
            "ep.mean_angle",
            Box::new(|b| *node(b, "ep.mean_angle") = Value::Float(f64::NAN)),
        ),
    ];
    for (field, tamper) in cases {
        let mut b = body(&bytes);
        tamper(&mut b);
        let msg = refused(PathEnv::load_state(&reseal(&bytes, &b)));
        assert!(msg.contains(&format!("`{field}")), "{field}: {msg}");
    }
}

#[test]
fn an_invalid_config_inside_a_state_is_refused_naming_its_field() {
    let env = stepped_path(ActionMode::Waveform);
    let bytes = env.save_state().unwrap();
    let mut b = body(&bytes);
    // It used to be accepted and panic at the next reset.
    *node(&mut b, "cfg.reset_noise_scale") = Value::Float(f64::INFINITY);
    let msg = refused(PathEnv::load_state(&reseal(&bytes, &b)));
    assert!(msg.contains("reset_noise_scale"), "{msg}");
    let mut restored = env.clone();
    refused(restored.restore_state(&reseal(&bytes, &b)));

    let swim = SwimEnv::new(SwimConfig::default()).unwrap();
    let bytes = swim.save_state().unwrap();
    let mut b = body(&bytes);
    *node(&mut b, "cfg.max_torque") = Value::Float(1e30);
    assert!(refused(SwimEnv::load_state(&reseal(&bytes, &b))).contains("max_torque"));
}

fn batch() -> BatchEnv<PathEnv> {
    let env = PathEnv::new(PathFollowingConfig::default()).unwrap();
    let mut batch = BatchEnv::from_env(env, 2, 1, AutoresetMode::NextStep).unwrap();
    let mut b = Bufs::new(2, batch.obs_dim(), batch.n_info());
    batch.reset(Some(&[1, 2]), &mut b.view()).unwrap();
    batch
}

#[test]
fn batch_threads_are_capped_and_mixed_slots_refused() {
    let batch = batch();
    let bytes = batch.save_state().unwrap();
    let mut b = body(&bytes);
    // 1024 threads: started with this machine's cap (4 per core) instead.
    *node(&mut b, "threads") = Value::from(1024u64);
    let loaded = BatchEnv::<PathEnv>::load_state(&reseal(&bytes, &b)).unwrap();
    assert!(loaded.threads() <= flagellum_core::env::max_threads());
    *node(&mut b, "threads") = Value::from(5000u64);
    assert!(refused(BatchEnv::<PathEnv>::load_state(&reseal(&bytes, &b))).contains("threads"));

    // A slot of another config (it was accepted and failed later on `obs`).
    let mut b = body(&bytes);
    let other = PathEnv::new(PathFollowingConfig {
        action_mode: ActionMode::Torque,
        ..PathFollowingConfig::default()
    })
    .unwrap();
    let slot = node(&mut b, "slots.1");
    *node(slot, "env") = Value::serialized(&other).unwrap();
    let msg = refused(BatchEnv::<PathEnv>::load_state(&reseal(&bytes, &b)));
    assert!(msg.contains("slot 1"), "{msg}");

    let mut b = body(&bytes);
    node(&mut b, "slots.0.final_info")
        .as_array_mut()
        .unwrap()
        .pop();
    let msg = refused(BatchEnv::<PathEnv>::load_state(&reseal(&bytes, &b)));
    assert!(msg.contains("slots[0].final_info"), "{msg}");
}

// -- mutated snapshots: refused, or a continuation without a panic ----------------------

/// Every node of a tree, as paths of indices (map entries and array elements).
fn paths(v: &Value, prefix: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
    out.push(prefix.clone());
    let children: Vec<&Value> = match v {
        Value::Map(m) => m.iter().map(|(_, v)| v).collect(),
        Value::Array(a) => a.iter().collect(),
        _ => vec![],
    };
    // Long arrays (tables, flow samples) contribute a few elements only.
    let n = children.len();
    for (i, c) in children.into_iter().enumerate() {
        if n > 8 && i > 2 && i + 2 < n {
            continue;
        }
        prefix.push(i);
        paths(c, prefix, out);
        prefix.pop();
    }
}

fn at<'a>(v: &'a mut Value, path: &[usize]) -> &'a mut Value {
    let mut cur = v;
    for &i in path {
        cur = match cur {
            Value::Map(m) => &mut m[i].1,
            Value::Array(a) => &mut a[i],
            _ => unreachable!(),
        };
    }
    cur
}

/// Mutation `kind` (any number) of a node; `x` supplies a random value.
fn mutate(v: &mut Value, kind: u8, x: u64) {
    let floats = [
        f64::NAN,
        f64::INFINITY,
        -1e300,
        0.0,
        -1.0,
        1e-300,
        7.5,
        1e15,
    ];
    let ints = [0u64, 1, 2, u64::MAX, 1 << 40, 1000];
    *v = match (&*v, kind % 6) {
        (Value::Integer(_), 0..=2) => Value::from(ints[(x % 6) as usize]),
        (Value::Integer(i), _) => Value::from(i128::from(*i) as i64 - 1 - (x % 3) as i64),
        (Value::Float(_), 0..=3) => Value::Float(floats[(x % 8) as usize]),
        (Value::Float(f), _) => Value::Float(f * (1.0 + (x % 1000) as f64)),
        (Value::Bool(b), _) => Value::Bool(!b),
        (Value::Text(_), _) => Value::Text(["x", "Torque", "Heading", ""][(x % 4) as usize].into()),
        (Value::Array(a), 0..=2) => {
            let mut a = a.clone();
            a.pop();
            Value::Array(a)
        }
        (Value::Array(a), 3 | 4) => {
            let mut a = a.clone();
            if let Some(last) = a.last().cloned() {
                a.push(last);
            }
            Value::Array(a)
        }
        (Value::Map(m), 0..=2) if !m.is_empty() => {
            let mut m = m.clone();
            m.remove((x as usize) % m.len());
            Value::Map(m)
        }
        (_, 5) => Value::Null,
        (other, _) => Value::Array(vec![other.clone()]),
    };
}

/// Loads a mutated snapshot; if accepted, it must continue: three steps and
/// a reset end in results or named errors, never a panic, never a NaN
/// observation.
fn load_and_continue<E: BatchTask + Snapshot>(bytes: &[u8], pick: usize, kind: u8, x: u64) {
    // One tree of the shared tables and the body, so either may be mutated.
    let mut both = Value::Array(vec![tables(bytes), body(bytes)]);
    let mut all = vec![];
    paths(&both, &mut vec![], &mut all);
    all.retain(|p| !p.is_empty());
    let path = all[pick % all.len()].clone();
    mutate(at(&mut both, &path), kind, x);
    let Value::Array(parts) = both else {
        unreachable!("the root is not mutated")
    };
    let Ok(mut env) = E::load_state(&reseal_all(bytes, &parts[0], &parts[1])) else {
        return;
    };
    let mut obs = vec![0.0f32; env.obs_dim()];
    let act = vec![0.5f32; env.action_dim()];
    for _ in 0..3 {
        if env.step(&act, &mut obs).is_ok() {
            assert!(
                obs.iter().all(|v| v.is_finite()),
                "{path:?} {kind}: {obs:?}"
            );
        }
    }
    if env.reset(None, &mut obs).is_ok() {
        assert!(obs.iter().all(|v| v.is_finite()));
        let _ = env.step(&act, &mut obs);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 192, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_path_snapshots_are_refused_or_continue(
        mode in 0usize..5, pick in any::<usize>(), kind in any::<u8>(), x in any::<u64>()
    ) {
        let modes = [ActionMode::Waveform, ActionMode::Heading, ActionMode::Joint, ActionMode::Torque];
        // Mode 4: an env never reset (no episode, the gait's NaN markers).
        let bytes = match modes.get(mode) {
            Some(&m) => stepped_path(m).save_state().unwrap(),
            None => PathEnv::new(PathFollowingConfig::default()).unwrap().save_state().unwrap(),
        };
        load_and_continue::<PathEnv>(&bytes, pick, kind, x);
    }

    #[test]
    fn mutated_swim_snapshots_are_refused_or_continue(
        pick in any::<usize>(), kind in any::<u8>(), x in any::<u64>()
    ) {
        let mut env = SwimEnv::new(SwimConfig::default()).unwrap();
        let mut obs = vec![0.0f32; env.obs_dim()];
        env.reset(Some(1), &mut obs).unwrap();
        env.step(&[0.3, -0.3], &mut obs).unwrap();
        load_and_continue::<SwimEnv>(&env.save_state().unwrap(), pick, kind, x);
    }

    #[test]
    fn flipped_bytes_are_refused(i in any::<usize>(), bit in 0u8..8) {
        let bytes = stepped_path(ActionMode::Waveform).save_state().unwrap();
        let mut flipped = bytes.clone();
        let i = i % bytes.len();
        flipped[i] ^= 1 << bit;
        prop_assert!(PathEnv::load_state(&flipped).is_err());
    }
}

// -- shared tables (issue 24, item 8) ---------------------------------------------------

/// A VesselNavigation batch of `n` envs, reset and stepped twice.
fn vessel_batch(n: usize) -> (BatchEnv<PathEnv>, Bufs) {
    let env = PathEnv::new(PathFollowingConfig::vessel_navigation()).unwrap();
    let mut batch = BatchEnv::from_env(env, n, 1, AutoresetMode::NextStep).unwrap();
    let mut b = Bufs::new(n, batch.obs_dim(), batch.n_info());
    let seeds: Vec<u64> = (0..n as u64).collect();
    batch.reset(Some(&seeds), &mut b.view()).unwrap();
    let act = vec![0.3f32; n * batch.action_dim()];
    for _ in 0..2 {
        batch.step(&act, &mut b.view()).unwrap();
    }
    (batch, b)
}

fn tables_len(bytes: &[u8]) -> usize {
    entry(&mut header(bytes), "tables")
        .as_bytes()
        .unwrap()
        .len()
}

#[test]
fn a_vessel_batch_snapshot_stores_the_flow_table_once() {
    let one = vessel_batch(1).0.save_state().unwrap();
    let (batch, _) = vessel_batch(64);
    let many = batch.save_state().unwrap();
    // The shared tables are most of one env's snapshot (format 2 held them
    // twice per env: the env's vessel and its swimmer's flow field)...
    let table = tables_len(&one);
    assert!(2 * table > one.len(), "{table} of {}", one.len());
    // ...and are stored once: 63 more envs add only their own state.
    let per_env = one.len() - table;
    assert_eq!(tables_len(&many), table);
    assert!(
        many.len() < one.len() + 63 * (per_env + per_env / 10),
        "64 envs: {} bytes, one: {} ({table} of tables)",
        many.len(),
        one.len()
    );
    assert_eq!(tables(&many), tables(&one));
}

#[test]
fn a_restored_vessel_batch_shares_its_table_and_continues_bit_identically() {
    let n = 16;
    let (mut fresh, mut bf) = vessel_batch(n);
    let bytes = fresh.save_state().unwrap();
    let mut loaded = BatchEnv::<PathEnv>::load_state(&bytes).unwrap();
    // One allocation for the whole batch, referred to as often as in the
    // batch that was saved: each env's vessel and its swimmer's flow field.
    let handle =
        |b: &BatchEnv<PathEnv>, i: usize| b.env(i).unwrap().vessel_handle().unwrap().clone();
    let (hf, hl) = (handle(&fresh, 0), handle(&loaded, 0));
    assert!(Arc::strong_count(&hf) > 2 * n);
    assert_eq!(Arc::strong_count(&hl), Arc::strong_count(&hf));
    for i in 1..n {
        assert!(Arc::ptr_eq(&handle(&loaded, i), &hl));
    }
    drop((hf, hl));
    let mut bl = Bufs::new(n, loaded.obs_dim(), loaded.n_info());
    for k in 0..3 {
        let act: Vec<f32> = (0..n * fresh.action_dim())
            .map(|j| ((j + k) % 7) as f32 / 3.5 - 1.0)
            .collect();
        fresh.step(&act, &mut bf.view()).unwrap();
        loaded.step(&act, &mut bl.view()).unwrap();
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&bf.obs), bits(&bl.obs), "step {k}");
        assert_eq!(bf.reward, bl.reward);
    }
    assert_eq!(fresh.save_state().unwrap(), loaded.save_state().unwrap());
}

#[test]
fn tampered_or_missing_shared_tables_are_refused() {
    let (batch, _) = vessel_batch(2);
    let bytes = batch.save_state().unwrap();
    // No table where the body refers to one.
    let msg = refused(BatchEnv::<PathEnv>::load_state(&reseal_all(
        &bytes,
        &Value::Array(vec![]),
        &body(&bytes),
    )));
    assert!(msg.contains("table"), "{msg}");
    // A reference to a table that does not exist.
    let mut b = body(&bytes);
    *node(&mut b, "slots.1.env.vessel") = Value::from(7u64);
    let msg = refused(BatchEnv::<PathEnv>::load_state(&reseal(&bytes, &b)));
    assert!(msg.contains("shared table 7"), "{msg}");
    // A NaN inside the shared table.
    let mut t = tables(&bytes);
    let mut all = vec![];
    paths(&t, &mut vec![], &mut all);
    let float = all
        .into_iter()
        .find(|p| matches!(at(&mut t, p), Value::Float(f) if *f != 0.0))
        .unwrap();
    *at(&mut t, &float) = Value::Float(f64::NAN);
    let msg = refused(BatchEnv::<PathEnv>::load_state(&reseal_all(
        &bytes,
        &t,
        &body(&bytes),
    )));
    assert!(msg.contains("tables[") && msg.contains("finite"), "{msg}");
    // A snapshot of format 2 (before shared tables) is refused naming both formats.
    let mut h = header(&bytes);
    *entry(&mut h, "version") = Value::from(2u64);
    let msg = refused(BatchEnv::<PathEnv>::load_state(&cbor(&Value::Map(h))));
    assert!(
        msg.contains("format 2") && msg.contains("format 3"),
        "{msg}"
    );
}
