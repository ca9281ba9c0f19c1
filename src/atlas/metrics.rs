//! Basin metrics of a 2-D label map: basin entropy and boundary basin
//! entropy (Daza et al. 2016), and the uncertainty exponent (McDonald et
//! al. 1985).
//!
//! Every function takes `labels: &[i32]`, a grid of `nx * ny` cells with x
//! fastest: cell (i, j) is `labels[i + nx * j]`. Labels are classes and
//! nothing more; negative ones (-1 lost, -2 unsettled) count as classes like
//! any other. Both metrics cost a fixed number of passes over the cells.

/// Default box side in cells: 5 (as Daza et al.).
pub const DEFAULT_BOX_CELLS: usize = 5;

/// Basin entropy and boundary basin entropy (Daza, Wagemakers, Georgeot,
/// Guéry-Odelin, Sanjuán, Sci. Rep. 6, 31416, 2016).
///
/// Natural logarithms: a box split evenly by two labels has entropy ln 2,
/// and S_bb > ln 2 is Daza's sufficient criterion for a fractal boundary.
#[derive(Clone, Debug, PartialEq)]
pub struct BasinEntropy {
    /// Box side in cells.
    pub box_cells: usize,
    /// N: the whole boxes that cover the map.
    pub boxes: usize,
    /// N_b: the boxes holding more than one label.
    pub boundary_boxes: usize,
    /// S_b: the mean box entropy over all N boxes.
    pub entropy: f64,
    /// S_bb: the mean box entropy over the N_b boundary boxes (0 when
    /// N_b = 0).
    pub boundary_entropy: f64,
}

/// Uncertainty exponent (McDonald, Grebogi, Ott, Yorke, Physica D 17, 125,
/// 1985): the fraction f(eps) of eps-uncertain cells scales as eps^alpha,
/// alpha = 2 - D for a boundary of box dimension D in the plane (1 for a
/// smooth boundary, below 1 for a fractal one).
#[derive(Clone, Debug, PartialEq)]
pub struct Uncertainty {
    /// alpha: the least-squares slope of ln f against ln k.
    pub exponent: f64,
    /// The standard error of that slope, from the fit's residuals.
    pub stderr: f64,
    /// The distances k (cells) tried: 1, 2, 4, ... up to min(nx, ny) / 8.
    pub eps_cells: Vec<usize>,
    /// f(k) for each k of `eps_cells` (the fit uses those above 0).
    pub uncertain_fraction: Vec<f64>,
    /// The cells counted at every k (the map less a margin of the largest
    /// k on each side).
    pub counted_cells: usize,
    /// How many (k, f) points the fit used (those with f > 0).
    pub fitted_points: usize,
}

/// Why a basin metric could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// `labels` does not hold `nx * ny` cells.
    #[error(
        "basin metrics: labels has {len} cells but the map is {nx} x {ny}; \
         allowed: labels.len() == nx * ny"
    )]
    LengthMismatch {
        /// `labels.len()`.
        len: usize,
        /// Cells along x.
        nx: usize,
        /// Cells along y.
        ny: usize,
    },
    /// The box side is 0.
    #[error("basin metrics: box_cells = 0; allowed: a box side of at least 1 cell (default 5)")]
    ZeroBox,
    /// The map is narrower or lower than one box.
    #[error(
        "basin metrics: a {nx} x {ny} map has no whole {box_cells} x {box_cells} box; \
         allowed: a map at least one box wide and high"
    )]
    MapSmallerThanBox {
        /// Cells along x.
        nx: usize,
        /// Cells along y.
        ny: usize,
        /// The box side asked for.
        box_cells: usize,
    },
    /// The map is too small for three distances k <= min(nx, ny) / 8.
    #[error(
        "uncertainty exponent: a {nx} x {ny} map gives fewer than 3 distances k = 1, 2, 4, ... \
         with k <= min(nx, ny) / 8; allowed: a map at least 32 cells wide and high"
    )]
    MapTooSmall {
        /// Cells along x.
        nx: usize,
        /// Cells along y.
        ny: usize,
    },
    /// No counted cell is uncertain at any k: the map has no basin boundary
    /// away from its margin (e.g. a map with one label).
    #[error(
        "uncertainty exponent: no basin boundary (f(k) = 0 at every k = 1 ..= {max_k}); \
         allowed: a map where two labels meet at least {max_k} cells inside its edges"
    )]
    NoBoundary {
        /// The largest distance tried.
        max_k: usize,
    },
    /// Fewer than three distances have f > 0: no slope with an error.
    #[error(
        "uncertainty exponent: f(k) > 0 at only {positive} of {tried} distances; \
         allowed: at least 3 to fit a slope and its error"
    )]
    TooFewPoints {
        /// Distances with f > 0.
        positive: usize,
        /// Distances tried.
        tried: usize,
    },
}

/// Checks `labels.len() == nx * ny` (an overflowing product never matches).
fn check_len(labels: &[i32], nx: usize, ny: usize) -> Result<(), MetricsError> {
    let len = labels.len();
    if nx.checked_mul(ny) != Some(len) {
        return Err(MetricsError::LengthMismatch { len, nx, ny });
    }
    Ok(())
}

/// `basin_entropy(labels, nx, ny, box_cells) -> BasinEntropy`: S_b and S_bb
/// of an `nx * ny` label map (x fastest) in boxes of `box_cells` x
/// `box_cells` cells ([`DEFAULT_BOX_CELLS`] as Daza et al.).
///
/// The boxes do not overlap and are whole: they start at cell (0, 0) and
/// there are `nx / box_cells` of them along x, `ny / box_cells` along y;
/// cells past the last whole box (the last `nx % box_cells` columns, the
/// last `ny % box_cells` rows) are not used. In box i, p_ij is the share of
/// its cells with label j and S_i = -sum_j p_ij ln p_ij. Each box sorts a
/// copy of its own labels, so the cost is linear in the cells (times
/// log(box_cells^2)).
///
/// Errors: `labels.len() != nx * ny`, `box_cells == 0`, or a map narrower
/// or lower than one box.
///
/// See also [`uncertainty_exponent`].
pub fn basin_entropy(
    labels: &[i32],
    nx: usize,
    ny: usize,
    box_cells: usize,
) -> Result<BasinEntropy, MetricsError> {
    check_len(labels, nx, ny)?;
    if box_cells == 0 {
        return Err(MetricsError::ZeroBox);
    }
    let (bx, by) = (nx / box_cells, ny / box_cells);
    if bx == 0 || by == 0 {
        return Err(MetricsError::MapSmallerThanBox { nx, ny, box_cells });
    }
    let cells = (box_cells * box_cells) as f64;
    let mut scratch = Vec::with_capacity(box_cells * box_cells);
    let (mut total, mut boundary_total, mut boundary_boxes) = (0.0, 0.0, 0usize);
    for b_j in 0..by {
        for b_i in 0..bx {
            scratch.clear();
            for j in b_j * box_cells..(b_j + 1) * box_cells {
                let row = nx * j + b_i * box_cells;
                scratch.extend_from_slice(&labels[row..row + box_cells]);
            }
            scratch.sort_unstable();
            let mut s_i = 0.0;
            let mut classes = 0usize;
            for run in scratch.chunk_by(|a, b| a == b) {
                let p = run.len() as f64 / cells;
                s_i -= p * p.ln();
                classes += 1;
            }
            total += s_i;
            if classes > 1 {
                boundary_total += s_i;
                boundary_boxes += 1;
            }
        }
    }
    let boxes = bx * by;
    Ok(BasinEntropy {
        box_cells,
        boxes,
        boundary_boxes,
        entropy: total / boxes as f64,
        // With no boundary box the total is 0, and so is S_bb.
        boundary_entropy: boundary_total / boundary_boxes.max(1) as f64,
    })
}

/// `uncertainty_exponent(labels, nx, ny) -> Uncertainty`: the slope alpha of
/// ln f(k) against ln k for an `nx * ny` label map (x fastest).
///
/// A cell is k-uncertain when one of (i ± k, j), (i, j ± k) has another
/// label. k runs over 1, 2, 4, ... while k <= min(nx, ny) / 8 (so a map at
/// least 32 cells wide and high, for three distances). The counted cells
/// are the same at every k: those at least K = the largest k from every
/// edge, so all four neighbours are inside the map and no edge cell is
/// guessed at. The region is fixed because a region shrinking with k would
/// tilt the slope: a straight boundary's f would go as k / (n - 2k), a
/// local slope of 1.33 at k = n / 8. It keeps (1 - 2/8)^2 = 56% of the map.
/// f(k) = uncertain / counted, one pass per k.
///
/// The fit is least squares over the k with f(k) > 0; `stderr` is
/// sqrt(s^2 / sum (ln k - mean)^2) with s^2 = SSR / (n - 2).
///
/// Errors: `labels.len() != nx * ny`; a map under 32 cells wide or high;
/// [`MetricsError::NoBoundary`] when f = 0 at every k (a map with one label,
/// or labels meeting only within K of an edge); fewer than 3 k with f > 0.
///
/// See also [`basin_entropy`].
pub fn uncertainty_exponent(
    labels: &[i32],
    nx: usize,
    ny: usize,
) -> Result<Uncertainty, MetricsError> {
    check_len(labels, nx, ny)?;
    let limit = nx.min(ny) / 8;
    let eps_cells: Vec<usize> = std::iter::successors(Some(1usize), |k| Some(k * 2))
        .take_while(|&k| k <= limit)
        .collect();
    if eps_cells.len() < 3 {
        return Err(MetricsError::MapTooSmall { nx, ny });
    }
    let margin = eps_cells[eps_cells.len() - 1];
    let counted_cells = (nx - 2 * margin) * (ny - 2 * margin);
    let uncertain_fraction: Vec<f64> = eps_cells
        .iter()
        .map(|&k| uncertain_cells(labels, nx, ny, k, margin) as f64 / counted_cells as f64)
        .collect();
    let points: Vec<(f64, f64)> = eps_cells
        .iter()
        .zip(&uncertain_fraction)
        .filter(|&(_, &f)| f > 0.0)
        .map(|(&k, &f)| ((k as f64).ln(), f.ln()))
        .collect();
    if points.is_empty() {
        return Err(MetricsError::NoBoundary { max_k: margin });
    }
    if points.len() < 3 {
        return Err(MetricsError::TooFewPoints {
            positive: points.len(),
            tried: eps_cells.len(),
        });
    }
    let (exponent, stderr) = fit_slope(&points);
    Ok(Uncertainty {
        exponent,
        stderr,
        eps_cells,
        uncertain_fraction,
        counted_cells,
        fitted_points: points.len(),
    })
}

/// The k-uncertain cells among those at least `margin` (>= k) from every edge.
fn uncertain_cells(labels: &[i32], nx: usize, ny: usize, k: usize, margin: usize) -> usize {
    let mut count = 0;
    for j in margin..ny - margin {
        let (row, below, above) = (nx * j, nx * (j - k), nx * (j + k));
        for i in margin..nx - margin {
            let c = labels[row + i];
            let differs = labels[row + i - k] != c
                || labels[row + i + k] != c
                || labels[below + i] != c
                || labels[above + i] != c;
            count += usize::from(differs);
        }
    }
    count
}

/// Least-squares slope of y on x and its standard error (n >= 3 points with
/// distinct x).
fn fit_slope(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    let mean_x = points.iter().map(|p| p.0).sum::<f64>() / n;
    let mean_y = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
    let slope = sxy / sxx;
    let intercept = mean_y - slope * mean_x;
    let ssr: f64 = points
        .iter()
        .map(|p| (p.1 - intercept - slope * p.0).powi(2))
        .sum();
    (slope, (ssr / (n - 2.0) / sxx).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::LN_2;

    /// An `nx * ny` map (x fastest) from a label function of (i, j).
    fn map(nx: usize, ny: usize, label: impl Fn(usize, usize) -> i32) -> Vec<i32> {
        (0..nx * ny).map(|c| label(c % nx, c / nx)).collect()
    }

    /// Asserts |got - want| <= tol, naming the quantity; NaN fails.
    fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
        assert!(
            (got - want).abs() <= tol,
            "{what} = {got}, want {want} +- {tol}"
        );
    }

    /// The message of an error result.
    fn msg<T: std::fmt::Debug>(r: Result<T, MetricsError>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn one_attractor_map_has_zero_basin_entropy() {
        let labels = vec![-2; 40 * 30];
        let e = basin_entropy(&labels, 40, 30, DEFAULT_BOX_CELLS).unwrap();
        assert_eq!((e.boxes, e.boundary_boxes), (8 * 6, 0));
        assert_eq!((e.entropy, e.boundary_entropy), (0.0, 0.0));
    }

    #[test]
    fn box_split_evenly_by_two_attractors_has_entropy_ln2() {
        // One 6 x 6 box, left half -1 (lost), right half 1.
        let one = map(6, 6, |i, _| if i < 3 { -1 } else { 1 });
        let e = basin_entropy(&one, 6, 6, 6).unwrap();
        assert_eq!((e.boxes, e.boundary_boxes), (1, 1));
        assert_close("S_b", e.entropy, LN_2, 1e-12);
        // 3 x 2 boxes of 4 x 4, each split in halves, and a ragged edge of a
        // third label (column 12, row 8) that must not be used.
        let many = map(13, 9, |i, j| match (i, j) {
            (12, _) | (_, 8) => 7,
            _ => i32::from(i % 4 >= 2),
        });
        let e = basin_entropy(&many, 13, 9, 4).unwrap();
        assert_eq!((e.boxes, e.boundary_boxes), (6, 6));
        assert_close("S_b", e.entropy, LN_2, 1e-12);
        assert_close("S_bb", e.boundary_entropy, LN_2, 1e-12);
        // A box with a quarter of each of four labels: ln 4.
        let four = map(4, 4, |i, j| (i / 2 + 2 * (j / 2)) as i32);
        let e = basin_entropy(&four, 4, 4, 4).unwrap();
        assert_close("S_b", e.entropy, 2.0 * LN_2, 1e-12);
    }

    #[test]
    fn smooth_circle_boundary_has_boundary_entropy_below_ln2() {
        let n = 400;
        let labels = map(n, n, |i, j| {
            let (x, y) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            i32::from((x - 0.45).powi(2) + (y - 0.52).powi(2) < 0.3f64.powi(2))
        });
        let e = basin_entropy(&labels, n, n, DEFAULT_BOX_CELLS).unwrap();
        println!(
            "circle r = 0.3 on {n} x {n}, boxes of 5: S_b = {:.5}, S_bb = {:.5} \
             over {} of {} boxes (ln 2 = {LN_2:.5})",
            e.entropy, e.boundary_entropy, e.boundary_boxes, e.boxes
        );
        assert!(e.boundary_boxes > 0);
        assert!(e.boundary_entropy > 0.0 && e.boundary_entropy < LN_2);
        // A circle of circumference 2 pi 0.3 n = 754 cells crosses ~754 / 5
        // to ~754 * sqrt 2 / 5 boxes.
        assert!((150..=220).contains(&e.boundary_boxes));
    }

    /// The points of a fit, printed as one line.
    fn show(what: &str, u: &Uncertainty) {
        println!(
            "{what}: alpha = {:.5} +- {:.1e} over {} points, k = {:?}, f = {:?}",
            u.exponent, u.stderr, u.fitted_points, u.eps_cells, u.uncertain_fraction
        );
    }

    /// A `n * n` map split by the line y = 0.37 x + c (unit square).
    fn oblique_line(n: usize, c: f64) -> Vec<i32> {
        map(n, n, |i, j| {
            let (x, y) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            i32::from(y > 0.37 * x + c)
        })
    }

    #[test]
    fn oblique_line_boundary_has_uncertainty_exponent_1() {
        // y = 0.37 x + 0.3 stays 179 cells or more inside the counted
        // region [128, 896)^2, so each of its 768 columns has exactly 2k
        // k-uncertain cells (k below the line, k above; an x step of k is a
        // y step of 0.37 k, inside that band): f(k) = 2k / 768, alpha = 1.
        let n = 1024;
        let u = uncertainty_exponent(&oblique_line(n, 0.3), n, n).unwrap();
        show("line y = 0.37 x + 0.3", &u);
        assert_eq!(u.eps_cells, [1, 2, 4, 8, 16, 32, 64, 128]);
        assert_eq!(u.counted_cells, 768 * 768);
        for (&k, &f) in u.eps_cells.iter().zip(&u.uncertain_fraction) {
            assert_close(&format!("f({k})"), f, 2.0 * k as f64 / 768.0, 1e-15);
        }
        // Float slack only: the points lie on a line of slope 1.
        assert!((u.exponent - 1.0).abs() <= 3.0 * u.stderr + 1e-12);
        // y = 0.37 x + 0.1 passes 22 cells from the region's lower edge, so
        // the band is cut there from k = 32 on and f bends down (observed
        // alpha = 0.988 +- 0.005): still 1 within three standard errors.
        let u = uncertainty_exponent(&oblique_line(n, 0.1), n, n).unwrap();
        show("line y = 0.37 x + 0.1", &u);
        assert!(u.exponent < 1.0 && 1.0 - u.exponent <= 3.0 * u.stderr);
    }

    #[test]
    fn fit_slope_matches_hand_computed_least_squares() {
        // (0, 0), (1, 1), (2, 3): slope 3/2, intercept -1/6, SSR 1/6,
        // s^2 = SSR / 1, sum (x - mean)^2 = 2, se = sqrt(1/12).
        let (slope, se) = fit_slope(&[(0.0, 0.0), (1.0, 1.0), (2.0, 3.0)]);
        assert_close("slope", slope, 1.5, 1e-15);
        assert_close("stderr", se, (1.0f64 / 12.0).sqrt(), 1e-15);
    }

    /// The level (1-based) at which cell i of 3^depth is first removed by
    /// the middle-thirds construction (its first ternary digit 1), or None
    /// when it survives all `depth` levels.
    fn cantor_level(mut i: usize, depth: u32) -> Option<u32> {
        let mut scale = 3usize.pow(depth);
        for level in 1..=depth {
            scale /= 3;
            if i / scale == 1 {
                return Some(level);
            }
            i %= scale;
        }
        None
    }

    #[test]
    fn cantor_stripes_have_uncertainty_exponent_1_minus_ln2_over_ln3() {
        // Stripes labelled by the parity of the removal level; the 2^7
        // surviving cells are a third class. The boundary is Cantor set x
        // [0, 1], dimension D = 1 + ln 2 / ln 3, so alpha = 2 - D.
        let depth = 7;
        let (nx, ny) = (3usize.pow(depth), 2048);
        let labels = map(nx, ny, |i, _| {
            cantor_level(i, depth).map_or(2, |level| (level % 2) as i32)
        });
        let u = uncertainty_exponent(&labels, nx, ny).unwrap();
        show("Cantor stripes, depth 7", &u);
        let expected = 1.0 - LN_2 / 3f64.ln();
        assert_close("alpha", u.exponent, expected, 0.03);
        assert!(1.0 - u.exponent > 5.0 * u.stderr);
    }

    #[test]
    fn bad_input_gives_one_line_errors() {
        assert_eq!(
            msg(basin_entropy(&[0; 5], 3, 2, 5)),
            "basin metrics: labels has 5 cells but the map is 3 x 2; \
             allowed: labels.len() == nx * ny"
        );
        assert_eq!(
            msg(basin_entropy(&[0; 6], 3, 2, 5)),
            "basin metrics: a 3 x 2 map has no whole 5 x 5 box; \
             allowed: a map at least one box wide and high"
        );
        assert_eq!(
            msg(basin_entropy(&[0; 6], 3, 2, 0)),
            "basin metrics: box_cells = 0; allowed: a box side of at least 1 cell (default 5)"
        );
        assert!(matches!(
            basin_entropy(&[0; 4], usize::MAX, 2, 1),
            Err(MetricsError::LengthMismatch { len: 4, .. })
        ));
        assert_eq!(
            msg(uncertainty_exponent(&[0; 31 * 100], 31, 100)),
            "uncertainty exponent: a 31 x 100 map gives fewer than 3 distances k = 1, 2, 4, ... \
             with k <= min(nx, ny) / 8; allowed: a map at least 32 cells wide and high"
        );
        // Stripes of period 4 in x: every neighbour at k = 4 or 8 has the
        // cell's own label, so only k = 1 and 2 see a boundary.
        let stripes = map(64, 64, |i, _| i32::from(i % 4 >= 2));
        assert_eq!(
            msg(uncertainty_exponent(&stripes, 64, 64)),
            "uncertainty exponent: f(k) > 0 at only 2 of 4 distances; \
             allowed: at least 3 to fit a slope and its error"
        );
        // One label: no boundary at all.
        assert_eq!(
            msg(uncertainty_exponent(&[3; 64 * 64], 64, 64)),
            "uncertainty exponent: no basin boundary (f(k) = 0 at every k = 1 ..= 8); \
             allowed: a map where two labels meet at least 8 cells inside its edges"
        );
    }
}
