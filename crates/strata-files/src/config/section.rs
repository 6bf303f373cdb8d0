//! Reading a run file's sections: each key through its entry of the one table of keys
//! (`keys`), with the file, the section and the accepted range in every error.

use super::*;
use crate::keys::{Goes, Key};

/// Where keys come from, for messages: the file, or the command line for overridden keys.
pub(super) struct Source<'a> {
    pub(super) file: &'a str,
    pub(super) overridden: &'a BTreeSet<String>,
}

impl Source<'_> {
    pub(super) fn key_error(&self, key: &str, message: String) -> ConfigError {
        // The override of the key, or of the table that holds it (`--set output.window=..`
        // for `output.window.columns`).
        let set = self.overridden.iter().find(|set| {
            key.strip_prefix(set.as_str())
                .is_some_and(|rest| rest.is_empty() || rest.starts_with('.'))
        });
        let file = match set {
            Some(set) => format!("{} (--set {set})", self.file),
            None => self.file.to_string(),
        };
        ConfigError::Key {
            file,
            key: key.to_string(),
            message,
        }
    }

    pub(super) fn file_error(&self, message: String) -> ConfigError {
        ConfigError::File {
            file: self.file.to_string(),
            message,
        }
    }
}

impl Source<'_> {
    /// A run description the model refuses, said as the key of `table` at fault.
    pub(super) fn invalid(&self, table: &str, error: InvalidParams) -> ConfigError {
        self.key_error(&format!("{table}.{}", error.key), error.message)
    }
}

/// One table of a run file, read key by key through the entries of [`keys`]; keys never
/// read are errors.
pub(super) struct Section<'a> {
    source: &'a Source<'a>,
    name: &'static str,
    keys: Keys<'a>,
}

impl<'a> Section<'a> {
    pub(super) fn new(source: &'a Source<'a>, name: &'static str, table: &'a toml::Table) -> Self {
        Section {
            source,
            name,
            keys: Keys::new(table),
        }
    }

    pub(super) fn error(&self, key: &str, message: String) -> ConfigError {
        self.source
            .key_error(&format!("{}.{key}", self.name), message)
    }

    pub(super) fn missing(&self, key: &str, accepted: &str) -> ConfigError {
        self.error(
            key,
            format!("is required ({accepted}) but missing from [{}]", self.name),
        )
    }

    /// An integer key, in its range but from `min`, if given.
    pub(super) fn int_from(
        &mut self,
        key: &keys::Int,
        min: i64,
    ) -> Result<Option<i64>, ConfigError> {
        match self.keys.get(key.name) {
            None => Ok(None),
            Some(toml::Value::Integer(n)) if (min..=key.max).contains(n) => Ok(Some(*n)),
            Some(other) if key.word.is_some() => Err(self.error(
                key.name,
                format!("must be {}, got {}", key.accepted(), describe(other)),
            )),
            Some(other) => Err(self.error(
                key.name,
                format!(
                    "must be an integer from {min} to {}, got {}",
                    key.max,
                    describe(other)
                ),
            )),
        }
    }

    /// An integer key, if given.
    pub(super) fn int(&mut self, key: &keys::Int) -> Result<Option<i64>, ConfigError> {
        self.int_from(key, key.min)
    }

    /// An integer key, or its default.
    pub(super) fn int_value(&mut self, key: &keys::Int) -> Result<i64, ConfigError> {
        let given = self.int(key)?;
        self.or_default(key.name, given, key.default, || key.accepted())
    }

    /// `given`, or else the default of the key.
    fn or_default<T>(
        &self,
        name: &str,
        given: Option<T>,
        default: Fallback<T>,
        accepted: impl FnOnce() -> String,
    ) -> Result<T, ConfigError> {
        match (given, default) {
            (Some(x), _) | (None, Fallback::Value(x)) => Ok(x),
            (None, _) => Err(self.missing(name, &accepted())),
        }
    }

    /// A count (an integer key whose range keeps it below 2^31), or its default.
    pub(super) fn count(&mut self, key: &keys::Int) -> Result<u32, ConfigError> {
        self.int_value(key).map(count)
    }

    /// A count named `name`, one of the keys a pattern entry (`N1 .. NK`) stands for.
    pub(super) fn count_named(
        &mut self,
        key: &keys::Int,
        name: &'static str,
    ) -> Result<u32, ConfigError> {
        self.int_value(&keys::Int { name, ..*key }).map(count)
    }

    /// Fails on a key of a species above `species` (`N3` or `s13` in a run of two), which
    /// would otherwise be an unknown key.
    pub(super) fn beyond_species(&self, species: usize) -> Result<(), ConfigError> {
        let above = |name: &str| {
            let names = keys::lattice::POUR
                .iter()
                .chain(keys::lattice::SLOPES.iter().flatten());
            names.clone().position(|n| *n == name).is_some_and(|_| {
                name.bytes()
                    .filter(u8::is_ascii_digit)
                    .any(|d| usize::from(d - b'0') > species)
            })
        };
        match self.keys.table_keys().find(|k| above(k)) {
            Some(key) => Err(self.error(
                key,
                format!(
                    "names a species above {species}, but species = {species}; set `species` \
                     to the number of species of the run, or remove the key"
                ),
            )),
            None => Ok(()),
        }
    }

    /// Whether key `name` holds the string `word` (read if so; else its entry reads it,
    /// naming `word` among what it accepts).
    pub(super) fn word(&mut self, name: &'static str, word: &str) -> bool {
        let found = self.keys.peek(name).and_then(toml::Value::as_str) == Some(word);
        if found {
            self.keys.get(name);
        }
        found
    }

    /// A window key, if given: its two ranges, each if given, the first at most `width`.
    pub(super) fn window(
        &mut self,
        key: &keys::Window,
        width: f64,
    ) -> Result<Option<[Option<[f64; 2]>; 2]>, ConfigError> {
        let Some(value) = self.keys.get(key.name) else {
            return Ok(None);
        };
        let Some(table) = value.as_table() else {
            return Err(self.error(
                key.name,
                format!("must be {}, got {}", key.accepted(), describe(value)),
            ));
        };
        let names = key.parts.map(|p| p.name);
        if let Some(unknown) = table.keys().find(|k| !names.contains(&k.as_str())) {
            return Err(self.error(
                &format!("{}.{unknown}", key.name),
                format!("unknown key; {} accepts {}", key.name, names.join(", ")),
            ));
        }
        let mut ranges = [None; 2];
        for (range, (part, max)) in ranges
            .iter_mut()
            .zip(key.parts.iter().zip([width, f64::INFINITY]))
        {
            let Some(value) = table.get(part.name) else {
                continue;
            };
            let number = |v: &toml::Value| match v {
                toml::Value::Integer(n) => Some(*n as f64),
                toml::Value::Float(x) if !part.integer => Some(*x),
                _ => None,
            };
            let pair = match value.as_array().map(Vec::as_slice) {
                Some([lo, hi]) => number(lo).zip(number(hi)),
                _ => None,
            };
            let max = max.min(part.max);
            let ordered = |lo: f64, hi: f64| if part.closed { lo <= hi } else { lo < hi };
            match pair {
                Some((lo, hi)) if lo >= part.min && hi <= max && ordered(lo, hi) => {
                    *range = Some([lo, hi]);
                }
                _ => {
                    let bound = match part.max_key {
                        Some(name) => format!(" ({name} = {max})"),
                        None => String::new(),
                    };
                    return Err(self.error(
                        &format!("{}.{}", key.name, part.name),
                        format!("must be {}{bound}, got {value}", part.accepted()),
                    ));
                }
            }
        }
        Ok(Some(ranges))
    }

    /// A number key, if given (integers are accepted as numbers).
    pub(super) fn num(&mut self, key: &keys::Num) -> Result<Option<f64>, ConfigError> {
        let value = match self.keys.get(key.name) {
            None => return Ok(None),
            Some(toml::Value::Float(x)) => Some(*x),
            Some(toml::Value::Integer(n)) => Some(*n as f64),
            Some(_) => None,
        };
        match value {
            Some(x) if key.admits(x) => Ok(Some(x)),
            _ => {
                let got = self.keys.peek(key.name).map(describe).unwrap_or_default();
                Err(self.error(key.name, format!("must be {}, got {got}", key.accepted())))
            }
        }
    }

    /// A number key, or its default.
    pub(super) fn num_value(&mut self, key: &keys::Num) -> Result<f64, ConfigError> {
        let given = self.num(key)?;
        self.or_default(key.name, given, key.default, || key.accepted())
    }

    pub(super) fn boolean(&mut self, key: &keys::Bool) -> Result<bool, ConfigError> {
        let value = self
            .keys
            .boolean(key.name)
            .map_err(|m| self.error(key.name, m))?;
        Ok(value.unwrap_or(key.default))
    }

    /// A string key, one of its choices, or its default.
    pub(super) fn choice(&mut self, key: &keys::Choice) -> Result<&'static str, ConfigError> {
        let value = self
            .keys
            .choice(key.name, key.choices)
            .map_err(|m| self.error(key.name, m))?;
        Ok(value.unwrap_or(key.default))
    }

    /// Puts the value of `key` (or its default) where its entry says, in a lattice's
    /// description; `false` where the entry leaves the key to the validator.
    pub(super) fn place_in_lattice(
        &mut self,
        key: Key,
        spec: &mut LatticeSpec,
    ) -> Result<bool, ConfigError> {
        match key {
            Key::Int(entry) => match entry.goes {
                Goes::Lattice(set) => set(spec, self.int_value(entry)?),
                _ => return Ok(false),
            },
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// Puts the value of `key` (or its default) where its entry says, in a continuum's
    /// description; `false` where the entry leaves the key to the validator.
    pub(super) fn place_in_continuum(
        &mut self,
        key: Key,
        spec: &mut ContinuumSpec,
    ) -> Result<bool, ConfigError> {
        match key {
            Key::Int(entry) => match entry.goes {
                Goes::ContinuumCount(set) => set(spec, self.int_value(entry)?),
                _ => return Ok(false),
            },
            Key::Num(entry) => match entry.goes {
                Goes::Continuum(set) => set(spec, self.num_value(entry)?),
                _ => return Ok(false),
            },
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// The error of a key of the registry that its validator does not read: a key added
    /// without a place for its value to go (which the tests of every valid file catch).
    pub(super) fn unplaced(&self, key: Key) -> ConfigError {
        self.error(
            key.name(),
            format!(
                "has no place to go in [{}] (its entry in keys.rs needs `goes`)",
                self.name
            ),
        )
    }

    /// The `regime` key.
    pub(super) fn regime(&mut self) -> Result<Regime, ConfigError> {
        Ok(match self.choice(&keys::REGIME)? {
            "thin" => Regime::Thin,
            _ => Regime::Thick,
        })
    }

    /// The `boundary` key.
    pub(super) fn boundary(&mut self) -> Result<Boundary, ConfigError> {
        Ok(match self.choice(&keys::BOUNDARY)? {
            "open" => Boundary::Open,
            _ => Boundary::Wall,
        })
    }

    /// Fails on the first key of the table that is not one of `accepted`, before any key
    /// is read: a misspelt `s222` is then named as unknown, not taken for a missing `s22`.
    pub(super) fn refuse_unknown(&self, accepted: &[&str]) -> Result<(), ConfigError> {
        let unknown = self.keys.table_keys().find(|key| !accepted.contains(key));
        let Some(key) = unknown else {
            return Ok(());
        };
        let hint = suggestion(key, accepted);
        Err(self.error(
            key,
            format!(
                "unknown key{hint}; [{}] accepts {}",
                self.name,
                accepted.join(", ")
            ),
        ))
    }

    /// Fails on the first key of the table that was never read.
    pub(super) fn finish(self) -> Result<(), ConfigError> {
        match self.keys.unread() {
            None => Ok(()),
            Some((key, hint)) => Err(self.error(
                key,
                format!(
                    "unknown key{hint}; [{}] accepts {}",
                    self.name,
                    self.keys.known().join(", ")
                ),
            )),
        }
    }
}

/// The names of `keys`.
pub(super) fn names(keys: &[keys::Key]) -> Vec<&'static str> {
    keys.iter().map(|k| k.name()).collect()
}
