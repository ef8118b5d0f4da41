//! The check that a loaded snapshot's tree has the shape of a fresh
//! environment's (the module docs of [`super`] list what is compared): a
//! snapshot is untrusted input, so what decodes is still checked as data.

use ciborium::Value;

use super::{bad, from_value};
use crate::error::Result;

/// Checks a loaded snapshot's tables against those of the fresh
/// environment `want` ([`check_shape`] on each, `tables[i]` naming it).
pub(crate) fn check_tables(got: &[Value], want: &[Value]) -> Result<()> {
    if got.len() != want.len() {
        return Err(bad(format!(
            "holds {} shared tables, this config has {}",
            got.len(),
            want.len()
        )));
    }
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        check_shape(&format!("tables[{i}]"), "", g, w)?;
    }
    Ok(())
}

/// Integer fields whose value is state, not structure: `(field, sibling)`:
/// a ring index must be below the sibling array's length, a fill count at
/// most it; the target waypoint is checked with its path ([`check_target`]).
const RING_INDICES: &[(&str, &str)] = &[("next", "angles"), ("next", "buf")];
const RING_COUNTS: &[(&str, &str)] = &[("filled", "angles"), ("len", "buf")];
/// Integers of the state with no structural bound (counters of decisions
/// and sub-steps; `s`: the random generator's words).
const FREE_COUNTERS: &[&str] = &["steps", "sub_steps"];
/// Fields whose subtree is free-form state: the random generator (any words)
/// and failure messages.
const FREE_SUBTREES: &[&str] = &["rng", "error"];
/// Floats that are config, not state, in every env: the integrators'
/// tolerances, step bounds and work budget must be the fresh env's to the bit
/// (a tampered budget would lift the work limit).
const EXACT_FLOATS: &[&str] = &["rtol", "atol", "h_min", "h_max", "work_rate", "work_burst"];
/// Float arrays that may hold infinities: the info records (a wall clearance
/// without a wall is infinite).
const INFINITE_OK: &[&str] = &["info", "final_info"];
/// Floats for which NaN means "none" (the gait's cached shape time).
const NAN_MARKERS: &[&str] = &["shape_t"];
/// Option fields a valid state may hold while the fresh environment does
/// not, or the other way round: the episode (none before the first reset)
/// and failure messages.
const OPTIONAL: &[&str] = &["ep", "error"];

fn len_of(map: &[(Value, Value)], key: &str) -> Option<usize> {
    map.iter()
        .find(|(k, _)| k.as_text() == Some(key))
        .and_then(|(_, v)| v.as_array())
        .map(Vec::len)
}

fn int_of(v: &Value) -> Option<i128> {
    v.as_integer().map(i128::from)
}

/// Checks that the loaded tree `got` has the shape of the fresh
/// environment's tree `want` (see the module docs); `path` names the field.
pub(crate) fn check_shape(path: &str, key: &str, got: &Value, want: &Value) -> Result<()> {
    let refuse = |what: &str| Err(bad(format!("field `{path}` {what}")));
    if FREE_SUBTREES.contains(&key) {
        return Ok(());
    }
    match (got, want) {
        (Value::Null, Value::Null) => Ok(()),
        (Value::Null, _) | (_, Value::Null) => {
            if OPTIONAL.contains(&key) {
                Ok(())
            } else {
                refuse("is present or absent where this config has it the other way")
            }
        }
        (Value::Map(g), Value::Map(w)) => {
            if g.len() != w.len() {
                return refuse(&format!(
                    "has {} entries, this config has {}",
                    g.len(),
                    w.len()
                ));
            }
            for ((gk, gv), (wk, wv)) in g.iter().zip(w) {
                let name = match (gk.as_text(), wk.as_text()) {
                    (Some(a), Some(b)) if a == b => a,
                    _ if gk == wk => "?",
                    _ => {
                        return refuse("holds another field or variant than this config's");
                    }
                };
                let sub = if path.is_empty() {
                    name.to_string()
                } else {
                    format!("{path}.{name}")
                };
                if let Some(v) = int_of(gv).filter(|_| gv.is_integer()) {
                    let ring = |rules: &[(&str, &str)]| {
                        rules
                            .iter()
                            .filter(|(f, _)| *f == name)
                            .find_map(|(_, arr)| len_of(g, arr))
                    };
                    {
                        if let Some(n) = ring(RING_INDICES) {
                            if v < 0 || v >= n as i128 {
                                return Err(bad(format!(
                                    "field `{sub}` must be in [0, {}], got {v}",
                                    n.saturating_sub(1)
                                )));
                            }
                            continue;
                        }
                    }
                    {
                        if let Some(n) = ring(RING_COUNTS) {
                            if v < 0 || v > n as i128 {
                                return Err(bad(format!(
                                    "field `{sub}` must be in [0, {n}], got {v}"
                                )));
                            }
                            continue;
                        }
                    }
                    if FREE_COUNTERS.contains(&name) && wv.is_integer() {
                        continue;
                    }
                    if name == "target" && check_target(&sub, g, v)? {
                        continue;
                    }
                }
                check_shape(&sub, name, gv, wv)?;
            }
            Ok(())
        }
        (Value::Array(g), Value::Array(w)) => {
            if key == "points" {
                // The episode's waypoints: any valid path (reset options set them).
                let pts: Vec<[f64; 2]> = from_value(got)?;
                return crate::guidance::Path::new(pts, &format!("state.{path}"))
                    .map(|_| ())
                    .map_err(|e| bad(e.to_string()));
            }
            if g.len() != w.len() {
                return refuse(&format!(
                    "has {} elements, this config has {}",
                    g.len(),
                    w.len()
                ));
            }
            for (i, (gv, wv)) in g.iter().zip(w).enumerate() {
                check_shape(&format!("{path}[{i}]"), key, gv, wv)?;
            }
            Ok(())
        }
        (Value::Integer(g), Value::Integer(w)) => {
            if g == w {
                Ok(())
            } else {
                refuse(&format!(
                    "is {}, this config's is {}",
                    i128::from(*g),
                    i128::from(*w)
                ))
            }
        }
        (Value::Float(g), Value::Float(w)) => {
            if EXACT_FLOATS.contains(&key) {
                return if g.to_bits() == w.to_bits() {
                    Ok(())
                } else {
                    refuse(&format!("is {g}, this config's is {w}"))
                };
            }
            if g.is_finite()
                || g.to_bits() == w.to_bits()
                || (g.is_nan() && NAN_MARKERS.contains(&key))
                || (g.is_infinite() && INFINITE_OK.contains(&key))
            {
                Ok(())
            } else {
                refuse(&format!("must be finite, got {g}"))
            }
        }
        (Value::Bool(_), Value::Bool(_)) => Ok(()),
        (Value::Text(g), Value::Text(w)) => {
            if g == w {
                Ok(())
            } else {
                refuse("holds another variant than this config's")
            }
        }
        (Value::Bytes(g), Value::Bytes(w)) if g == w => Ok(()),
        _ => refuse("has another type than this config's"),
    }
}

/// A waypoint manager's `target` (the map `map` holding it and its `path`):
/// in [1, number of waypoints]. False if `map` is not a waypoint manager.
fn check_target(field: &str, map: &[(Value, Value)], v: i128) -> Result<bool> {
    let points = map
        .iter()
        .find(|(k, _)| k.as_text() == Some("path"))
        .and_then(|(_, p)| p.as_map())
        .and_then(|p| len_of(p, "points"));
    let Some(n) = points else { return Ok(false) };
    if v < 1 || v > n as i128 {
        return Err(bad(format!("field `{field}` must be in [1, {n}], got {v}")));
    }
    Ok(true)
}
