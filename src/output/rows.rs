//! Typed rows: a table's columns declared once, each by name and type; each
//! row encoded once, straight into the bytes of its file (CSV text in
//! round-trip precision through the `csv` crate, or float64 values for
//! .npy); and CSV tables read back by column name.

use super::{OutputError, push_f64};
use crate::integrate::Status;
use crate::model::Mode;
use crate::sweep::maps::Direction;
use std::io::Read;
use std::path::{Path, PathBuf};

/// What a column holds, and so how each format writes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnType {
    /// A real number: round-trip precision in CSV, itself in .npy.
    Float,
    /// A count or an index: its digits in CSV, the number in .npy.
    Count,
    /// One of a few names (a [`Coded`] value: a mode, a status, a
    /// direction): the name in CSV, its code in .npy.
    Code,
    /// Free text (a sequence of phases): the text in CSV (quoted where it
    /// holds commas), a number the writer gives in .npy.
    Text,
}

/// A value that CSV writes by name and .npy by number.
pub trait Coded: Copy {
    /// The name in CSV (`slip+`).
    fn name(self) -> &'static str;
    /// The number in .npy.
    fn code(self) -> u32;
}

/// slip+ 0, slip- 1, stick 2: the lane-state flag.
impl Coded for Mode {
    fn name(self) -> &'static str {
        Mode::name(self)
    }
    fn code(self) -> u32 {
        self.as_u32()
    }
}

/// ok 0, lost_contact 1, diverged 2: the lane-state flag.
impl Coded for Status {
    fn name(self) -> &'static str {
        Status::name(self)
    }
    fn code(self) -> u32 {
        self as u32
    }
}

/// up 0, down 1.
impl Coded for Direction {
    fn name(self) -> &'static str {
        Direction::name(self)
    }
    fn code(self) -> u32 {
        match self {
            Direction::Up => 0,
            Direction::Down => 1,
        }
    }
}

/// A column: its header name and what it holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Column {
    /// The name in the CSV header (`stick_fraction`).
    pub name: String,
    /// What every field of the column is.
    pub ty: ColumnType,
}

/// The columns of a table, in order. Declared once, they give the CSV
/// header, the .npy width, and the type each field written is checked
/// against.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Columns(Vec<Column>);

impl Columns {
    /// No columns yet.
    pub fn new() -> Self {
        Columns(Vec::new())
    }

    /// These columns and then `name` holding `ty`.
    pub fn with(mut self, name: impl Into<String>, ty: ColumnType) -> Self {
        self.0.push(Column {
            name: name.into(),
            ty,
        });
        self
    }

    /// These columns, then `more` (name, type) in order.
    pub fn with_all(self, more: &[(&str, ColumnType)]) -> Self {
        more.iter().fold(self, |c, &(name, ty)| c.with(name, ty))
    }

    /// How many columns.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The column names, in order.
    pub fn names(&self) -> Vec<String> {
        self.0.iter().map(|c| c.name.clone()).collect()
    }

    /// The place of the column named `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.0.iter().position(|c| c.name == name)
    }

    /// The header line of a CSV file of these columns.
    pub fn csv_header(&self) -> Vec<u8> {
        let mut w = csv_writer();
        w.write_record(self.0.iter().map(|c| c.name.as_bytes()))
            .expect("a CSV writer into memory does not fail");
        w.into_inner()
            .expect("a CSV writer into memory does not fail")
    }
}

/// How a file holds its rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// CSV text: a header line, then one line per row.
    Csv,
    /// A float64 matrix, one row per row (NumPy's .npy).
    Npy,
}

impl Format {
    /// The format a path asks for by its extension: `.npy` (any case), else CSV.
    pub fn of(path: &Path) -> Format {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("npy"))
        {
            Format::Npy
        } else {
            Format::Csv
        }
    }
}

/// A CSV writer into memory: `\n` line ends, quotes only where needed
/// (never in sdsweep's own fields); widths are [`RowEncoder`]'s to check.
fn csv_writer() -> csv::Writer<Vec<u8>> {
    csv::WriterBuilder::new()
        .flexible(true)
        .from_writer(Vec::new())
}

/// Where encoded rows collect.
enum Encoded {
    /// Boxed: the writer holds its buffer state inline.
    Csv(Box<csv::Writer<Vec<u8>>>),
    Npy(Vec<u8>),
}

/// Rows of a table encoded in one [`Format`] as they are written, field by
/// field in column order, each field checked against its column's type;
/// the bytes are taken whenever wanted (a chunk's rows). CSV holds floats
/// in round-trip precision (Rust's shortest exact form) and [`Coded`]
/// values by name; .npy holds float64 (a count as itself, a coded value by
/// its code, an empty field NaN).
pub struct RowEncoder {
    columns: Columns,
    out: Encoded,
    /// The column of the next field.
    field: usize,
    /// Where a CSV float is formatted.
    scratch: String,
}

impl RowEncoder {
    /// No rows yet, of `columns`, encoded as `format`.
    pub fn new(columns: Columns, format: Format) -> Self {
        let out = match format {
            Format::Csv => Encoded::Csv(Box::new(csv_writer())),
            Format::Npy => Encoded::Npy(Vec::new()),
        };
        RowEncoder {
            columns,
            out,
            field: 0,
            scratch: String::new(),
        }
    }

    /// The columns.
    pub fn columns(&self) -> &Columns {
        &self.columns
    }

    /// Moves to the next field, which must be of type `ty` (`None`: any).
    fn next(&mut self, ty: Option<ColumnType>) {
        let col = self.columns.0.get(self.field);
        assert!(
            col.is_some_and(|c| ty.is_none_or(|t| t == c.ty)),
            "field {} written as {ty:?}; the columns are {:?}",
            self.field,
            self.columns
        );
        self.field += 1;
    }

    fn csv_field(w: &mut csv::Writer<Vec<u8>>, field: &[u8]) {
        w.write_field(field)
            .expect("a CSV writer into memory does not fail");
    }

    /// A float field.
    pub fn float(&mut self, v: f64) {
        self.next(Some(ColumnType::Float));
        match &mut self.out {
            Encoded::Csv(w) => {
                self.scratch.clear();
                push_f64(&mut self.scratch, v);
                Self::csv_field(w, self.scratch.as_bytes());
            }
            // One NaN, the one CSV's `NaN` reads back as.
            Encoded::Npy(b) => {
                let v = if v.is_nan() { f64::NAN } else { v };
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
    }

    /// A count or index field.
    pub fn count(&mut self, n: u64) {
        self.next(Some(ColumnType::Count));
        match &mut self.out {
            Encoded::Csv(w) => {
                use std::fmt::Write as _;
                self.scratch.clear();
                let _ = write!(self.scratch, "{n}");
                Self::csv_field(w, self.scratch.as_bytes());
            }
            Encoded::Npy(b) => b.extend_from_slice(&(n as f64).to_le_bytes()),
        }
    }

    /// A coded field: its name, or its code.
    pub fn code(&mut self, v: impl Coded) {
        self.next(Some(ColumnType::Code));
        match &mut self.out {
            Encoded::Csv(w) => Self::csv_field(w, v.name().as_bytes()),
            Encoded::Npy(b) => b.extend_from_slice(&f64::from(v.code()).to_le_bytes()),
        }
    }

    /// A text field: the text in CSV, `code` in .npy.
    pub fn text(&mut self, text: &str, code: f64) {
        self.next(Some(ColumnType::Text));
        match &mut self.out {
            Encoded::Csv(w) => Self::csv_field(w, text.as_bytes()),
            Encoded::Npy(b) => b.extend_from_slice(&code.to_le_bytes()),
        }
    }

    /// An empty field (no number: CSV leaves it empty, .npy holds NaN).
    pub fn empty(&mut self) {
        self.next(None);
        match &mut self.out {
            Encoded::Csv(w) => Self::csv_field(w, b""),
            Encoded::Npy(b) => b.extend_from_slice(&f64::NAN.to_le_bytes()),
        }
    }

    /// Ends a row; every column must have had its field.
    pub fn end_row(&mut self) {
        assert_eq!(
            self.field,
            self.columns.len(),
            "a row of {} fields; the columns are {:?}",
            self.field,
            self.columns
        );
        self.field = 0;
        if let Encoded::Csv(w) = &mut self.out {
            w.write_record(None::<&[u8]>)
                .expect("a CSV writer into memory does not fail");
        }
    }

    /// The bytes of the rows written since the last take (whole rows).
    pub fn take(&mut self) -> Vec<u8> {
        assert_eq!(self.field, 0, "rows are taken whole");
        match &mut self.out {
            Encoded::Csv(w) => std::mem::replace(w, Box::new(csv_writer()))
                .into_inner()
                .expect("a CSV writer into memory does not fail"),
            Encoded::Npy(b) => std::mem::take(b),
        }
    }
}

/// A CSV table read back row by row (a sweep's file may be far larger than
/// memory), its columns found by their header names.
pub struct CsvRows<R: Read> {
    source: PathBuf,
    names: Vec<String>,
    reader: csv::Reader<R>,
}

impl CsvRows<std::fs::File> {
    /// Opens the CSV file `path` and reads its header.
    pub fn open(path: &Path) -> Result<Self, OutputError> {
        let file = std::fs::File::open(path).map_err(|e| OutputError::Read {
            path: path.to_path_buf(),
            source: e.into(),
        })?;
        Self::from_reader(file, path)
    }
}

impl<R: Read> CsvRows<R> {
    /// Reads the header of the CSV text `reader` gives; `source` names it
    /// in messages.
    pub fn from_reader(reader: R, source: &Path) -> Result<Self, OutputError> {
        let mut reader = csv::ReaderBuilder::new()
            .flexible(true)
            .buffer_capacity(1 << 20)
            .from_reader(reader);
        let names = reader
            .headers()
            .map_err(|e| OutputError::Read {
                path: source.to_path_buf(),
                source: e,
            })?
            .iter()
            .map(str::to_string)
            .collect();
        Ok(CsvRows {
            source: source.to_path_buf(),
            names,
            reader,
        })
    }

    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The place of the column named `name`, if there is one.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The place of the column named `name`; an error naming the file and
    /// its columns when it has none.
    pub fn column(&self, name: &str) -> Result<usize, OutputError> {
        self.find(name).ok_or_else(|| OutputError::MissingColumn {
            column: name.to_string(),
            path: self.source.clone(),
            columns: self.names.join(", "),
        })
    }

    /// The rows after the header, in order (blank lines are not rows).
    pub fn rows(self) -> impl Iterator<Item = Result<Row, OutputError>> {
        let source = self.source;
        self.reader.into_records().map(move |r| {
            r.map(Row).map_err(|e| OutputError::Read {
                path: source.clone(),
                source: e,
            })
        })
    }
}

/// One row of a [`CsvRows`] table.
pub struct Row(csv::StringRecord);

impl Row {
    /// The field in column `col`.
    pub fn get(&self, col: usize) -> Option<&str> {
        self.0.get(col)
    }

    /// The field in column `col` as a number; `None` when it is missing,
    /// empty or not a number.
    pub fn number(&self, col: usize) -> Option<f64> {
        self.get(col)?.parse().ok()
    }

    /// How many fields the row has.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether the row has no fields.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The row as a line of comma-separated fields (for messages).
    pub fn line(&self) -> String {
        self.0.iter().collect::<Vec<_>>().join(",")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn columns() -> Columns {
        Columns::new()
            .with("f", ColumnType::Float)
            .with("lane", ColumnType::Count)
            .with("mode", ColumnType::Code)
            .with("lyapunov", ColumnType::Float)
    }

    fn rows(format: Format) -> Vec<u8> {
        let mut e = RowEncoder::new(columns(), format);
        e.float(0.1);
        e.count(7);
        e.code(Mode::SlipMinus);
        e.empty();
        e.end_row();
        e.float(-0.0);
        e.count(8);
        e.code(Mode::Stick);
        e.float(1e-300);
        e.end_row();
        e.take()
    }

    #[test]
    fn csv_rows_are_round_trip_text_with_names() {
        assert_eq!(columns().csv_header(), b"f,lane,mode,lyapunov\n");
        let text = String::from_utf8(rows(Format::Csv)).unwrap();
        assert_eq!(text, "0.1,7,slip-,\n-0.0,8,stick,1e-300\n");
    }

    #[test]
    fn npy_rows_are_float64_with_codes_and_nan_for_empty() {
        let b = rows(Format::Npy);
        let v: Vec<f64> = b
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(v.len(), 8);
        assert_eq!(&v[..3], &[0.1, 7.0, 1.0]);
        assert!(v[3].is_nan());
        assert_eq!(v[4].to_bits(), (-0.0f64).to_bits());
        assert_eq!(&v[5..], &[8.0, 2.0, 1e-300]);
    }

    #[test]
    fn codes_are_the_numbers_npy_files_have_always_held() {
        for (m, c) in [(Mode::SlipPlus, 0), (Mode::SlipMinus, 1), (Mode::Stick, 2)] {
            assert_eq!(Coded::code(m), c);
        }
        for (s, c) in [
            (Status::Ok, 0),
            (Status::LostContact, 1),
            (Status::Diverged, 2),
        ] {
            assert_eq!(Coded::code(s), c);
        }
        assert_eq!(Coded::code(Direction::Up), 0);
        assert_eq!(Coded::code(Direction::Down), 1);
    }

    #[test]
    #[should_panic(expected = "written as Some(Float)")]
    fn a_field_of_the_wrong_type_is_refused() {
        let mut e = RowEncoder::new(columns(), Format::Csv);
        e.float(0.1);
        e.float(7.0);
    }

    #[test]
    fn columns_are_found_by_name_or_named_as_missing() {
        let text = "f,lane,period\n0.5,3,2\n\n0.6,4,\n";
        let t = CsvRows::from_reader(text.as_bytes(), Path::new("s.csv")).unwrap();
        let (lane, period) = (t.column("lane").unwrap(), t.column("period").unwrap());
        let err = t.column("lyapunov").unwrap_err().to_string();
        assert_eq!(
            err,
            "column 'lyapunov' missing in s.csv; columns are f, lane, period"
        );
        let rows: Vec<Row> = t.rows().collect::<Result<_, _>>().unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[1].number(lane), Some(4.0));
        assert_eq!(rows[1].number(period), None);
        assert_eq!(rows[0].line(), "0.5,3,2");
    }
}
