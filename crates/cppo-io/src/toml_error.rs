//! TOML config parsing with errors a user can act on: the path of the bad field
//! (`simulation.duration_s`, `curriculum.stages[1].clip`), the line and column with the
//! line's text, and the parser's message, all on one line.
//!
//! Every config kind (task, experiment, reproduction settings, the stock environment) goes
//! through [`parse`] or, for a table assembled from several files, [`from_table`].

use serde::de::DeserializeOwned;
use std::fmt;

/// A config that did not parse: which field, what is wrong, and where in the text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// Path of the bad field (`ppo.epochs`); `None` for a syntax error or a problem with
    /// the document as a whole.
    pub field: Option<String>,
    /// The parser's message on one line, with `(line L, column C: `text`)` where known.
    pub message: String,
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.field {
            Some(field) => write!(f, "field `{field}`: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for FieldError {}

/// Parses TOML `text` into a `T`; the error names the field, line and column.
pub fn parse<T: DeserializeOwned>(text: &str) -> Result<T, FieldError> {
    serde_path_to_error::deserialize(toml::Deserializer::new(text))
        .map_err(|e| path_error(e, Some(text)))
}

/// Parses TOML `text` into a table (syntax only), for callers that merge tables before
/// deserializing them with [`from_table`].
pub fn parse_table(text: &str) -> Result<toml::Table, FieldError> {
    text.parse::<toml::Table>().map_err(|e| FieldError {
        field: None,
        message: located(&e, text),
    })
}

/// Deserializes a `T` from an assembled `table`; the error names the field (a table built
/// from several files has no single text to give a line in).
pub fn from_table<T: DeserializeOwned>(table: toml::Table) -> Result<T, FieldError> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| path_error(e, None))
}

fn path_error(e: serde_path_to_error::Error<toml::de::Error>, text: Option<&str>) -> FieldError {
    let field = e.path().to_string();
    let e = e.into_inner();
    let message = match text {
        Some(text) => located(&e, text),
        None => one_line(e.message()),
    };
    FieldError {
        // serde_path_to_error writes the root as `.`.
        field: (!field.is_empty() && field != ".").then_some(field),
        message,
    }
}

/// The parser's message with ` (line L, column C: `text`)` where the error has a span.
fn located(e: &toml::de::Error, text: &str) -> String {
    let at = e
        .span()
        .map(|s| format!(" ({})", line_column(text, s.start)))
        .unwrap_or_default();
    format!("{}{at}", one_line(e.message()))
}

/// "line L, column C: `the line`" (1-based) of byte `offset` of `text`: the line names the
/// key where a syntax error has no field path.
pub fn line_column(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let before = &text.as_bytes()[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let column = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
    let source: String = text
        .lines()
        .nth(line - 1)
        .unwrap_or("")
        .trim()
        .chars()
        .take(80)
        .collect();
    if source.is_empty() {
        format!("line {line}, column {column}")
    } else {
        format!("line {line}, column {column}: `{source}`")
    }
}

/// A parser message on one line.
pub fn one_line(message: &str) -> String {
    message
        .trim()
        .split('\n')
        .map(str::trim)
        .collect::<Vec<_>>()
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        epochs: u32,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Outer {
        name: String,
        ppo: Inner,
    }

    #[test]
    fn a_type_error_names_the_field_line_and_column() {
        let err = parse::<Outer>("name = \"a\"\n[ppo]\nepochs = \"ten\"\n").unwrap_err();
        assert_eq!(err.field.as_deref(), Some("ppo.epochs"));
        let msg = err.to_string();
        assert!(msg.starts_with("field `ppo.epochs`: "), "{msg}");
        assert!(
            msg.contains("line 3, column 10: `epochs = \"ten\"`"),
            "{msg}"
        );
        assert!(!msg.contains('\n'), "{msg}");
    }

    #[test]
    fn a_syntax_error_has_a_line_and_no_field() {
        let err = parse_table("name = \"a\"\n[ppo\n").unwrap_err();
        assert_eq!(err.field, None);
        assert!(err.message.contains("line 2"), "{}", err.message);
        assert!(!err.message.contains('\n'), "{}", err.message);
    }

    #[test]
    fn an_assembled_table_still_names_the_field() {
        let mut t = parse_table("name = \"a\"\n").unwrap();
        let ppo = parse_table("epochs = -1\n").unwrap();
        t.insert("ppo".into(), toml::Value::Table(ppo));
        let err = from_table::<Outer>(t).unwrap_err();
        assert_eq!(err.field.as_deref(), Some("ppo.epochs"));
    }

    #[test]
    fn an_unknown_key_is_reported_at_its_line() {
        let err = parse::<Outer>("name = \"a\"\nnaem = 1\n[ppo]\nepochs = 1\n").unwrap_err();
        assert!(err.message.contains("unknown field `naem`"), "{err}");
        assert!(err.message.contains("line 2"), "{err}");
    }

    #[test]
    fn line_column_counts_from_one_and_clamps() {
        assert_eq!(line_column("ab\ncd", 4), "line 2, column 2: `cd`");
        assert_eq!(line_column("ab", 99), "line 1, column 3: `ab`");
        assert_eq!(line_column("", 0), "line 1, column 1");
    }

    #[test]
    fn one_line_joins_lines() {
        assert_eq!(one_line("  a\n  b \n"), "a; b");
    }
}
