//! Printing analytic results as a table, CSV or JSON from one serde value,
//! so that every format shows the same numbers the library computed.

use serde::Serialize;
use serde_json::Value;

/// How a subcommand prints values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Aligned columns for people.
    Table,
    /// Comma-separated, header first.
    Csv,
    /// One JSON object (or array of objects).
    Json,
}

/// Renders `value`: an object prints as `key value` rows (nested objects
/// flattened to `outer.inner`), an array of objects as a table with one row
/// per element.
pub fn render<T: Serialize>(value: &T, format: Format) -> Result<String, serde_json::Error> {
    let v = serde_json::to_value(value)?;
    if format == Format::Json {
        let mut s = serde_json::to_string_pretty(&v)?;
        s.push('\n');
        return Ok(s);
    }
    let rows: Vec<Vec<(String, String)>> = match &v {
        Value::Array(items) => items.iter().map(flatten).collect(),
        other => vec![flatten(other)],
    };
    let keyed_object = !matches!(v, Value::Array(_));
    Ok(match (format, keyed_object) {
        (Format::Csv, _) => csv_table(&rows),
        (_, true) => key_value(&rows[0]),
        (_, false) => aligned_table(&rows),
    })
}

fn flatten(v: &Value) -> Vec<(String, String)> {
    let mut out = Vec::new();
    flatten_into(String::new(), v, &mut out);
    out
}

fn flatten_into(prefix: String, v: &Value, out: &mut Vec<(String, String)>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                flatten_into(join(k), x, out);
            }
        }
        Value::Array(a) if a.iter().all(|x| !x.is_object()) => {
            let parts: Vec<String> = a.iter().map(scalar).collect();
            out.push((prefix, parts.join(" ")));
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                flatten_into(join(&i.to_string()), x, out);
            }
        }
        other => out.push((prefix, scalar(other))),
    }
}

fn scalar(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        Value::Array(a) => format!("({})", a.iter().map(scalar).collect::<Vec<_>>().join(" ")),
        other => other.to_string(),
    }
}

fn key_value(row: &[(String, String)]) -> String {
    let w = row.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
    row.iter().map(|(k, v)| format!("{k:<w$}  {v}\n")).collect()
}

fn csv_table(rows: &[Vec<(String, String)>]) -> String {
    let Some(first) = rows.first() else {
        return String::new();
    };
    let quote = |s: &str| {
        if s.contains([',', '"', '\n']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_string()
        }
    };
    let mut out = first
        .iter()
        .map(|(k, _)| quote(k))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for r in rows {
        out.push_str(
            &r.iter()
                .map(|(_, v)| quote(v))
                .collect::<Vec<_>>()
                .join(","),
        );
        out.push('\n');
    }
    out
}

fn aligned_table(rows: &[Vec<(String, String)>]) -> String {
    let Some(first) = rows.first() else {
        return String::new();
    };
    let widths: Vec<usize> = first
        .iter()
        .enumerate()
        .map(|(i, (k, _))| {
            rows.iter()
                .filter_map(|r| r.get(i).map(|(_, v)| v.len()))
                .max()
                .unwrap_or(0)
                .max(k.len())
        })
        .collect();
    let line = |cells: Vec<&str>| {
        let mut s = cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect::<Vec<_>>()
            .join("  ");
        s.truncate(s.trim_end().len());
        s.push('\n');
        s
    };
    let mut out = line(first.iter().map(|(k, _)| k.as_str()).collect());
    for r in rows {
        out.push_str(&line(r.iter().map(|(_, v)| v.as_str()).collect()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Rec {
        alpha_star: f64,
        inner: Inner,
    }
    #[derive(Serialize)]
    struct Inner {
        x: f64,
    }

    #[test]
    fn objects_flatten_and_keep_full_precision() {
        let r = Rec {
            alpha_star: 0.1 + 0.2,
            inner: Inner { x: 1.0 },
        };
        let t = render(&r, Format::Table).unwrap();
        assert!(t.contains("alpha_star  0.30000000000000004"), "{t}");
        assert!(t.contains("inner.x"), "{t}");
        let c = render(&r, Format::Csv).unwrap();
        assert_eq!(c, "alpha_star,inner.x\n0.30000000000000004,1.0\n");
    }
}
