//! A continuation's rows come out in lane order (the parameter's order)
//! within each direction, although its parallel runs reach the values
//! interleaved; the rows are the walk's own, only reordered.

use common::binary::run_ok;

mod common;

/// (direction, lane, f) of every row of a CSV with those columns.
fn rows(path: &std::path::Path) -> Vec<(String, usize, f64)> {
    let text = std::fs::read_to_string(path).expect("the CSV");
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).expect(name);
    let (d, l, f) = (col("direction"), col("lane"), col("f"));
    lines
        .map(|line| {
            let c: Vec<&str> = line.split(',').collect();
            (
                c[d].to_string(),
                c[l].parse().unwrap(),
                c[f].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn continuation_rows_are_sorted_by_the_parameter_within_each_direction() {
    let d = common::scratch("controws", "both");
    let (summary, samples) = (d.join("s.csv"), d.join("o.csv"));
    for runs in ["1", "3"] {
        run_ok(
            &[
                "bifurcation",
                "--vary",
                "f",
                "0:1:12",
                "--continuation",
                "both",
                "--runs",
                runs,
                "--transient",
                "3",
                "--samples",
                "2",
                "--backend",
                "cpu",
                "--quiet",
                "--summary",
                summary.to_str().unwrap(),
                "--out",
                samples.to_str().unwrap(),
            ],
            &[],
        );
        let s = rows(&summary);
        assert_eq!(s.len(), 24, "12 values, two directions");
        for (k, dir) in ["up", "down"].iter().enumerate() {
            let part = &s[12 * k..12 * (k + 1)];
            assert!(
                part.iter().all(|r| r.0 == *dir),
                "{dir} rows together: {s:?}"
            );
            let lanes: Vec<usize> = part.iter().map(|r| r.1).collect();
            assert_eq!(lanes, (0..12).collect::<Vec<_>>(), "{runs} runs, {dir}");
            assert!(part.windows(2).all(|w| w[0].2 < w[1].2), "f ascending");
        }
        let o = rows(&samples);
        let up: Vec<usize> = o.iter().filter(|r| r.0 == "up").map(|r| r.1).collect();
        assert!(
            up.windows(2).all(|w| w[0] <= w[1]),
            "samples in lane order: {up:?}"
        );
    }
}

#[test]
fn fold_prints_the_mu_k_it_holds_before_alpha_star() {
    let out = run_ok(&["fold", "--vary", "alpha"], &[]);
    let text = String::from_utf8(out.stdout).unwrap();
    let first = text.lines().next().unwrap_or("");
    assert!(
        first.starts_with("mu_k") && first.contains("0.05"),
        "{text}"
    );
    let out = run_ok(&["fold", "--vary", "mu-k"], &[]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("alpha"), "{text}");
}
