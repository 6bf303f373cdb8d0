//! The points of a sweep: the axes expanded into assignments of keys (a product or a zip),
//! each applied to the base run file and validated as a run file.

use super::*;

/// The coordinates and assignments of every point of the axes.
/// The keys a point sets, with their values.
pub(super) type Assignments = Vec<(String, toml::Value)>;

pub(super) fn expand(
    ctx: &Context,
    axes: &[Axis],
    mode: Mode,
) -> Result<(Vec<Vec<toml::Value>>, Vec<Assignments>), SweepError> {
    let indices: Vec<Vec<usize>> = match mode {
        Mode::Product => {
            let total = axes.iter().try_fold(1usize, |n, a| {
                n.checked_mul(a.values.len()).filter(|&n| n <= MAX_POINTS)
            });
            if total.is_none() {
                let sizes: Vec<String> = axes.iter().map(|a| a.values.len().to_string()).collect();
                return Err(ctx.file_error(format!(
                    "the product of the axes ({} values) has more than the {MAX_POINTS} points a \
                     sweep may have",
                    sizes.join(" x ")
                )));
            }
            let mut all = vec![Vec::new()];
            for axis in axes {
                all = all
                    .into_iter()
                    .flat_map(|prefix| {
                        (0..axis.values.len()).map(move |j| {
                            let mut next = prefix.clone();
                            next.push(j);
                            next
                        })
                    })
                    .collect();
            }
            all
        }
        Mode::Points => {
            let n = axes[0].values.len();
            if let Some((i, axis)) = axes.iter().enumerate().find(|(_, a)| a.values.len() != n) {
                return Err(ctx.file_error(format!(
                    "mode = \"points\" takes the i-th value of every axis together, but \
                     [[axis]] 1 has {n} values and [[axis]] {} has {}",
                    i + 1,
                    axis.values.len()
                )));
            }
            (0..n).map(|j| vec![j; axes.len()]).collect()
        }
    };
    let mut coordinates = Vec::with_capacity(indices.len());
    let mut assignments = Vec::with_capacity(indices.len());
    for index in indices {
        let here: Vec<toml::Value> = index
            .iter()
            .zip(axes)
            .map(|(&j, a)| a.values[j].clone())
            .collect();
        let mut set = Vec::new();
        for (value, axis) in here.iter().zip(axes) {
            let value = match &axis.offset {
                Some(offset) => add(value, offset),
                None => value.clone(),
            };
            for key in &axis.keys {
                set.push((key.clone(), value.clone()));
            }
        }
        coordinates.push(here);
        assignments.push(set);
    }
    Ok((coordinates, assignments))
}

/// A `[[point]]` table as `(dotted key, value)` pairs, in key order.
pub(super) fn flatten_point(
    ctx: &Context,
    number: usize,
    table: &toml::Table,
) -> Result<Vec<(String, toml::Value)>, SweepError> {
    fn walk(
        prefix: &str,
        table: &toml::Table,
        out: &mut Vec<(String, toml::Value)>,
    ) -> Result<(), (String, String)> {
        for (key, value) in table {
            let path = if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            };
            match value {
                toml::Value::Table(inner) => walk(&path, inner, out)?,
                v @ (toml::Value::Integer(_)
                | toml::Value::Float(_)
                | toml::Value::String(_)
                | toml::Value::Boolean(_))
                    if finite(v) =>
                {
                    check_run_key(&path).map_err(|m| (path.clone(), m))?;
                    out.push((path, v.clone()));
                }
                other => {
                    return Err((
                        path,
                        format!(
                            "must be a finite number, a string or a boolean, got {}",
                            describe(other)
                        ),
                    ))
                }
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk("", table, &mut out)
        .map_err(|(key, message)| ctx.key(&format!("[[point]] {number}: "), &key, message))?;
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// Sets `key` (dotted) in `table`, creating the tables on the way.
pub(super) fn insert_dotted(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or(key);
    let mut here = table;
    for part in parts {
        let entry = here
            .entry(part.to_string())
            .or_insert_with(|| toml::Table::new().into());
        if !entry.is_table() {
            *entry = toml::Table::new().into();
        }
        let toml::Value::Table(next) = entry else {
            return;
        };
        here = next;
    }
    here.insert(last.to_string(), value);
}

/// A point's invalid configuration, said as the sweep's: its number, its values, and the
/// run's message (without the file when the key at fault is one the point sets).
pub(super) fn point_error(
    file: &str,
    point: usize,
    assignments: &[(String, toml::Value)],
    error: ConfigError,
) -> SweepError {
    let values = values_of(assignments);
    let message = match &error {
        ConfigError::Key { key, message, .. } if assignments.iter().any(|(k, _)| k == key) => {
            format!("key `{key}`: {message}")
        }
        _ => error.to_string(),
    };
    SweepError::Point {
        file: file.to_string(),
        point,
        values,
        message,
    }
}

/// The keys a point sets, with their values, for messages: `lattice.s22 = 5, ...`.
pub(super) fn values_of(assignments: &[(String, toml::Value)]) -> String {
    assignments
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A JSON object as `dotted.key -> value` for its leaves.
pub(super) fn flat(value: &serde_json::Value) -> BTreeMap<String, serde_json::Value> {
    fn walk(
        prefix: &str,
        value: &serde_json::Value,
        out: &mut BTreeMap<String, serde_json::Value>,
    ) {
        match value {
            serde_json::Value::Object(map) => {
                for (k, v) in map {
                    let path = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&path, v, out);
                }
            }
            leaf => {
                out.insert(prefix.to_string(), leaf.clone());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk("", value, &mut out);
    out
}
