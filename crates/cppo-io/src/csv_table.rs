//! CSV through the `csv` crate: a field written with quotes is read back without them, and
//! a reader finds a column by its header name.
//!
//! The metrics files are appended row by row while training runs, so writing is one line
//! at a time ([`record_line`]); reading takes a whole file ([`read_column`],
//! [`truncate_rows`]).

use std::path::Path;

/// A CSV file that cannot be used, naming the file and what is wrong.
#[derive(Debug)]
pub struct CsvError {
    /// The file.
    pub path: String,
    /// What is wrong (row numbers count data rows from 1).
    pub message: String,
}

impl std::fmt::Display for CsvError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

impl std::error::Error for CsvError {}

fn error(path: &Path, message: impl Into<String>) -> CsvError {
    CsvError {
        path: path.display().to_string(),
        message: message.into(),
    }
}

/// One CSV record as a line without its newline, each field quoted where it needs it.
pub fn record_line<I, S>(fields: I) -> String
where
    I: IntoIterator<Item = S>,
    S: AsRef<[u8]>,
{
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    w.write_record(fields)
        .expect("writing CSV to memory cannot fail");
    let mut bytes = w.into_inner().expect("flushing CSV to memory cannot fail");
    bytes.pop();
    String::from_utf8(bytes).expect("fields were UTF-8")
}

/// One field, quoted when it holds a comma, a quote or a line break.
pub fn field(s: &str) -> String {
    // Alone in a record, the csv crate writes an empty field as `""` (an empty line would
    // read as no record); as one field among others it stays empty.
    if s.is_empty() {
        return String::new();
    }
    record_line([s])
}

/// The values of numeric column `column` of the CSV file at `path` (a header row first).
pub fn read_column(path: &Path, column: &str) -> Result<Vec<f64>, CsvError> {
    let mut r = csv::Reader::from_path(path).map_err(|e| error(path, e.to_string()))?;
    let k = r
        .headers()
        .map_err(|e| error(path, e.to_string()))?
        .iter()
        .position(|h| h == column)
        .ok_or_else(|| error(path, format!("no column `{column}`")))?;
    r.records()
        .enumerate()
        .map(|(i, rec)| {
            let rec = rec.map_err(|e| error(path, format!("row {}: {e}", i + 1)))?;
            rec.get(k)
                .and_then(|v| v.trim().parse::<f64>().ok())
                .ok_or_else(|| {
                    error(
                        path,
                        format!("row {}: column `{column}` is not a number", i + 1),
                    )
                })
        })
        .collect()
}

/// The text of CSV `text` cut to its header and first `rows` records (a resumed run drops
/// the rows written after its checkpoint); `None` when it has fewer records.
pub fn truncate_rows(text: &str, rows: u64) -> Result<Option<String>, csv::Error> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(text.as_bytes());
    let mut kept = 0u64;
    let mut rec = csv::ByteRecord::new();
    let mut end = 0usize;
    // The header is record 0; keep records 0..=rows and cut after the last one's line.
    while kept <= rows {
        if !r.read_byte_record(&mut rec)? {
            return Ok(None);
        }
        end = r.position().byte() as usize;
        kept += 1;
    }
    let mut out = text[..end].to_string();
    if !out.ends_with('\n') {
        out.push('\n');
    }
    Ok(Some(out))
}

/// Number of data records (after the header) of CSV `text`.
pub fn count_rows(text: &str) -> Result<u64, csv::Error> {
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let mut n = 0;
    let mut rec = csv::ByteRecord::new();
    while r.read_byte_record(&mut rec)? {
        n += 1;
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_on_write_is_undone_on_read() {
        let dir = std::env::temp_dir().join(format!("cppo-io-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        let text = format!(
            "{}\n{}\n{}\n",
            record_line(["name", "x"]),
            record_line(["rule, strict", "1.5"]),
            record_line(["say \"hi\"", "2"]),
        );
        assert!(text.contains("\"rule, strict\",1.5"), "{text}");
        std::fs::write(&path, &text).unwrap();
        assert_eq!(read_column(&path, "x").unwrap(), vec![1.5, 2.0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn plain_fields_are_not_quoted() {
        assert_eq!(field("cppo"), "cppo");
        assert_eq!(field("a,b"), "\"a,b\"");
        assert_eq!(field(""), "");
        assert_eq!(field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(record_line(["1", "", "x"]), "1,,x");
    }

    #[test]
    fn a_missing_column_or_a_bad_number_names_the_file() {
        let dir = std::env::temp_dir().join(format!("cppo-io-csv-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        std::fs::write(&path, "a,b\n1,x\n").unwrap();
        let e = read_column(&path, "c").unwrap_err().to_string();
        assert!(e.contains("t.csv") && e.contains("no column `c`"), "{e}");
        let e = read_column(&path, "b").unwrap_err().to_string();
        assert!(e.contains("row 1: column `b` is not a number"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn truncation_keeps_the_header_and_whole_records() {
        let text = "a,b\n1,\"x\ny\"\n2,z\n3,w\n";
        assert_eq!(truncate_rows(text, 0).unwrap().unwrap(), "a,b\n");
        assert_eq!(
            truncate_rows(text, 1).unwrap().unwrap(),
            "a,b\n1,\"x\ny\"\n"
        );
        assert_eq!(truncate_rows(text, 3).unwrap().unwrap(), text);
        assert_eq!(truncate_rows(text, 4).unwrap(), None);
        assert_eq!(count_rows(text).unwrap(), 3);
    }
}
