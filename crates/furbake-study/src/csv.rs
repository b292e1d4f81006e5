//! The study's CSV files: one writer for every table (a header and rows of the same width, by
//! construction), and the reader the tests and the quoted figures (`crate::quoted`) use to
//! read them back. RFC 4180 quoting: a field with a comma, a quote or a line break is quoted,
//! quotes doubled.

use std::path::Path;

use anyhow::Context;

/// A row type of a CSV: its column names and, for one row, its fields in the same order.
pub trait Record {
    const COLUMNS: &'static [&'static str];
    fn fields(&self) -> Vec<String>;
}

/// Each row of table `$t` as a `$ty`, every listed field parsed ([`Table::get`]) from the
/// column of its name, or of the name after `:`; the fields after `;` are expressions of the
/// row index `r`. One way of reading a table back, for every row type.
macro_rules! rows_of {
    ($t:expr, $ty:ident { $($field:ident $(: $col:literal)?),* $(,)? } $(; |$r:ident| { $($more:tt)* })?) => {{
        let t: &$crate::csv::Table = $t;
        (0..t.rows.len())
            .map(|r| {
                $(let $r = r;)?
                Ok($ty {
                    $($field: t.get(r, $crate::csv::rows_of!(@column $field $($col)?))?,)*
                    $($($more)*)?
                })
            })
            .collect::<anyhow::Result<Vec<$ty>>>()
    }};
    (@column $field:ident $col:literal) => {
        $col
    };
    (@column $field:ident) => {
        stringify!($field)
    };
}
pub(crate) use rows_of;

/// A parsed (or to-be-written) CSV: a header and rows of the header's width.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// The table of `rows`. Panics if a row's fields do not match the columns: a bug in that
    /// `Record` impl, caught by any test that writes the table.
    pub fn of<R: Record>(rows: &[R]) -> Table {
        let rows: Vec<Vec<String>> = rows.iter().map(Record::fields).collect();
        for r in &rows {
            assert_eq!(
                r.len(),
                R::COLUMNS.len(),
                "{}: a row of {} fields under {} columns",
                std::any::type_name::<R>(),
                r.len(),
                R::COLUMNS.len()
            );
        }
        Table {
            columns: R::COLUMNS.iter().map(|c| c.to_string()).collect(),
            rows,
        }
    }

    pub fn to_csv(&self) -> String {
        let line = |fields: &[String]| {
            let mut s = fields
                .iter()
                .map(|f| quote(f))
                .collect::<Vec<_>>()
                .join(",");
            s.push('\n');
            s
        };
        let mut out = line(&self.columns);
        for r in &self.rows {
            out += &line(r);
        }
        out
    }

    pub fn parse(text: &str) -> anyhow::Result<Table> {
        let mut records = parse_records(text)?.into_iter();
        let columns = records.next().context("empty CSV: no header")?;
        let rows: Vec<Vec<String>> = records.collect();
        for (i, r) in rows.iter().enumerate() {
            anyhow::ensure!(
                r.len() == columns.len(),
                "row {} has {} fields under a header of {} columns",
                i + 1,
                r.len(),
                columns.len()
            );
        }
        Ok(Table { columns, rows })
    }

    pub fn read(path: &Path) -> anyhow::Result<Table> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Table::parse(&text).with_context(|| format!("parsing {}", path.display()))
    }

    /// The index of column `name`.
    pub fn column(&self, name: &str) -> anyhow::Result<usize> {
        self.columns
            .iter()
            .position(|c| c == name)
            .with_context(|| format!("no column `{name}` in {:?}", self.columns))
    }

    /// Row `r`'s field in column `name`, parsed.
    pub fn get<T: std::str::FromStr>(&self, r: usize, name: &str) -> anyhow::Result<T>
    where
        T::Err: std::fmt::Display,
    {
        let c = self.column(name)?;
        let s = &self.rows[r][c];
        s.parse()
            .map_err(|e| anyhow::anyhow!("column `{name}`, row {}: `{s}`: {e}", r + 1))
    }
}

fn quote(field: &str) -> String {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_string()
    }
}

fn parse_records(text: &str) -> anyhow::Result<Vec<Vec<String>>> {
    let mut records = Vec::new();
    let mut record = Vec::new();
    let mut field = String::new();
    let mut chars = text.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                '"' => quoted = false,
                _ => field.push(c),
            }
            continue;
        }
        match c {
            '"' if field.is_empty() => quoted = true,
            ',' => record.push(std::mem::take(&mut field)),
            '\r' => {}
            '\n' => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
            }
            _ => field.push(c),
        }
    }
    anyhow::ensure!(!quoted, "a quoted field is not closed");
    if !field.is_empty() || !record.is_empty() {
        record.push(field);
        records.push(record);
    }
    Ok(records)
}

/// Writes `table` as `path`, recording it in `written`.
pub fn write(
    path: &Path,
    table: &Table,
    written: &mut Vec<std::path::PathBuf>,
) -> anyhow::Result<()> {
    std::fs::write(path, table.to_csv()).with_context(|| format!("writing {}", path.display()))?;
    written.push(path.to_path_buf());
    Ok(())
}

/// An optional value as a CSV field: empty when absent.
pub fn opt<T>(v: Option<T>, f: impl FnOnce(T) -> String) -> String {
    v.map_or(String::new(), f)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Two(&'static str, f32);
    impl Record for Two {
        const COLUMNS: &'static [&'static str] = &["name", "value"];
        fn fields(&self) -> Vec<String> {
            vec![self.0.into(), format!("{:.2}", self.1)]
        }
    }

    #[test]
    fn quoted_fields_survive_a_round_trip() {
        let t = Table::of(&[Two("plain", 1.0), Two("a, \"b\"", 2.5)]);
        let text = t.to_csv();
        assert_eq!(text, "name,value\nplain,1.00\n\"a, \"\"b\"\"\",2.50\n");
        let back = Table::parse(&text).unwrap();
        assert_eq!(back, t);
        assert_eq!(back.get::<f32>(1, "value").unwrap(), 2.5);
    }

    #[test]
    fn a_row_narrower_than_the_header_is_refused() {
        let e = Table::parse("a,b,c\n1,2\n").unwrap_err();
        assert!(
            e.to_string().contains("2 fields under a header of 3"),
            "{e}"
        );
    }

    #[test]
    #[should_panic(expected = "1 fields under 2 columns")]
    fn a_record_that_drops_a_field_is_caught() {
        struct Bad;
        impl Record for Bad {
            const COLUMNS: &'static [&'static str] = &["a", "b"];
            fn fields(&self) -> Vec<String> {
                vec!["1".into()]
            }
        }
        Table::of(&[Bad]);
    }
}
