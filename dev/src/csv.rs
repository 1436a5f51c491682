//! The benches' measurement tables: a header line of column names, then one line of values per
//! row, comma-separated, a value quoted (`"…"`, a quote doubled) where it holds a comma, a quote
//! or a line break (RFC 4180). The benches write them; their reports, `examples/report.rs` and
//! anyone with a spreadsheet read them.
//!
//! Numbers are written with Rust's `{}` (the shortest decimal that reads back as the same
//! `f64`), so a report made from the file computes exactly what the bench measured.

use std::fmt::Display;
use std::path::Path;

/// A table: column names and rows of text values.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new(header: &[&str]) -> Table {
        Table {
            header: header.iter().map(|h| h.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row; panics unless it has one value per column.
    pub fn push(&mut self, row: Vec<String>) {
        assert_eq!(
            row.len(),
            self.header.len(),
            "a row needs one value per column ({:?})",
            self.header
        );
        self.rows.push(row);
    }

    /// The rows, each looked up by column name.
    pub fn rows(&self) -> impl Iterator<Item = Row<'_>> {
        self.rows.iter().map(move |values| Row {
            header: &self.header,
            values,
        })
    }

    /// The table's text: the header line, then the rows, each line ending in `\n`.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        for line in std::iter::once(&self.header).chain(&self.rows) {
            let fields: Vec<String> = line.iter().map(|v| quote(v)).collect();
            out += &fields.join(",");
            out.push('\n');
        }
        out
    }

    /// Parses [`Table::to_text`]'s format (blank lines are skipped).
    pub fn parse(text: &str) -> Result<Table, String> {
        let mut lines = split_records(text)?.into_iter();
        let header = lines.next().ok_or("an empty table (no header)")?;
        let mut table = Table {
            header,
            rows: Vec::new(),
        };
        for (k, row) in lines.enumerate() {
            if row.len() != table.header.len() {
                return Err(format!(
                    "row {}: {} values for {} columns",
                    k + 1,
                    row.len(),
                    table.header.len()
                ));
            }
            table.rows.push(row);
        }
        Ok(table)
    }

    /// Writes [`Table::to_text`] to `path`.
    pub fn write(&self, path: &Path) -> Result<(), String> {
        std::fs::write(path, self.to_text()).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// In a `key,value` table ([`key_values`]), the value of `key`.
    pub fn value(&self, key: &str) -> Result<&str, String> {
        self.rows()
            .find(|r| r.get("key").is_ok_and(|k| k == key))
            .ok_or_else(|| format!("no {key:?}"))?
            .get("value")
    }

    /// [`Table::value`] parsed as a `T`.
    pub fn parse_value<T: std::str::FromStr>(&self, key: &str) -> Result<T, String> {
        let v = self.value(key)?;
        v.parse().map_err(|_| format!("{key:?}: cannot read {v:?}"))
    }

    /// Reads and parses the table at `path`.
    pub fn read(path: &Path) -> Result<Table, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Table::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// One row of a [`Table`].
#[derive(Clone, Copy, Debug)]
pub struct Row<'a> {
    header: &'a [String],
    values: &'a [String],
}

impl<'a> Row<'a> {
    /// The value of column `name`; an error if there is no such column.
    pub fn get(&self, name: &str) -> Result<&'a str, String> {
        self.header
            .iter()
            .position(|h| h == name)
            .map(|k| self.values[k].as_str())
            .ok_or_else(|| format!("no column {name:?}"))
    }

    /// The value of column `name` parsed as a `T`.
    pub fn parse<T: std::str::FromStr>(&self, name: &str) -> Result<T, String> {
        let v = self.get(name)?;
        v.parse()
            .map_err(|_| format!("column {name:?}: cannot read {v:?}"))
    }

    /// The space-separated list in column `name` (empty for an empty value).
    pub fn list<T: std::str::FromStr>(&self, name: &str) -> Result<Vec<T>, String> {
        self.get(name)?
            .split_whitespace()
            .map(|v| {
                v.parse()
                    .map_err(|_| format!("column {name:?}: cannot read {v:?}"))
            })
            .collect()
    }
}

/// A `key,value` table of `pairs`, in order.
pub fn key_values(pairs: Vec<(&str, String)>) -> Table {
    let mut table = Table::new(&["key", "value"]);
    for (key, value) in pairs {
        table.push(vec![key.to_string(), value]);
    }
    table
}

/// A list of values as one space-separated field (read back by [`Row::list`]).
pub fn list<T: Display>(values: &[T]) -> String {
    values
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// `value`, quoted where it must be.
fn quote(value: &str) -> String {
    if value.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", value.replace('"', "\"\""))
    } else {
        value.to_string()
    }
}

/// The records of `text`, each a list of unquoted fields.
fn split_records(text: &str) -> Result<Vec<Vec<String>>, String> {
    let mut records = Vec::new();
    let (mut record, mut field) = (Vec::new(), String::new());
    let (mut quoted, mut any) = (false, false);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') if field.is_empty() => {
                quoted = true;
                any = true;
            }
            (false, ',') => {
                record.push(std::mem::take(&mut field));
                any = true;
            }
            (false, '\n') => {
                if any || !field.is_empty() {
                    record.push(std::mem::take(&mut field));
                    records.push(std::mem::take(&mut record));
                }
                any = false;
            }
            (false, '\r') => {}
            (false, c) => field.push(c),
        }
    }
    if quoted {
        return Err("a quoted value is not closed".into());
    }
    if any || !field.is_empty() {
        record.push(field);
        records.push(record);
    }
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_reads_back_as_written() {
        let mut t = Table::new(&["name", "value", "list"]);
        t.push(vec![
            "a, \"b\"".into(),
            0.1f64.to_string(),
            list(&[1.5, 2.0]),
        ]);
        t.push(vec![String::new(), "x\ny".into(), list::<f64>(&[])]);
        let back = Table::parse(&t.to_text()).unwrap();
        assert_eq!(back, t);
        let rows: Vec<Row> = back.rows().collect();
        assert_eq!(rows[0].get("name").unwrap(), "a, \"b\"");
        assert_eq!(rows[0].parse::<f64>("value").unwrap(), 0.1);
        assert_eq!(rows[0].list::<f64>("list").unwrap(), vec![1.5, 2.0]);
        assert!(rows[1].list::<f64>("list").unwrap().is_empty());
        assert!(rows[1].get("missing").is_err());
    }
}
