//! Ground-motion record input (MODEL.md §4 step 1).
//!
//! Two formats are read, chosen by content:
//! - **PEER `.AT2`**: four header lines; line 4 holds `NPTS=…, DT=… SEC`; then the values, in g,
//!   whitespace-separated with Fortran exponents. The NGA-West2, older PEER and hand-edited
//!   variants of line 4 in `../shared/ground_motions` (spaces around `=` and `,`, trailing filter
//!   text) are all accepted.
//! - **Column text** (CSV or whitespace): two columns (time in s, acceleration in m/s²) or one
//!   column (acceleration in m/s², with the time step given by the caller).
//!
//! The parser is written by hand (no regex crate) and never panics: every problem is a
//! [`RecordError`] naming the file and, where it applies, the 1-based line. Sizes are capped by
//! [`MAX_FILE_BYTES`] and [`MAX_SAMPLES`] so that a wrong path (a device, a huge log) cannot
//! exhaust memory.

use std::fmt;
use std::io::Read;
use std::path::Path;

/// A uniformly sampled acceleration record, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Time step, s.
    pub dt: f64,
    /// Acceleration samples, m/s²; sample `k` is at time `k·dt`.
    pub accel: Vec<f64>,
    /// The path the record was read from (as given), or a "built-in …" description.
    pub name: String,
}

impl Record {
    /// Length of the record, `accel.len()·dt`, s.
    pub fn duration(&self) -> f64 {
        self.accel.len() as f64 * self.dt
    }

    /// Peak ground acceleration, max |a|, m/s² (0 for an empty record).
    pub fn pga(&self) -> f64 {
        self.accel.iter().fold(0.0, |m, a| m.max(a.abs()))
    }
}

/// Standard gravity used to convert records given in g (the exact CGPM value), m/s².
pub const G: f64 = 9.80665;

/// Largest file accepted, bytes. The size is checked from the metadata before reading, and the
/// read itself is capped too (a device or a growing file can report a wrong size).
pub const MAX_FILE_BYTES: u64 = 256 * 1024 * 1024;

/// Largest number of samples accepted (2²⁴ ≈ 16.8 M, e.g. 46 h at 0.01 s). An AT2 header's NPTS is
/// checked against it before anything is allocated.
pub const MAX_SAMPLES: usize = 1 << 24;

/// Why a record could not be read.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordError {
    /// The file (path as given, or the name passed to a `parse_*` function).
    pub file: String,
    /// 1-based line the problem is on, when it is on one line.
    pub line: Option<usize>,
    /// What is wrong, in words.
    pub message: String,
}

impl RecordError {
    fn new(file: &str, line: Option<usize>, message: impl Into<String>) -> Self {
        RecordError {
            file: file.to_string(),
            line,
            message: message.into(),
        }
    }
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: {}", self.file, line, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for RecordError {}

/// Reads a record file. The format is chosen by content: PEER `.AT2` if the extension is `.AT2`
/// (any case) or if line 4 looks like an `NPTS=…, DT=…` header; otherwise column text (see
/// [`parse_columns`]). `dt` is needed for one-column files; for two-column files it must be
/// `None` or agree with the file's spacing; for AT2 files it is ignored (the header is
/// authoritative).
pub fn read_record(path: &Path, dt: Option<f64>) -> Result<Record, RecordError> {
    let name = path.display().to_string();
    let err = |message: String| RecordError::new(&name, None, message);
    let meta = std::fs::metadata(path).map_err(|e| err(format!("cannot read the file: {e}")))?;
    if meta.is_dir() {
        return Err(err("is a directory, not a record file".into()));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(err(format!(
            "file is {} bytes, more than the limit of {MAX_FILE_BYTES} bytes",
            meta.len()
        )));
    }
    // Sized from the length checked above, so that reading does not grow the buffer by doubling
    // (to up to twice the file size, the largest transient of reading a long record).
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| err(format!("cannot read the file: {e}")))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(err(format!(
            "file is more than the limit of {MAX_FILE_BYTES} bytes"
        )));
    }
    parse_record(&bytes, &name, dt)
}

/// Parses the content of a record file named `name`, as [`read_record`] does once it has read
/// the file: `name` appears in errors, and its extension takes part in choosing the format.
/// Separate from the file reading so that the whole parser can be tested (and fuzzed) in memory.
pub fn parse_record(bytes: &[u8], name: &str, dt: Option<f64>) -> Result<Record, RecordError> {
    // Header lines may hold Latin-1 station names; a replacement character there is harmless,
    // and in the data it shows up as a quoted non-numeric token.
    // `from_utf8` first: its ASCII fast path is ~10× quicker than the lossy decoder's, and
    // records are ASCII (or are decoded lossily below).
    let text = match std::str::from_utf8(bytes) {
        Ok(text) => std::borrow::Cow::Borrowed(text),
        Err(_) => String::from_utf8_lossy(bytes),
    };
    let is_at2_ext = Path::new(name)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("at2"));
    if is_at2_ext || text.lines().nth(3).is_some_and(looks_like_at2_header) {
        parse_at2(&text, name)
    } else {
        parse_columns(&text, name, dt)
    }
}

/// Parses the text of a PEER `.AT2` file: 4 header lines (line 4: `NPTS=…, DT=… SEC…`), then
/// exactly NPTS values in g, returned in m/s² (× [`G`]).
pub fn parse_at2(text: &str, name: &str) -> Result<Record, RecordError> {
    let text = strip_bom(text);
    if text.trim().is_empty() {
        return Err(RecordError::new(name, None, "file is empty"));
    }
    let Some(header) = text.lines().nth(3) else {
        let n = text.lines().count();
        return Err(RecordError::new(
            name,
            None,
            format!(
                "missing AT2 header: the NPTS/DT header is line 4, but the file has only {n} lines"
            ),
        ));
    };
    let (npts, dt) = parse_at2_header(header).map_err(|m| RecordError::new(name, Some(4), m))?;

    // Each value takes at least 2 bytes, so a lying NPTS cannot make us reserve much more than the file.
    let mut accel = Vec::with_capacity(npts.min(text.len() / 2));
    let mut count = 0usize;
    let mut first_extra_line = None;
    for (i, line) in text.lines().enumerate().skip(4) {
        for token in line.split_ascii_whitespace() {
            let in_g = parse_fortran(token).ok_or_else(|| {
                RecordError::new(name, Some(i + 1), format!("non-numeric value \"{token}\""))
            })?;
            // Checked in m/s²: a value finite in g overflows above f64::MAX / G (found by fuzzing).
            let value = in_g * G;
            if !value.is_finite() {
                return Err(RecordError::new(
                    name,
                    Some(i + 1),
                    format!("non-finite value \"{token}\""),
                ));
            }
            // Keep counting past NPTS (without storing) so the error can give the real count.
            if count < npts {
                accel.push(value);
            } else if first_extra_line.is_none() {
                first_extra_line = Some(i + 1);
            }
            count += 1;
        }
    }
    if count != npts {
        return Err(RecordError::new(
            name,
            first_extra_line,
            format!(
                "count mismatch: the header says NPTS = {npts} but the file has {count} values"
            ),
        ));
    }
    Ok(Record {
        dt,
        accel,
        name: name.to_string(),
    })
}

/// Parses column text: two columns (time s, acceleration m/s²) or one column (acceleration m/s²,
/// needs `dt`). Fields are separated by commas, semicolons, tabs or spaces (decimal point only).
/// Lines starting with `#` or `%`, blank lines, and one non-numeric header line before the data
/// are skipped. Two-column times must increase strictly and uniformly (each step within 1e-6
/// relative of the mean step, which becomes `dt`); the first time is taken as the record start.
pub fn parse_columns(text: &str, name: &str, dt: Option<f64>) -> Result<Record, RecordError> {
    let err = |line: Option<usize>, message: String| RecordError::new(name, line, message);
    if let Some(d) = dt {
        if !(d > 0.0 && d.is_finite()) {
            return Err(err(
                None,
                format!("the given dt = {d} is not a positive finite time step"),
            ));
        }
    }
    let text = strip_bom(text);
    if text.trim().is_empty() {
        return Err(err(None, "file is empty".into()));
    }

    // (line number of the first data line, column count)
    let mut layout: Option<(usize, usize)> = None;
    let mut header_allowed = true;
    let mut times = Vec::new();
    let mut time_lines: Vec<u32> = Vec::new(); // for error messages; a file this size has < 2³² lines
    let mut accel = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let lineno = i + 1;
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') || trimmed.starts_with('%') {
            continue;
        }
        let (values, n) = match numbers(trimmed) {
            Ok(numbers) => numbers,
            // The one optional header line, e.g. "time,accel".
            Err((_, NON_NUMERIC)) if header_allowed => {
                header_allowed = false;
                continue;
            }
            Err((token, what)) => {
                return Err(err(Some(lineno), format!("{what} value \"{token}\"")));
            }
        };
        header_allowed = false;
        let (first_line, ncols) = *layout.get_or_insert((lineno, n));
        if n != ncols {
            return Err(err(
                Some(lineno),
                format!(
                    "mixed column counts: this line has {n} columns, line {first_line} has {ncols}"
                ),
            ));
        }
        if !(1..=2).contains(&ncols) {
            return Err(err(
                Some(lineno),
                format!("expected 1 or 2 columns, found {ncols}"),
            ));
        }
        if accel.len() >= MAX_SAMPLES {
            return Err(err(
                Some(lineno),
                format!("too many samples: more than the limit of {MAX_SAMPLES}"),
            ));
        }
        if ncols == 2 {
            let t = values[0];
            if let Some(&prev) = times.last() {
                if t <= prev {
                    let what = if t == prev { "duplicate" } else { "decreasing" };
                    return Err(err(
                        Some(lineno),
                        format!("{what} time: {t} s follows {prev} s; time must increase strictly"),
                    ));
                }
            }
            times.push(t);
            time_lines.push(lineno as u32);
        }
        accel.push(values[ncols - 1]);
    }

    if accel.len() < 2 {
        return Err(err(
            None,
            format!("fewer than 2 samples (found {})", accel.len()),
        ));
    }
    let dt = if times.is_empty() {
        dt.ok_or_else(|| err(None, "one-column file needs a time step: give dt".into()))?
    } else {
        uniform_step(&times, dt).map_err(|(k, m)| err(k.map(|k| time_lines[k] as usize), m))?
    };
    Ok(Record {
        dt,
        accel,
        name: name.to_string(),
    })
}

const NON_NUMERIC: &str = "non-numeric";

/// The numbers on a column-text line: the first two, and how many there are. Otherwise the
/// first bad token and what is wrong with it. Allocation-free, since it runs once per sample.
fn numbers(line: &str) -> Result<([f64; 2], usize), (&str, &'static str)> {
    let mut values = [0.0; 2];
    let mut n = 0;
    let fields = line.split(|c: char| c == ',' || c == ';' || c.is_whitespace());
    for field in fields.filter(|f| !f.is_empty()) {
        let v: f64 = field.parse().map_err(|_| (field, NON_NUMERIC))?;
        if !v.is_finite() {
            return Err((field, "non-finite"));
        }
        if n < 2 {
            values[n] = v;
        }
        n += 1;
    }
    Ok((values, n))
}

/// Mean step of strictly increasing times (at least 2), checked to be uniform (1e-6 relative)
/// and to agree with a given `dt`. On a bad spacing the error carries the index of the sample
/// ending the step farthest from the mean (a single gap is reported where it is).
fn uniform_step(times: &[f64], given: Option<f64>) -> Result<f64, (Option<usize>, String)> {
    const TOL: f64 = 1e-6;
    let n = times.len();
    let mean = (times[n - 1] - times[0]) / (n - 1) as f64;
    // Finite times can span more than f64::MAX (-1e308 … 1e308); every check below would pass
    // on the NaN deviations and the step would be infinite.
    if !mean.is_finite() {
        let (first, last) = (times[0], times[n - 1]);
        return Err((
            None,
            format!("time span {first} s to {last} s is out of range"),
        ));
    }
    let deviation = |k: usize| (times[k] - times[k - 1] - mean).abs();
    let worst = (1..n)
        .max_by(|&i, &j| deviation(i).total_cmp(&deviation(j)))
        .unwrap_or(1);
    if deviation(worst) > TOL * mean {
        let step = times[worst] - times[worst - 1];
        return Err((
            Some(worst),
            format!("non-uniform time spacing: step {step} s differs from the mean step {mean} s"),
        ));
    }
    if let Some(d) = given {
        if (d - mean).abs() > TOL * mean {
            return Err((
                None,
                format!("the given dt = {d} s disagrees with the file's time step {mean} s"),
            ));
        }
    }
    Ok(mean)
}

/// True if the line has both an `NPTS =` and a `DT =` key, i.e. it is meant as an AT2 header
/// (whether or not its values are valid).
fn looks_like_at2_header(line: &str) -> bool {
    value_after_key(line, "NPTS").is_some() && value_after_key(line, "DT").is_some()
}

/// Parses AT2 header line 4, e.g. `NPTS=   5435, DT=   .0100 SEC,   0 POLE @ …`.
fn parse_at2_header(line: &str) -> Result<(usize, f64), String> {
    let missing = |key| {
        format!(
            "missing or garbled AT2 header: no \"{key}=\" in line 4 (\"{}\")",
            line.trim()
        )
    };
    let npts_text = value_after_key(line, "NPTS").ok_or_else(|| missing("NPTS"))?;
    let dt_text = value_after_key(line, "DT").ok_or_else(|| missing("DT"))?;
    let npts: u64 = npts_text
        .parse()
        .map_err(|_| format!("NPTS value \"{npts_text}\" is not a non-negative integer"))?;
    let dt = parse_fortran(dt_text)
        .filter(|d| *d > 0.0 && d.is_finite())
        .ok_or_else(|| format!("DT value \"{dt_text}\" is not a positive finite time step"))?;
    if npts > MAX_SAMPLES as u64 {
        return Err(format!(
            "too many samples: NPTS = {npts} is more than the limit of {MAX_SAMPLES}"
        ));
    }
    if npts < 2 {
        return Err(format!("fewer than 2 samples: NPTS = {npts}"));
    }
    Ok((npts as usize, dt))
}

/// The value token after `KEY =` (case-insensitive, `KEY` a whole word, spaces allowed around
/// `=`); the token ends at a comma or whitespace.
fn value_after_key<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let upper = line.to_ascii_uppercase(); // same byte offsets as `line`
    let mut from = 0;
    while let Some(pos) = upper[from..].find(key) {
        let start = from + pos;
        from = start + key.len();
        let word_start = upper[..start]
            .chars()
            .next_back()
            .is_none_or(|c| !c.is_ascii_alphanumeric());
        let after_eq = upper[from..].trim_start().strip_prefix('=');
        let Some(after_eq) = after_eq.filter(|_| word_start) else {
            continue;
        };
        let offset = line.len() - after_eq.len();
        let value = line[offset..].trim_start();
        let end = value
            .find(|c: char| c == ',' || c.is_whitespace())
            .unwrap_or(value.len());
        return Some(&value[..end]).filter(|v| !v.is_empty());
    }
    None
}

/// Parses a Fortran-style real: Rust's syntax plus `D`/`d` exponents and the letterless
/// exponent form (`.123-04` = 0.123e-4). Returns `None` if the token is not a number.
fn parse_fortran(token: &str) -> Option<f64> {
    if let Ok(v) = token.parse() {
        return Some(v);
    }
    let t = token.replace(['D', 'd'], "E");
    if let Ok(v) = t.parse() {
        return Some(v);
    }
    // Letterless exponent: a sign after the first character that follows a digit or '.'.
    let i = t.rfind(['+', '-']).filter(|&i| i > 0)?;
    if !t[..i].ends_with(|c: char| c.is_ascii_digit() || c == '.') {
        return None;
    }
    format!("{}E{}", &t[..i], &t[i..]).parse().ok()
}

/// Drops a UTF-8 byte-order mark (spreadsheet exports), which would otherwise turn the first
/// value into a non-numeric token.
fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HDR: &str = "SYNTHETIC TEST RECORD IN PEER AT2 LAYOUT\nTest, 1/1/2000, Station, 0\nACCELERATION TIME SERIES IN UNITS OF G\n";

    fn at2(line4: &str, body: &str) -> String {
        format!("{HDR}{line4}\n{body}")
    }

    fn err_at2(text: &str) -> RecordError {
        parse_at2(text, "bad.AT2").expect_err("should fail")
    }

    fn err_cols(text: &str, dt: Option<f64>) -> RecordError {
        parse_columns(text, "bad.csv", dt).expect_err("should fail")
    }

    #[test]
    fn at2_header_variants() {
        for (line4, n, dt) in [
            (
                "NPTS=   3, DT=   .0100 SEC,   0 POLE @    13.90000 HZ,  -5 POLE @      .10000",
                3,
                0.01,
            ),
            ("NPTS =   3 , DT =   .020 SEC ,                   ", 3, 0.02),
            ("NPTS=  3, DT= .01000 SEC", 3, 0.01),
            ("npts=3,dt=5e-3", 3, 0.005),
        ] {
            let r = parse_at2(&at2(line4, "  .1E-01 -.2e+00\n .3D-01\n"), "x.AT2").unwrap();
            assert_eq!(r.accel.len(), n, "{line4}");
            assert_eq!(r.dt, dt, "{line4}");
            assert_eq!(r.accel, vec![0.01 * G, -0.2 * G, 0.03 * G]);
        }
    }

    #[test]
    fn at2_fortran_exponents_crlf_short_last_line() {
        let text = at2(
            "NPTS=   7, DT=   .0050 SEC,",
            "  1.0E+00  -2.5d-01   .5D1\n  .123-04   1.5e0\n  7  -.25+01\n",
        )
        .replace('\n', "\r\n");
        let r = parse_at2(&text, "x.AT2").unwrap();
        let want = [1.0, -0.25, 5.0, 0.123e-4, 1.5, 7.0, -2.5];
        assert_eq!(r.accel.len(), want.len());
        for (a, w) in r.accel.iter().zip(want) {
            assert!((a - w * G).abs() <= 1e-12 * G, "{a} vs {w}");
        }
        assert!((r.duration() - 7.0 * 0.005).abs() < 1e-15);
        assert_eq!(r.pga(), 7.0 * G);
    }

    #[test]
    fn at2_header_errors() {
        let e = err_at2(&at2("ACCELERATION VALUES FOLLOW", "1 2\n"));
        assert_eq!((e.file.as_str(), e.line), ("bad.AT2", Some(4)));
        assert!(e.message.contains("NPTS"), "{e}");
        let e = err_at2(&at2("NPTS= 3", "1 2 3\n"));
        assert!(e.line == Some(4) && e.message.contains("DT"), "{e}");
        let e = err_at2(&at2("NPTS= 3.5, DT= .01 SEC", "1 2 3\n"));
        assert!(
            e.line == Some(4) && e.message.contains("\"3.5\"") && e.message.contains("integer"),
            "{e}"
        );
        for bad in ["0", "-.01", "NaN", "inf", "x"] {
            let e = err_at2(&at2(&format!("NPTS= 3, DT= {bad} SEC"), "1 2 3\n"));
            assert!(
                e.line == Some(4) && e.message.contains("DT") && e.message.contains(bad),
                "{e}"
            );
        }
        let e = err_at2("PEER\nonly two lines\n");
        assert!(e.line.is_none() && e.message.contains("header"), "{e}");
        let e = err_at2("  \n\n");
        assert!(e.message.contains("empty"), "{e}");
    }

    #[test]
    fn at2_count_and_value_errors() {
        let e = err_at2(&at2("NPTS= 4, DT= .01", "1 2\n3\n"));
        assert!(
            e.message.contains("4") && e.message.contains("3 values"),
            "{e}"
        );
        let e = err_at2(&at2("NPTS= 2, DT= .01", "1 2\n3\n"));
        assert_eq!(e.line, Some(6));
        assert!(
            e.message.contains("NPTS = 2") && e.message.contains("3 values"),
            "{e}"
        );
        let e = err_at2(&at2("NPTS= 3, DT= .01", "1 2\n3 x4\n"));
        assert_eq!(e.line, Some(6));
        assert!(
            e.message.contains("non-numeric") && e.message.contains("\"x4\""),
            "{e}"
        );
        let e = err_at2(&at2("NPTS= 3, DT= .01", "1 2\nNaN\n"));
        assert!(e.line == Some(6) && e.message.contains("non-finite"), "{e}");
        let e = err_at2(&at2("NPTS= 3, DT= .01", "1 2\n1e999\n"));
        assert!(e.line == Some(6) && e.message.contains("non-finite"), "{e}");
        // Finite in g, infinite in m/s² (the fuzzer's find).
        let e = err_at2(&at2("NPTS= 3, DT= .01", "1 2\n-.51e308\n"));
        assert!(e.line == Some(6) && e.message.contains("non-finite"), "{e}");
        let e = err_at2(&at2(
            &format!("NPTS= {}, DT= .01", MAX_SAMPLES + 1),
            "1 2\n",
        ));
        assert!(
            e.line == Some(4) && e.message.contains("too many samples"),
            "{e}"
        );
        let e = err_at2(&at2("NPTS= 1, DT= .01", "1\n"));
        assert!(
            e.line == Some(4) && e.message.contains("fewer than 2"),
            "{e}"
        );
    }

    #[test]
    fn columns_two_and_one() {
        let r = parse_columns("time,accel\n0.00,1.0\n0.01,-2\n0.02,3e-1\n", "a.csv", None).unwrap();
        assert_eq!((r.dt, r.accel.clone()), (0.01, vec![1.0, -2.0, 0.3]));
        let r = parse_columns(
            "# c\r\n% c\r\n\r\n1\t0.5\r\n2;0.25\r\n3  0.125\r\n",
            "a.txt",
            Some(1.0),
        )
        .unwrap();
        assert_eq!((r.dt, r.accel), (1.0, vec![0.5, 0.25, 0.125]));
        let r = parse_columns("\u{feff}0.5\n-0.5\n", "a.txt", Some(0.02)).unwrap();
        assert_eq!((r.dt, r.accel), (0.02, vec![0.5, -0.5]));
    }

    #[test]
    fn columns_errors() {
        let e = err_cols("0 1\n0.01 2\n0.01 3\n", None);
        assert!(e.line == Some(3) && e.message.contains("duplicate"), "{e}");
        let e = err_cols("0 1\n0.02 2\n0.01 3\n", None);
        assert!(e.line == Some(3) && e.message.contains("decreasing"), "{e}");
        let e = err_cols("0 1\n0.01 2\n0.03 3\n0.04 3\n", None);
        assert!(
            e.line == Some(3) && e.message.contains("non-uniform"),
            "{e}"
        );
        let e = err_cols("0 1\n0.01 2\n0.02 3\n", Some(0.02));
        assert!(e.message.contains("disagrees"), "{e}");
        let e = err_cols("0 1\n0.01\n", None);
        assert!(
            e.line == Some(2) && e.message.contains("mixed column counts"),
            "{e}"
        );
        let e = err_cols("1 2 3\n4 5 6\n", None);
        assert!(e.line == Some(1) && e.message.contains("3"), "{e}");
        let e = err_cols("1\n2\n", None);
        assert!(e.message.contains("needs a time step"), "{e}");
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = err_cols("1\n2\n", Some(bad));
            assert!(e.message.contains("dt"), "{e}");
        }
        let e = err_cols("t a\n0 1\nx 2\n", None);
        assert!(e.line == Some(3) && e.message.contains("\"x\""), "{e}");
        let e = err_cols("-1e308 1\n1e308 2\n", None);
        assert!(
            e.line.is_none() && e.message.contains("out of range"),
            "{e}"
        );
        let e = err_cols("0 1\n0.01 inf\n", None);
        assert!(e.line == Some(2) && e.message.contains("non-finite"), "{e}");
        let e = err_cols("# only\n0 1\n", None);
        assert!(e.message.contains("fewer than 2 samples (found 1)"), "{e}");
        let e = err_cols("\r\n \n", None);
        assert!(e.message.contains("empty"), "{e}");
    }

    #[test]
    fn key_search_is_word_bounded() {
        assert_eq!(value_after_key("XDT= 1, DT = 2", "DT"), Some("2"));
        assert_eq!(value_after_key("DT 5, DT=7", "DT"), Some("7"));
        assert_eq!(value_after_key("NPTS=, DT=1", "NPTS"), None);
    }

    #[test]
    fn display() {
        let e = RecordError::new("f.csv", Some(3), "bad");
        assert_eq!(e.to_string(), "f.csv:3: bad");
        assert_eq!(
            RecordError::new("f.csv", None, "bad").to_string(),
            "f.csv: bad"
        );
    }
}
