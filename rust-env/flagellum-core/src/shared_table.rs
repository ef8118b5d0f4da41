//! Large immutable tables that many environments share (a vessel's flow
//! table, a gait's fitted table), serialized once per snapshot:
//! `#[serde(with = "crate::shared_table")]` on an `Arc` field (or
//! `serialize_opt` / `deserialize_opt` on an `Option<Arc>`). Inside
//! [`with_tables_written`] / [`with_tables_read`] (a snapshot being written or
//! read, [`crate::env::Snapshot`]) the table is stored once in the snapshot's
//! table list and the field holds its index; on loading every reference to
//! one index gets the same `Arc`, so a restored batch shares its tables as a
//! freshly built one does. Outside them (config keys, other formats) the
//! table is serialized in place. Low in the crate, so the modules that own
//! such tables (`fluid`, `waveform`) need nothing above them.

use std::any::Any;
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::Arc;

use ciborium::Value;
use serde::de::{DeserializeOwned, Error as _};
use serde::ser::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The shared tables of the snapshot being written or read on this thread
/// (serde passes no context to a field's serializer, so [`serialize`] finds the
/// table list here; [`with_tables_written`] and [`with_tables_read`] set it
/// for one call).
enum Tables {
    /// Writing: each distinct table's tree, found by its allocation (one
    /// `Arc` shared by a whole batch is serialized once) and then by its
    /// content (equal tables in distinct allocations are stored once too).
    Writing {
        by_ptr: HashMap<usize, u64>,
        by_bytes: HashMap<Vec<u8>, u64>,
        trees: Vec<Value>,
    },
    /// Reading: the trees, and each table once built (every reference to it
    /// gets a clone of one `Arc`).
    Reading {
        trees: Vec<Value>,
        built: Vec<Option<Arc<dyn Any + Send + Sync>>>,
    },
}

thread_local! {
    static TABLES: RefCell<Option<Tables>> = const { RefCell::new(None) };
}

/// Clears this thread's table context when dropped (also on a panic).
struct TablesScope(Option<Tables>);

impl TablesScope {
    fn enter(t: Tables) -> TablesScope {
        TablesScope(TABLES.with(|c| c.replace(Some(t))))
    }
    /// Ends the scope early, returning the context it set.
    fn take(mut self) -> Option<Tables> {
        let cur = TABLES.with(|c| c.replace(self.0.take()));
        std::mem::forget(self);
        cur
    }
}

impl Drop for TablesScope {
    fn drop(&mut self) {
        TABLES.with(|c| c.replace(self.0.take()));
    }
}

/// `f` with shared tables collected: its result and the tables' trees.
pub(crate) fn with_tables_written<R>(f: impl FnOnce() -> R) -> (R, Vec<Value>) {
    let scope = TablesScope::enter(Tables::Writing {
        by_ptr: HashMap::new(),
        by_bytes: HashMap::new(),
        trees: Vec::new(),
    });
    let out = f();
    match scope.take() {
        Some(Tables::Writing { trees, .. }) => (out, trees),
        _ => (out, Vec::new()),
    }
}

/// `f` with table references resolved against `trees`.
pub(crate) fn with_tables_read<R>(trees: Vec<Value>, f: impl FnOnce() -> R) -> R {
    let built = vec![None; trees.len()];
    let scope = TablesScope::enter(Tables::Reading { trees, built });
    let out = f();
    drop(scope);
    out
}

/// The field as its table index (in a snapshot) or in place.
pub fn serialize<T: Serialize, S: Serializer>(
    table: &Arc<T>,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    let writing = TABLES.with(|c| matches!(*c.borrow(), Some(Tables::Writing { .. })));
    if !writing {
        return table.as_ref().serialize(s);
    }
    let ptr = Arc::as_ptr(table) as *const () as usize;
    let known = TABLES.with(|c| match &*c.borrow() {
        Some(Tables::Writing { by_ptr, .. }) => by_ptr.get(&ptr).copied(),
        _ => None,
    });
    let index = match known {
        Some(i) => i,
        None => {
            let tree = Value::serialized(table.as_ref()).map_err(S::Error::custom)?;
            let mut bytes = Vec::new();
            ciborium::into_writer(&tree, &mut bytes).map_err(S::Error::custom)?;
            TABLES.with(|c| match &mut *c.borrow_mut() {
                Some(Tables::Writing {
                    by_ptr,
                    by_bytes,
                    trees,
                }) => {
                    let next = trees.len() as u64;
                    let i = *by_bytes.entry(bytes).or_insert(next);
                    if i == next {
                        trees.push(tree);
                    }
                    by_ptr.insert(ptr, i);
                    i
                }
                _ => unreachable!("the writing context is set"),
            })
        }
    };
    s.serialize_u64(index)
}

/// The field from its table index (in a snapshot) or in place.
pub fn deserialize<'de, T, D>(d: D) -> std::result::Result<Arc<T>, D::Error>
where
    T: DeserializeOwned + Send + Sync + 'static,
    D: Deserializer<'de>,
{
    let reading = TABLES.with(|c| matches!(*c.borrow(), Some(Tables::Reading { .. })));
    if !reading {
        return T::deserialize(d).map(Arc::new);
    }
    let i = u64::deserialize(d)?;
    let found = TABLES.with(|c| match &*c.borrow() {
        Some(Tables::Reading { trees, built }) => match usize::try_from(i) {
            Ok(k) if k < trees.len() => Ok(built[k].clone()),
            _ => Err(trees.len()),
        },
        _ => Err(0),
    });
    let built = found.map_err(|n| {
        D::Error::custom(format!(
            "shared table {i} does not exist (the snapshot holds {n})"
        ))
    })?;
    let any = match built {
        Some(a) => a,
        None => {
            let tree = TABLES.with(|c| match &*c.borrow() {
                Some(Tables::Reading { trees, .. }) => trees[i as usize].clone(),
                _ => Value::Null,
            });
            let table: T = tree
                .deserialized()
                .map_err(|e| D::Error::custom(format!("shared table {i} cannot be read: {e}")))?;
            let a: Arc<dyn Any + Send + Sync> = Arc::new(table);
            TABLES.with(|c| {
                if let Some(Tables::Reading { built, .. }) = &mut *c.borrow_mut() {
                    built[i as usize] = Some(a.clone());
                }
            });
            a
        }
    };
    any.downcast::<T>().map_err(|_| {
        D::Error::custom(format!(
            "shared table {i} is referred to as two different kinds of table"
        ))
    })
}

/// [`serialize`] for an optional table.
pub fn serialize_opt<T: Serialize, S: Serializer>(
    table: &Option<Arc<T>>,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    /// The table of `Some`, through [`serialize`].
    struct Ref<'a, T>(&'a Arc<T>);
    impl<T: Serialize> Serialize for Ref<'_, T> {
        fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
            serialize(self.0, s)
        }
    }
    match table {
        Some(t) => s.serialize_some(&Ref(t)),
        None => s.serialize_none(),
    }
}

/// [`deserialize`] for an optional table.
pub fn deserialize_opt<'de, T, D>(d: D) -> std::result::Result<Option<Arc<T>>, D::Error>
where
    T: DeserializeOwned + Send + Sync + 'static,
    D: Deserializer<'de>,
{
    /// A table through [`deserialize`].
    struct Ref<T>(Arc<T>);
    impl<'de, T: DeserializeOwned + Send + Sync + 'static> Deserialize<'de> for Ref<T> {
        fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
            deserialize(d).map(Ref)
        }
    }
    Ok(Option::<Ref<T>>::deserialize(d)?.map(|r| r.0))
}
