//! Reading a TOML table key by key, for run files (`config`) and sweep files (`sweep`):
//! the message a value of the wrong kind gets, and the check that no key went unread (a
//! misspelt key must not be silently ignored).

/// A table read key by key. Every key asked for is remembered, so that [`Keys::unread`]
/// can name the first key of the table that nothing read. Errors are messages about the
/// key; the reader that owns the table says which file and table it is in.
pub struct Keys<'a> {
    table: &'a toml::Table,
    known: Vec<&'static str>,
}

impl<'a> Keys<'a> {
    pub fn new(table: &'a toml::Table) -> Self {
        Keys {
            table,
            known: Vec::new(),
        }
    }

    /// The raw value of `key`, if the table has it.
    pub fn get(&mut self, key: &'static str) -> Option<&'a toml::Value> {
        self.known.push(key);
        self.table.get(key)
    }

    /// The raw value of `key` without marking it read (for messages).
    pub fn peek(&self, key: &str) -> Option<&'a toml::Value> {
        self.table.get(key)
    }

    pub fn boolean(&mut self, key: &'static str) -> Result<Option<bool>, String> {
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::Boolean(b)) => Ok(Some(*b)),
            Some(other) => Err(format!("must be true or false, got {}", describe(other))),
        }
    }

    pub fn string(&mut self, key: &'static str) -> Result<Option<&'a str>, String> {
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s)),
            Some(other) => Err(format!("must be a string, got {}", describe(other))),
        }
    }

    /// A string key, one of `choices`.
    pub fn choice(
        &mut self,
        key: &'static str,
        choices: &[&'static str],
    ) -> Result<Option<&'static str>, String> {
        let Some(value) = self.get(key) else {
            return Ok(None);
        };
        value
            .as_str()
            .and_then(|s| choices.iter().copied().find(|c| *c == s))
            .map(Some)
            .ok_or_else(|| format!("must be {}, got {}", quoted(choices), describe(value)))
    }

    /// Every key of the table, read or not.
    pub fn table_keys(&self) -> impl Iterator<Item = &'a str> {
        self.table.keys().map(String::as_str)
    }

    /// The keys read so far, in the order they were asked for.
    pub fn known(&self) -> &[&'static str] {
        &self.known
    }

    /// The first key of the table that was never read, and a hint if it is close to a
    /// known key ([`suggestion`]).
    pub fn unread(&self) -> Option<(&'a str, String)> {
        let key = self
            .table
            .keys()
            .find(|key| !self.known.contains(&key.as_str()))?;
        Some((key, suggestion(key, &self.known)))
    }
}

/// ` (did you mean `N1`?)` when `key` is one of `known` spelt with other capitals or
/// within two edits of one (the closest), else empty.
pub fn suggestion(key: &str, known: &[&str]) -> String {
    let lower = key.to_ascii_lowercase();
    known
        .iter()
        .map(|k| (strsim::osa_distance(&k.to_ascii_lowercase(), &lower), k))
        .min()
        .filter(|&(distance, k)| distance <= 2 && distance < k.len().min(key.len()))
        .map(|(_, k)| format!(" (did you mean `{k}`?)"))
        .unwrap_or_default()
}

/// `"a" or "b"`: the accepted strings, for a message.
pub fn quoted(choices: &[&str]) -> String {
    choices
        .iter()
        .map(|c| format!("\"{c}\""))
        .collect::<Vec<_>>()
        .join(" or ")
}

/// How a raw value reads in a message.
pub fn describe(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => format!("the string \"{s}\""),
        toml::Value::Integer(n) => n.to_string(),
        toml::Value::Float(x) => format!("{x:?}"),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Datetime(d) => format!("the date {d}"),
        toml::Value::Array(_) => "an array".to_string(),
        toml::Value::Table(_) => "a table".to_string(),
    }
}
