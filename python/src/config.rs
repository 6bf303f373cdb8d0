//! Configurations from Python: a path, the text of a run file, or a dict shaped like one,
//! with `set` overrides, validated as the command line validates them, and its errors in
//! Python's terms.

use super::*;

/// A Python value as a TOML value: bool, int, float, str, list or tuple, dict with str
/// keys. `key` (`lattice.columns`) and `source` (`<dict>`, `set`) name it in messages.
pub(super) fn to_toml(value: &Bound<'_, PyAny>, key: &str, source: &str) -> PyResult<toml::Value> {
    if let Ok(b) = value.downcast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if value.is_instance_of::<PyInt>() {
        return match value.extract() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => Err(ConfigError::new_err(format!(
                "{source}: key `{key}`: {value} is out of range: {}",
                accepted_integers(key)
            ))),
        };
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if let Ok(s) = value.downcast::<PyString>() {
        return Ok(toml::Value::String(s.extract()?));
    }
    if let Ok(d) = value.downcast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let Ok(name) = k.extract::<String>() else {
                let within = if key.is_empty() {
                    String::new()
                } else {
                    format!(" in `{key}`")
                };
                return Err(PyTypeError::new_err(format!(
                    "{source}: key {}{within} is of type {}: the keys of a run file are \
                     strings (`{{\"lattice\": {{\"columns\": 200}}}}`)",
                    k.repr()?,
                    k.get_type().name()?
                )));
            };
            let path = if key.is_empty() {
                name.clone()
            } else {
                format!("{key}.{name}")
            };
            table.insert(name, to_toml(&v, &path, source)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<toml::Value>> = value
            .try_iter()?
            .map(|v| to_toml(&v?, key, source))
            .collect();
        return Ok(toml::Value::Array(items?));
    }
    // NumPy scalars and the like: as an integer, else as a float.
    if let Ok(i) = value.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(x) = value.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(PyTypeError::new_err(format!(
        "{source}: key `{key}`: {}: not a value of a run file (bool, int, float, str, list \
         or dict)",
        value.repr()?
    )))
}

/// What the integer key `key` (`lattice.columns`, `lattice.N1`) accepts, from the run
/// file's key registry; the 64-bit integers for a key it does not list.
pub(super) fn accepted_integers(key: &str) -> String {
    let (table, name) = key.rsplit_once('.').unwrap_or(("", key));
    match strata_files::keys::int_key(table, name) {
        Some(int) => int.accepted(),
        None => format!("an integer from {} to {}", i64::MIN, i64::MAX),
    }
}

/// The `--set` overrides of `set=`: a dict (`{"lattice.N1": 5}` gives `lattice.N1=5`), or
/// `"key=value"` strings as `--set` takes them (one, or a list or tuple of them).
pub(super) fn overrides(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(set) = set else {
        return Ok(Vec::new());
    };
    if let Ok(d) = set.downcast::<PyDict>() {
        return d
            .iter()
            .map(|(k, v)| {
                let key: String = k.extract().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "set: key {}: the keys of set= are strings, dotted paths such as \
                         \"lattice.N1\"",
                        k.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                    ))
                })?;
                Ok(format!("{key}={}", to_toml(&v, &key, "set")?))
            })
            .collect();
    }
    let entries: Vec<Bound<'_, PyAny>> = if set.is_instance_of::<PyString>() {
        vec![set.clone()]
    } else if set.is_instance_of::<PyList>() || set.is_instance_of::<PyTuple>() {
        set.try_iter()?.collect::<PyResult<_>>()?
    } else {
        return Err(PyTypeError::new_err(format!(
            "set: of type {}; set= takes a dict ({{\"lattice.N1\": 5}}) or \"key=value\" strings \
             as --set does ([\"lattice.N1=5\"])",
            set.get_type().name()?
        )));
    };
    entries
        .iter()
        .map(|entry| {
            let text = entry.extract::<String>().ok().filter(|t| t.contains('='));
            text.ok_or_else(|| {
                let repr = entry.repr().map_or_else(|_| "?".into(), |r| r.to_string());
                PyTypeError::new_err(format!(
                    "set: {repr} is not a \"key=value\" string (such as \"lattice.N1=5\"); \
                     set= also takes a dict, {{\"lattice.N1\": 5}}"
                ))
            })
        })
        .collect()
}

/// A configuration error in Python's terms: `set` for the command line's `--set`.
pub(super) fn config_error(e: strata_files::config::ConfigError) -> PyErr {
    use strata_files::config::ConfigError as E;
    let message = match e {
        E::Override { arg, message } => format!("set {arg:?}: {message}"),
        E::Key { file, key, message } => {
            let file = file.replace(" (--set ", " (set ");
            format!("{file}: key `{key}`: {message}")
        }
        other => other.to_string(),
    };
    ConfigError::new_err(message)
}

/// A run configuration from a path (str or os.PathLike), the text of a run file (a str with
/// a newline or an `=`), or a dict shaped like the file; with `set=` overrides. Returns it
/// with the name messages give it.
pub(super) fn config_of(
    config: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
) -> PyResult<(RunConfig, String)> {
    let overrides = overrides(set)?;
    if let Ok(d) = config.downcast::<PyDict>() {
        let toml::Value::Table(table) = to_toml(d.as_any(), "", "<dict>")? else {
            unreachable!("a dict is a table")
        };
        let name = "<dict>";
        return Ok((
            RunConfig::from_table(name, table, &overrides).map_err(config_error)?,
            name.into(),
        ));
    }
    if let Ok(text) = config.downcast::<PyString>() {
        let text: String = text.extract()?;
        let text = text.as_str();
        if text.contains('\n') || text.contains('=') {
            let name = "<string>";
            return Ok((
                RunConfig::parse(name, text, &overrides).map_err(config_error)?,
                name.into(),
            ));
        }
    }
    const ACCEPTED: &str = "a path to a run file, the text of one, or a dict shaped like one";
    let path: PathBuf = config
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("config: {ACCEPTED}")))?;
    if path.as_os_str().to_string_lossy().trim().is_empty() {
        return Err(ConfigError::new_err(format!(
            "config: an empty path; give {ACCEPTED}"
        )));
    }
    let name = path.display().to_string();
    Ok((
        RunConfig::load(&path, &overrides).map_err(config_error)?,
        name,
    ))
}
