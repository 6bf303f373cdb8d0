//! docs/configuration.md's tables of keys, written from the registry: a row per key, its
//! meaning, what it accepts and its default, for every table of a run file.

use super::{Key, Section, SECTIONS};

/// The reference table of one run-file table (`lattice`, `continuum`, `stop` or
/// `output`), in Markdown: a row per key, with what each model accepts where they differ.
pub fn reference_table(table: &str) -> String {
    let sections: Vec<&Section> = SECTIONS.iter().filter(|s| s.table == table).collect();
    let mut names: Vec<&str> = Vec::new();
    for section in &sections {
        for key in section.keys {
            if !names.contains(&key.name()) {
                names.push(key.name());
            }
        }
    }
    let mut out =
        String::from("| key | meaning | accepted | default |\n| --- | --- | --- | --- |\n");
    for name in names {
        // The key in each section that has it, labelled by model where they differ.
        let entries: Vec<(Option<&str>, Key)> = sections
            .iter()
            .filter_map(|s| {
                s.keys
                    .iter()
                    .find(|k| k.name() == name)
                    .map(|k| (s.model, *k))
            })
            .collect();
        let column = |f: &dyn Fn(Key) -> String| -> String {
            let values: Vec<String> = entries.iter().map(|(_, k)| f(*k)).collect();
            if values.iter().all(|v| *v == values[0]) {
                return values[0].clone();
            }
            entries
                .iter()
                .zip(&values)
                .map(|((model, _), v)| format!("{v} ({})", model.unwrap_or_default()))
                .collect::<Vec<_>>()
                .join("; ")
        };
        let only = match (entries.as_slice(), sections.len()) {
            ([(Some(model), _)], n) if n > 1 => format!(" ({model} only)"),
            _ => String::new(),
        };
        out.push_str(&format!(
            "| `{name}`{only} | {} | {} | {} |\n",
            entries[0].1.meaning(),
            column(&|k| k.accepted()),
            column(&|k| k.default()),
        ));
    }
    out
}

/// Opening and closing marks of a generated table in docs/configuration.md:
/// `<!-- keys: lattice -->` ... `<!-- end of keys -->`.
const OPEN: &str = "<!-- keys: ";
const CLOSE: &str = "<!-- end of keys -->";

/// `text` (docs/configuration.md) with every marked table written anew from this module.
pub fn update_reference(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(OPEN) {
        let after = &rest[start + OPEN.len()..];
        let (Some(name_end), Some(close)) = (after.find(" -->"), after.find(CLOSE)) else {
            break;
        };
        let table = &after[..name_end];
        out.push_str(&rest[..start]);
        out.push_str(&format!(
            "{OPEN}{table} -->\n{}{CLOSE}",
            reference_table(table)
        ));
        rest = &after[close + CLOSE.len()..];
    }
    out.push_str(rest);
    out
}
