//! The index's verdicts: each a function of the numbers printed beside it
//! and of what the paper claims, written as data, so that a verdict can
//! never say "agrees" next to a number that says otherwise.

use std::fmt;

/// What the paper claims of one settled orbit (Fig. 13-20).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitClaim {
    /// The period; 0 for chaos.
    pub period: u32,
    /// Whether the orbit sticks (stick-slip) or not (pure slip).
    pub sticks: bool,
    /// Whether the slip part crosses x' = v0 (`Some(true)`), stays below
    /// it (`Some(false)`), or the paper does not say (`None`).
    pub crosses: Option<bool>,
}

/// What we measured of one settled orbit, as the index prints it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitMeasured {
    /// The period found; 0 for none up to the search limit.
    pub period: u32,
    /// Time stuck over time sampled.
    pub stick_fraction: f64,
    /// Time with x' > v0 over time sampled.
    pub above_fraction: f64,
    /// The largest Lyapunov exponent, where computed.
    pub lyapunov: Option<f64>,
}

/// A verdict: the claims checked, and each one the numbers contradict.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Verdict {
    /// What was compared (`period, stick, crossing`).
    pub checked: Vec<&'static str>,
    /// Each difference: the claim, and in words with our number.
    pub differences: Vec<(&'static str, String)>,
}

impl Verdict {
    /// Whether every claim checked holds.
    pub fn agrees(&self) -> bool {
        self.differences.is_empty()
    }

    /// `agrees` or `differs: crossing` for a table cell.
    pub fn cell(&self) -> String {
        if self.agrees() {
            "agrees".into()
        } else {
            format!("differs: {}", self.failed().join(", "))
        }
    }

    fn failed(&self) -> Vec<&'static str> {
        self.differences.iter().map(|(c, _)| *c).collect()
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.agrees() {
            write!(f, "agrees with the paper ({})", self.checked.join(", "))
        } else {
            let d: Vec<String> = self
                .differences
                .iter()
                .map(|(c, d)| format!("{c}: {d}"))
                .collect();
            write!(f, "differs from the paper: {}", d.join("; "))
        }
    }
}

/// The paper's claim on one orbit against our numbers: the period (chaos:
/// no period and a positive Lyapunov exponent), stick or pure slip, and
/// crossing x' = v0 (above fraction > 0) where the paper says.
pub fn orbit_verdict(claim: &OrbitClaim, m: &OrbitMeasured) -> Verdict {
    let mut v = Verdict {
        checked: vec!["period", "stick"],
        differences: Vec::new(),
    };
    let name = |p: u32| {
        if p == 0 {
            "no period".to_string()
        } else {
            format!("P{p}")
        }
    };
    match (claim.period, m.period) {
        (0, 0) if m.lyapunov.is_some_and(|l| l > 0.0) => {}
        (0, 0) => v.differences.push((
            "period",
            match m.lyapunov {
                Some(l) => format!(
                    "the paper's chaos against no period found but a Lyapunov exponent of {l:.4}"
                ),
                None => {
                    "the paper's chaos against no period found and no Lyapunov exponent computed"
                        .to_string()
                }
            },
        )),
        (a, b) if a == b => {}
        (a, b) => v.differences.push((
            "period",
            format!(
                "the paper's {} against our {}",
                if a == 0 { "chaos".into() } else { name(a) },
                name(b)
            ),
        )),
    }
    // A fraction that was not measured (NaN) agrees with no claim.
    let sticks = m.stick_fraction > 0.0;
    if !m.stick_fraction.is_finite() || sticks != claim.sticks {
        v.differences.push((
            "stick",
            format!(
                "the paper's orbit {} against our stick fraction {:.5}",
                if claim.sticks {
                    "sticks"
                } else {
                    "never sticks"
                },
                m.stick_fraction
            ),
        ));
    }
    if let Some(crosses) = claim.crosses {
        v.checked.push("crossing");
        if !m.above_fraction.is_finite() || crosses != (m.above_fraction > 0.0) {
            v.differences.push((
                "crossing",
                format!(
                    "the paper's orbit {} x' = v0 against our above fraction {:.5}",
                    if crosses { "crosses" } else { "stays below" },
                    m.above_fraction
                ),
            ));
        }
    }
    v
}

/// Whether the paper's `paper` is our `ours` rounded to `digits` decimals,
/// in words with both numbers.
pub fn rounding_verdict(name: &str, ours: f64, paper: f64, digits: usize) -> String {
    let scale = 10f64.powi(digits as i32);
    let rounded = (ours * scale).round() / scale;
    if (rounded - paper).abs() < 0.5 / scale * 1e-6 {
        format!(
            "the paper's {paper} is {name} rounded to {digits} digits, {:.1e} from it",
            (ours - paper).abs()
        )
    } else {
        format!(
            "the paper's {paper} differs from {name} rounded to {digits} digits, {rounded:.digits$}, by {:.1e}",
            (ours - paper).abs()
        )
    }
}

/// Where the paper's value `at` lies against a located onset `onset` of
/// what the paper says holds at `at` (`what`: "the orbit crosses x' =
/// v0"): agrees when `at` lies past the onset.
pub fn onset_verdict(what: &str, at: f64, onset: f64) -> String {
    if at >= onset {
        format!(
            "agrees with the paper: its f = {at} lies {:.2e} past the onset, so {what} there",
            at - onset
        )
    } else {
        format!(
            "differs from the paper: its f = {at} lies {:.2e} below the onset, so from the paper's start {what} only past f = {onset:.7}",
            onset - at
        )
    }
}

/// The shapes of Fig. 11's regions as f grows, in words from their
/// numbers: one part each or not, the share of the grid shrinking or not,
/// the x range widening or not.
pub fn ribbon_sentence(regions: &[(f64, usize, f64, f64)]) -> String {
    // (f, parts, share of the grid, width in x)
    let one = regions.iter().all(|r| r.1 == 1);
    let pairs = || regions.windows(2);
    let narrows = pairs().all(|w| w[1].2 < w[0].2);
    let widens = pairs().all(|w| w[1].3 > w[0].3);
    let share: Vec<String> = regions
        .iter()
        .map(|r| format!("{:.1}%", 100.0 * r.2))
        .collect();
    let width: Vec<String> = regions.iter().map(|r| format!("{:.2}", r.3)).collect();
    format!(
        "{} as f grows, the share of the grid inside it {} ({}) and its x range {} ({} wide).",
        if one {
            "The region stays one part"
        } else {
            "The region does not stay one part"
        },
        if narrows {
            "shrinks"
        } else {
            "does not shrink throughout"
        },
        share.join(", "),
        if widens {
            "widens"
        } else {
            "does not widen throughout"
        },
        width.join(", ")
    )
}

/// What the paper claims of one stick region (Fig. 10): how many parts,
/// and whether crossing ovals cut it (`None`: the paper does not say).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RegionClaim {
    /// Connected parts.
    pub parts: usize,
    /// Whether it has crossing ovals.
    pub ovals: Option<bool>,
}

/// The paper's claim on a stick region against our part and oval counts.
pub fn region_verdict(claim: &RegionClaim, parts: usize, ovals: usize) -> Verdict {
    let mut v = Verdict {
        checked: vec!["parts"],
        differences: Vec::new(),
    };
    if parts != claim.parts {
        v.differences.push((
            "parts",
            format!("the paper's {} part(s) against our {parts}", claim.parts),
        ));
    }
    if let Some(want) = claim.ovals {
        v.checked.push("ovals");
        if want != (ovals > 0) {
            v.differences.push((
                "ovals",
                format!(
                    "the paper's region {} crossing ovals against our {ovals}",
                    if want { "has" } else { "has no" }
                ),
            ));
        }
    }
    v
}
