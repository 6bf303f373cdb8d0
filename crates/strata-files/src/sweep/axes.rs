//! The axes of a sweep: each one's keys and values (a list, or a range `from`, `to`,
//! `step` or `count`, its arithmetic exact where the values are integers), checked against
//! each other.

use super::*;

pub(super) fn parse_axis(
    ctx: &Context,
    number: usize,
    table: &toml::Table,
) -> Result<Axis, SweepError> {
    let place = format!("[[axis]] {number}: ");
    let mut t = Reader::new(ctx, &place, "", table);
    let key = t.string("key")?;
    let keys = t.get("keys");
    let label = t.string("name")?.map(str::to_string);
    let offset = t.number("offset")?.cloned();
    let values = t.get("values");
    let from = t.number("from")?;
    let to = t.number("to")?;
    let step = t.number("step")?;
    let count = t.get("count");
    t.finish()?;
    let err = |key: &str, message: String| ctx.key(&place, key, message);

    let keys: Vec<String> = match (key, keys) {
        (Some(_), Some(_)) => {
            return Err(err(
                "keys",
                "give `key` (one key) or `keys` (keys that move together), not both".into(),
            ))
        }
        (None, None) => {
            return Err(err(
                "key",
                "is missing: say which key of the run the axis sets, such as \
                 key = \"lattice.s22\""
                    .into(),
            ))
        }
        (Some(key), None) => vec![key.to_string()],
        (None, Some(toml::Value::Array(items))) if !items.is_empty() => items
            .iter()
            .map(|v| match v {
                toml::Value::String(s) => Ok(s.clone()),
                other => Err(err(
                    "keys",
                    format!("must be a list of strings, got {}", describe(other)),
                )),
            })
            .collect::<Result<_, _>>()?,
        (None, Some(other)) => {
            return Err(err(
                "keys",
                format!(
                    "must be a non-empty list of strings, got {}",
                    describe(other)
                ),
            ))
        }
    };
    for key in &keys {
        check_run_key(key).map_err(|m| err(if keys.len() > 1 { "keys" } else { "key" }, m))?;
    }

    let ranged = from.is_some() || to.is_some() || step.is_some() || count.is_some();
    let values = match (values, ranged) {
        (Some(_), true) => {
            return Err(err(
                "values",
                "give `values` (a list) or a range (`from`, `to` and `step` or `count`), \
                 not both"
                    .into(),
            ))
        }
        (Some(toml::Value::Array(items)), false) => {
            if items.is_empty() {
                return Err(err(
                    "values",
                    "is empty: an axis needs at least one value".into(),
                ));
            }
            for item in items {
                let scalar = matches!(
                    item,
                    toml::Value::Integer(_)
                        | toml::Value::Float(_)
                        | toml::Value::String(_)
                        | toml::Value::Boolean(_)
                );
                if !scalar || !finite(item) {
                    return Err(err(
                        "values",
                        format!(
                            "must hold finite numbers, strings or booleans, got {}",
                            describe(item)
                        ),
                    ));
                }
            }
            items.clone()
        }
        (Some(other), false) => {
            return Err(err(
                "values",
                format!("must be a list, got {}", describe(other)),
            ))
        }
        (None, true) => {
            let missing = |key| {
                err(
                    key,
                    "is missing: a range needs from, to, and step or count".into(),
                )
            };
            let from = from.ok_or_else(|| missing("from"))?;
            let to = to.ok_or_else(|| missing("to"))?;
            range(from, to, step, count).map_err(|(key, message)| err(key, message))?
        }
        (None, false) => {
            return Err(err(
                "values",
                "is missing: give the axis `values = [...]` or a range (from, to, and step \
                 or count)"
                    .into(),
            ))
        }
    };
    if offset.is_some() {
        if let Some(bad) = values
            .iter()
            .find(|v| !matches!(v, toml::Value::Integer(_) | toml::Value::Float(_)))
        {
            return Err(err(
                "offset",
                format!(
                    "applies to numbers, but the axis has the value {}",
                    describe(bad)
                ),
            ));
        }
    }
    Ok(Axis {
        label,
        keys,
        values,
        offset,
    })
}

/// The values of a range `from..=to` by `step`, or `count` values evenly spaced. Integer
/// `from`, `to` and `step` (or integer `from`, `to` with whole steps) give integers;
/// otherwise floats computed as `from + i * step` (never by accumulation), those between the
/// ends rounded to nine digits below the step, so that `0.1` steps give `0.3`, not
/// `0.30000000000000004`; `to` is included, exactly, when the grid reaches it (to within a
/// billionth of a step).
pub(super) fn range(
    from: &toml::Value,
    to: &toml::Value,
    step: Option<&toml::Value>,
    count: Option<&toml::Value>,
) -> Result<Vec<toml::Value>, (&'static str, String)> {
    let count = match count {
        None => None,
        Some(toml::Value::Integer(n)) if (1..=MAX_POINTS as i64).contains(n) => Some(*n as usize),
        Some(other) => {
            return Err((
                "count",
                format!(
                    "must be an integer from 1 to {MAX_POINTS}, got {}",
                    describe(other)
                ),
            ))
        }
    };
    let too_many = |n: f64| {
        (
            "step",
            format!("gives about {n:.0} values, more than the {MAX_POINTS} a sweep may have"),
        )
    };
    let as_f64 = |v: &toml::Value| match v {
        toml::Value::Integer(n) => *n as f64,
        toml::Value::Float(x) => *x,
        _ => f64::NAN,
    };
    match (step, count) {
        (Some(_), Some(_)) => Err(("count", "give `step` or `count`, not both".into())),
        (None, None) => Err(("step", "is missing: a range needs `step` or `count`".into())),
        (Some(step), None) => {
            if let (toml::Value::Integer(a), toml::Value::Integer(b), toml::Value::Integer(s)) =
                (from, to, step)
            {
                let (a, b, s) = (i128::from(*a), i128::from(*b), i128::from(*s));
                check_step(a == b, s == 0, (b - a).signum() * s.signum() < 0)?;
                let n = if s == 0 { 1 } else { (b - a) / s + 1 };
                if n > MAX_POINTS as i128 {
                    return Err(too_many(n as f64));
                }
                return Ok((0..n)
                    .map(|i| toml::Value::Integer((a + i * s) as i64))
                    .collect());
            }
            let (a, b, s) = (as_f64(from), as_f64(to), as_f64(step));
            check_step(a == b, s == 0.0, (b - a) * s < 0.0)?;
            let span = if s == 0.0 { 0.0 } else { (b - a) / s };
            if span + 1.0 > MAX_POINTS as f64 {
                return Err(too_many(span + 1.0));
            }
            let n = (span + 1e-9).floor() as usize + 1;
            Ok((0..n)
                .map(|i| {
                    let x = a + i as f64 * s;
                    toml::Value::Float(if i == 0 {
                        a
                    } else if (x - b).abs() <= 1e-9 * s.abs() {
                        b
                    } else {
                        round_below(x, s)
                    })
                })
                .collect())
        }
        (None, Some(n)) => {
            if n == 1 {
                return if as_f64(from) == as_f64(to) {
                    Ok(vec![from.clone()])
                } else {
                    Err((
                        "count",
                        "is 1, but from and to differ: give count >= 2".into(),
                    ))
                };
            }
            if let (toml::Value::Integer(a), toml::Value::Integer(b)) = (from, to) {
                let (a, b, gaps) = (i128::from(*a), i128::from(*b), (n - 1) as i128);
                if (b - a) % gaps != 0 {
                    return Err((
                        "count",
                        format!(
                            "from = {a}, to = {b} and count = {n} do not give whole steps; \
                             choose another count, or write from and to as floats ({a}.0) \
                             for a float key"
                        ),
                    ));
                }
                let s = (b - a) / gaps;
                return Ok((0..n as i128)
                    .map(|i| toml::Value::Integer((a + i * s) as i64))
                    .collect());
            }
            let (a, b) = (as_f64(from), as_f64(to));
            let s = (b - a) / (n - 1) as f64;
            Ok((0..n)
                .map(|i| {
                    toml::Value::Float(match i {
                        0 => a,
                        i if i == n - 1 => b,
                        i => round_below(a + i as f64 * s, s),
                    })
                })
                .collect())
        }
    }
}

/// Refuses a zero step (unless `from = to`) and a step away from `to`.
pub(super) fn check_step(same: bool, zero: bool, away: bool) -> Result<(), (&'static str, String)> {
    if zero && !same {
        Err(("step", "must not be 0".into()))
    } else if away {
        Err((
            "step",
            "goes away from `to`: its sign must be that of to - from".into(),
        ))
    } else {
        Ok(())
    }
}

/// `x` rounded to nine decimal digits below the magnitude of `step` (`x` itself for a step
/// of 0), with -0 written as 0.
pub(super) fn round_below(x: f64, step: f64) -> f64 {
    if step == 0.0 {
        return x;
    }
    let digits = (9.0 - step.abs().log10().floor()).clamp(0.0, 300.0) as usize;
    let rounded: f64 = format!("{x:.digits$}").parse().unwrap_or(x);
    rounded + 0.0
}

/// `a + b` for two numbers: integers stay integers; floats are rounded to 12 significant
/// digits of the larger, so that decimal inputs give decimal sums.
pub(super) fn add(a: &toml::Value, b: &toml::Value) -> toml::Value {
    match (a, b) {
        (toml::Value::Integer(x), toml::Value::Integer(y)) => match x.checked_add(*y) {
            Some(sum) => toml::Value::Integer(sum),
            None => toml::Value::Float(*x as f64 + *y as f64),
        },
        _ => {
            let f = |v: &toml::Value| match v {
                toml::Value::Integer(n) => *n as f64,
                toml::Value::Float(x) => *x,
                _ => f64::NAN,
            };
            let (x, y) = (f(a), f(b));
            let scale = x.abs().max(y.abs());
            let sum = x + y;
            if scale == 0.0 || !sum.is_finite() {
                return toml::Value::Float(sum);
            }
            let digits = (11.0 - scale.log10().floor()).clamp(0.0, 300.0) as usize;
            toml::Value::Float(format!("{sum:.digits$}").parse::<f64>().unwrap_or(sum) + 0.0)
        }
    }
}

/// No key may be set by two axes.
pub(super) fn check_distinct_keys(ctx: &Context, axes: &[Axis]) -> Result<(), SweepError> {
    let mut seen = BTreeMap::new();
    for (i, axis) in axes.iter().enumerate() {
        for key in &axis.keys {
            if let Some(first) = seen.insert(key.as_str(), i + 1) {
                return Err(ctx.key(
                    &format!("[[axis]] {}: ", i + 1),
                    "key",
                    format!(
                        "{key} is already set by [[axis]] {first}: a key can move with one \
                         axis only (list keys that move together in one axis's `keys`)"
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The columns of a sweep over axes: each axis's name, then its keys not already named.
pub(super) fn axis_columns(axes: &[Axis]) -> Vec<Column> {
    let mut columns: Vec<Column> = axes
        .iter()
        .enumerate()
        .map(|(i, a)| Column::Axis(i, a.name().to_string()))
        .collect();
    for axis in axes {
        for key in &axis.keys {
            if !columns.iter().any(|c| c.name() == key) {
                columns.push(Column::Key(key.clone()));
            }
        }
    }
    columns
}

/// Column names are distinct and fit in a CSV header unquoted.
pub(super) fn check_column_names(ctx: &Context, columns: &[Column]) -> Result<(), SweepError> {
    let mut seen = BTreeSet::new();
    let reserved = ["point", "status", "verdict", "error"];
    for column in columns {
        let name = column.name();
        let plain = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c));
        let clash = reserved.contains(&name) || Quantity::from_name(name).is_some();
        if !plain || clash || !seen.insert(name) {
            return Err(ctx.file_error(format!(
                "the column name \"{name}\" (an axis's name or key) {}",
                if !plain {
                    "may hold only letters, digits, `_`, `.` and `-`"
                } else if clash {
                    "is the name of a column of the results"
                } else {
                    "is used twice"
                }
            )));
        }
    }
    Ok(())
}
