//! The keys of a sweep file's tables, read one by one with the errors a sweep file gives
//! (the file, the section, the key and what it accepts).

use super::*;

/// One table of a sweep file, read key by key; keys never read are errors.
pub(super) struct Reader<'a> {
    ctx: &'a Context<'a>,
    /// `[[axis]] 2: ` or empty.
    place: String,
    /// The dotted path of the table, for keys in messages (empty inside `[[...]]` tables).
    prefix: String,
    keys: Keys<'a>,
}

impl<'a> Reader<'a> {
    /// The table at `path` (empty for the entries of an array of tables, named by `place`).
    pub(super) fn new(
        ctx: &'a Context<'a>,
        place: &str,
        path: &str,
        table: &'a toml::Table,
    ) -> Self {
        Reader {
            ctx,
            place: place.to_string(),
            prefix: if path.is_empty() {
                String::new()
            } else {
                format!("{path}.")
            },
            keys: Keys::new(table),
        }
    }

    pub(super) fn error(&self, key: &str, message: String) -> SweepError {
        self.ctx
            .key(&self.place, &format!("{}{key}", self.prefix), message)
    }

    pub(super) fn get(&mut self, key: &'static str) -> Option<&'a toml::Value> {
        self.keys.get(key)
    }

    pub(super) fn string(&mut self, key: &'static str) -> Result<Option<&'a str>, SweepError> {
        self.keys.string(key).map_err(|m| self.error(key, m))
    }

    pub(super) fn boolean(&mut self, key: &'static str) -> Result<Option<bool>, SweepError> {
        self.keys.boolean(key).map_err(|m| self.error(key, m))
    }

    pub(super) fn choice(
        &mut self,
        key: &'static str,
        choices: &[&'static str],
    ) -> Result<Option<&'static str>, SweepError> {
        self.keys
            .choice(key, choices)
            .map_err(|m| self.error(key, m))
    }

    /// A number (integer or float).
    pub(super) fn number(
        &mut self,
        key: &'static str,
    ) -> Result<Option<&'a toml::Value>, SweepError> {
        match self.get(key) {
            None => Ok(None),
            Some(v @ (toml::Value::Integer(_) | toml::Value::Float(_))) if finite(v) => Ok(Some(v)),
            Some(other) => Err(self.error(
                key,
                format!("must be a finite number, got {}", describe(other)),
            )),
        }
    }

    pub(super) fn finish(self) -> Result<(), SweepError> {
        match self.keys.unread() {
            None => Ok(()),
            Some((key, hint)) => Err(self.error(
                key,
                format!(
                    "unknown key{hint}; accepted: {}",
                    self.keys.known().join(", ")
                ),
            )),
        }
    }
}

pub(super) fn finite(value: &toml::Value) -> bool {
    match value {
        toml::Value::Float(x) => x.is_finite(),
        _ => true,
    }
}
