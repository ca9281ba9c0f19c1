//! The dimensionless model of eq. 34: parameters, forces, modes and the
//! vector field of each mode.
//!
//! Every function here has a WGSL mirror of the same name in
//! `shaders/lane.wgsl`; the GPU-vs-CPU tests bind the two. The forces are
//! generic over the lane float [`Real`] (f64 for the reference, f32 for f32
//! lanes), with the parameters converted to it once per lane
//! ([`Params::cast`]).

mod real;

pub use real::Real;

use bytemuck::{Pod, Zeroable};
use serde::{Deserialize, Serialize};

/// Parameters of eq. 34, in the order the GPU reads them, in the lane float
/// `R` (f64 unless a lane computes in f32: see [`Params::cast`]).
///
/// `Params::default()` is the paper's Fig. 12 case (alpha 0.4, g1 2,
/// mu_s 0.1, mu_k 0.05, v0 0.2, c 0.048, w 1.08) with the forcing off, the
/// one set every figure of section 5 starts from.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params<R: Real = f64> {
    /// H/L: height of the spring anchor above the belt over spring length.
    pub alpha: R,
    /// g/(L w0^2): weight over spring stiffness.
    pub g1: R,
    /// Static friction coefficient (the stick limit).
    pub mu_s: R,
    /// Kinetic friction coefficient (the slip force).
    pub mu_k: R,
    /// Belt speed.
    pub v0: R,
    /// Viscous damping.
    pub c: R,
    /// Forcing amplitude.
    pub f: R,
    /// Forcing frequency (omega).
    pub w: R,
}

const _: () = assert!(std::mem::size_of::<Params>() == 64);
const _: () = assert!(std::mem::size_of::<Params<f32>>() == 32);

// SAFETY: `#[repr(C)]` with eight fields of one Pod type: no padding, every
// bit pattern (zero included) valid. Written by hand because bytemuck's
// derive does not take generic structs.
unsafe impl<R: Real> Zeroable for Params<R> {}
// SAFETY: as for Zeroable.
unsafe impl<R: Real> Pod for Params<R> {}

impl Default for Params {
    fn default() -> Self {
        Self::fig12(0.0)
    }
}

/// Names of the parameters, as the CLI and the CSV headers spell them.
pub const PARAM_NAMES: [&str; 8] = ["alpha", "g1", "mu_s", "mu_k", "v0", "c", "f", "w"];

/// A parameter of eq. 34, for sweeps that vary one of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u32)]
pub enum Param {
    /// [`Params::alpha`]: anchor height over spring length, H/L.
    Alpha = 0,
    /// [`Params::g1`]: weight over spring stiffness, g/(L w0^2).
    G1 = 1,
    /// [`Params::mu_s`]: the static friction coefficient.
    MuS = 2,
    /// [`Params::mu_k`]: the kinetic friction coefficient.
    MuK = 3,
    /// [`Params::v0`]: the belt speed.
    V0 = 4,
    /// [`Params::c`]: the viscous damping coefficient.
    C = 5,
    /// [`Params::f`]: the forcing amplitude.
    F = 6,
    /// [`Params::w`]: the forcing frequency omega.
    W = 7,
}

impl Param {
    /// Every parameter, in field order.
    pub const ALL: [Param; 8] = [
        Param::Alpha,
        Param::G1,
        Param::MuS,
        Param::MuK,
        Param::V0,
        Param::C,
        Param::F,
        Param::W,
    ];

    /// The name used in CSV headers (`mu_k`).
    pub fn name(self) -> &'static str {
        PARAM_NAMES[self as usize]
    }

    /// Parses `mu-k`, `mu_k` or `muk` style names.
    pub fn parse(s: &str) -> Option<Param> {
        let key: String = s
            .chars()
            .filter(|c| *c != '-' && *c != '_')
            .collect::<String>()
            .to_ascii_lowercase();
        Param::ALL
            .into_iter()
            .find(|p| p.name().replace('_', "") == key)
    }
}

impl std::fmt::Display for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A parameter value that the model cannot take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A value is NaN or infinite.
    #[error("--{flag} = {value} is not a finite number; allowed: {allowed}")]
    NotFinite {
        /// The CLI flag of the field, without the dashes (`mu-k`).
        flag: &'static str,
        /// The value given.
        value: f64,
        /// The range the field accepts, in words.
        allowed: &'static str,
    },
    /// A finite value outside the range the model is defined on.
    #[error("--{flag} = {value} is out of range; allowed: {allowed}")]
    OutOfRange {
        /// The CLI flag of the field, without the dashes (`mu-k`).
        flag: &'static str,
        /// The value given.
        value: f64,
        /// The range the field accepts, in words.
        allowed: &'static str,
    },
    /// The start lies where the normal force is not positive: the mass is
    /// off the belt and eq. 34 does not hold.
    #[error(
        "normal force fn(x0) = {fn_value} <= 0 at the start x0 = {x0}: the mass is not on the belt; \
         allowed: g1 - alpha (1 - 1/sqrt(x0^2 + alpha^2)) > 0 (raise --g1 or lower --alpha)"
    )]
    NoContactAtStart {
        /// The starting displacement x0.
        x0: f64,
        /// The normal force fn(x0) there, g1 - alpha (1 - 1/sqrt(x0^2 + alpha^2)).
        fn_value: f64,
    },
}

impl Params {
    /// The paper's Fig. 12 case at forcing amplitude `f`.
    pub fn fig12(f: f64) -> Self {
        Params {
            alpha: 0.4,
            g1: 2.0,
            mu_s: 0.1,
            mu_k: 0.05,
            v0: 0.2,
            c: 0.048,
            f,
            w: 1.08,
        }
    }

    /// The unforced, undamped case of Figs. 4-6 at belt speed `v0`.
    pub fn unforced(v0: f64) -> Self {
        Params {
            c: 0.0,
            f: 0.0,
            v0,
            ..Self::fig12(0.0)
        }
    }

    /// Value of one parameter.
    pub fn get(&self, p: Param) -> f64 {
        bytemuck::cast_ref::<Params, [f64; 8]>(self)[p as usize]
    }

    /// Sets one parameter.
    pub fn set(&mut self, p: Param, value: f64) {
        bytemuck::cast_mut::<Params, [f64; 8]>(self)[p as usize] = value;
    }

    /// This set with one parameter replaced.
    pub fn with(mut self, p: Param, value: f64) -> Self {
        self.set(p, value);
        self
    }

    /// The allowed range of a parameter, as the error line states it.
    pub fn allowed(p: Param) -> &'static str {
        match p {
            Param::Alpha => "alpha > 0",
            Param::G1 => "g1 > 0",
            Param::MuS => "mu_s >= mu_k >= 0",
            Param::MuK => "0 <= mu_k <= mu_s",
            Param::V0 => "v0 > 0 (the belt moves towards +x)",
            Param::C => "c >= 0",
            Param::F => "any finite f",
            Param::W => "w >= 0 (w = 0 needs --period)",
        }
    }

    /// Checks every field: finite and in its range. The first bad field is
    /// reported, named by its CLI flag.
    pub fn validate(&self) -> Result<(), ParamError> {
        for p in Param::ALL {
            let v = self.get(p);
            let flag = cli_flag(p);
            if !v.is_finite() {
                return Err(ParamError::NotFinite {
                    flag,
                    value: v,
                    allowed: Self::allowed(p),
                });
            }
            let ok = match p {
                Param::Alpha | Param::G1 | Param::V0 => v > 0.0,
                Param::MuK | Param::C | Param::W => v >= 0.0,
                Param::MuS => v >= 0.0,
                Param::F => true,
            };
            if !ok {
                return Err(ParamError::OutOfRange {
                    flag,
                    value: v,
                    allowed: Self::allowed(p),
                });
            }
        }
        if self.mu_k > self.mu_s {
            return Err(ParamError::OutOfRange {
                flag: "mu-k",
                value: self.mu_k,
                allowed: "0 <= mu_k <= mu_s (kinetic friction does not exceed static)",
            });
        }
        Ok(())
    }

    /// Validates the parameters and the start position: fn(x0) must be > 0.
    pub fn validate_start(&self, x0: f64, y0: f64) -> Result<(), ParamError> {
        self.validate()?;
        for (flag, v) in [("x0", x0), ("y0", y0)] {
            if !v.is_finite() {
                return Err(ParamError::NotFinite {
                    flag,
                    value: v,
                    allowed: "any finite number",
                });
            }
        }
        let fn_value = normal_force(self, x0);
        if fn_value <= 0.0 {
            return Err(ParamError::NoContactAtStart { x0, fn_value });
        }
        Ok(())
    }

    /// The stroboscopic period T = 2 pi / w, or `None` when w = 0.
    pub fn forcing_period(&self) -> Option<f64> {
        (self.w > 0.0).then(|| std::f64::consts::TAU / self.w)
    }
}

impl<R: Real> Params<R> {
    /// The same parameters in the lane float `S`, each rounded once.
    pub fn cast<S: Real>(&self) -> Params<S> {
        let cast = |v: R| S::from_f64(v.to_f64());
        Params {
            alpha: cast(self.alpha),
            g1: cast(self.g1),
            mu_s: cast(self.mu_s),
            mu_k: cast(self.mu_k),
            v0: cast(self.v0),
            c: cast(self.c),
            f: cast(self.f),
            w: cast(self.w),
        }
    }
}

/// The CLI flag that sets a parameter (`mu-k`).
pub fn cli_flag(p: Param) -> &'static str {
    match p {
        Param::Alpha => "alpha",
        Param::G1 => "g1",
        Param::MuS => "mu-s",
        Param::MuK => "mu-k",
        Param::V0 => "v0",
        Param::C => "c",
        Param::F => "f",
        Param::W => "w",
    }
}

/// Which vector field a lane follows. The discriminants are the lane-state
/// flag the GPU kernel stores (`MODE_*`, declared for the kernels from
/// `gpu::layout::SHADER_CONSTANTS`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u32)]
pub enum Mode {
    /// x' > v0: kinetic friction -mu_k fn.
    SlipPlus = 0,
    /// x' < v0: kinetic friction +mu_k fn.
    SlipMinus = 1,
    /// x' = v0 exactly, static friction balancing F(x, t).
    Stick = 2,
}

impl Mode {
    /// The flag value stored in lane state.
    pub fn as_u32(self) -> u32 {
        self as u32
    }

    /// Decodes a lane-state flag.
    pub fn from_u32(v: u32) -> Option<Mode> {
        match v {
            0 => Some(Mode::SlipPlus),
            1 => Some(Mode::SlipMinus),
            2 => Some(Mode::Stick),
            _ => None,
        }
    }

    /// The name written in CSV (`slip+`, `slip-`, `stick`).
    pub fn name(self) -> &'static str {
        match self {
            Mode::SlipPlus => "slip+",
            Mode::SlipMinus => "slip-",
            Mode::Stick => "stick",
        }
    }

    /// Sign of the relative velocity in this slip mode (+1 above the belt),
    /// in the lane float.
    pub fn slip_sign<R: Real>(self) -> R {
        match self {
            Mode::SlipPlus => R::ONE,
            Mode::SlipMinus => -R::ONE,
            Mode::Stick => R::ZERO,
        }
    }

    /// The slip mode the relative velocity `y - v0` puts a free mass in.
    pub fn of_velocity(y: f64, v0: f64) -> Mode {
        if y >= v0 {
            Mode::SlipPlus
        } else {
            Mode::SlipMinus
        }
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Restoring force of the inclined spring, x (1 - 1/r), r = sqrt(x^2 + alpha^2).
#[inline]
pub fn restoring_force<R: Real>(p: &Params<R>, x: R) -> R {
    x * spring_stretch(p, x)
}

/// Normal force fn(x) = g1 - alpha (1 - 1/r); contact is lost where it is <= 0.
#[inline]
pub fn normal_force<R: Real>(p: &Params<R>, x: R) -> R {
    p.g1 - p.alpha * spring_stretch(p, x)
}

/// The forcing f cos(w t).
#[inline]
pub fn forcing<R: Real>(p: &Params<R>, t: R) -> R {
    p.f * (p.w * t).cos()
}

/// The static force F(x, t) = f cos(w t) - c v0 - x (1 - 1/r) that static
/// friction must balance while the mass sticks (eq. 2, 41), given the forcing
/// value `q = f cos(w t)`.
#[inline]
pub fn static_force<R: Real>(p: &Params<R>, x: R, q: R) -> R {
    q - p.c * p.v0 - restoring_force(p, x)
}

/// The spring's pull 1 - 1/r at x; both the restoring force (x times it) and
/// the normal force (g1 - alpha times it) are built from it, one sqrt for both.
#[inline]
pub fn spring_stretch<R: Real>(p: &Params<R>, x: R) -> R {
    R::ONE - R::ONE / (x * x + p.alpha * p.alpha).sqrt()
}

/// Acceleration x'' in a slip mode (`sign` = +1 for slip+, -1 for slip-), given
/// the forcing value `q = f cos(w t)`:
/// q - c y - x (1 - 1/r) - sign mu_k (g1 - alpha (1 - 1/r)).
#[inline]
pub fn slip_acceleration<R: Real>(p: &Params<R>, x: R, y: R, q: R, sign: R) -> R {
    let s = spring_stretch(p, x);
    q - p.c * y - x * s - sign * p.mu_k * (p.g1 - p.alpha * s)
}

/// d/dx of the restoring force: 1 - alpha^2 / r^3.
#[inline]
pub fn restoring_slope<R: Real>(p: &Params<R>, x: R) -> R {
    let r2 = x * x + p.alpha * p.alpha;
    R::ONE - p.alpha * p.alpha / (r2 * r2.sqrt())
}

/// d/dx of the normal force: -alpha x / r^3.
#[inline]
pub fn normal_force_slope<R: Real>(p: &Params<R>, x: R) -> R {
    let r2 = x * x + p.alpha * p.alpha;
    -p.alpha * x / (r2 * r2.sqrt())
}

/// d/dx of the slip acceleration (the Jacobian entry a_x of the tangent
/// dynamics; d/dy is -c).
#[inline]
pub fn slip_acceleration_slope<R: Real>(p: &Params<R>, x: R, sign: R) -> R {
    -restoring_slope(p, x) - sign * p.mu_k * normal_force_slope(p, x)
}

/// Break-away margin |F| - mu_s fn: the mass stays stuck while it is <= 0.
#[inline]
pub fn break_away_margin<R: Real>(p: &Params<R>, x: R, q: R) -> R {
    static_force(p, x, q).abs() - p.mu_s * normal_force(p, x)
}

/// The mode a mass takes on reaching x' = v0 (or on a stick test) at
/// position x with forcing value q: stick while |F| <= mu_s fn, else the slip
/// mode the net static force pushes it into (crossing regions, eq. 40, 42).
#[inline]
pub fn mode_on_switching_surface<R: Real>(p: &Params<R>, x: R, q: R) -> Mode {
    let force = static_force(p, x, q);
    if force.abs() <= p.mu_s * normal_force(p, x) {
        Mode::Stick
    } else if force > R::ZERO {
        Mode::SlipPlus
    } else {
        Mode::SlipMinus
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn param_names_parse_in_every_spelling() {
        assert_eq!(Param::parse("mu-k"), Some(Param::MuK));
        assert_eq!(Param::parse("mu_s"), Some(Param::MuS));
        assert_eq!(Param::parse("F"), Some(Param::F));
        assert_eq!(Param::parse("beta"), None);
    }

    #[test]
    fn get_and_set_address_the_named_field() {
        let mut p = Params::default();
        p.set(Param::W, 2.5);
        assert_eq!(p.w, 2.5);
        assert_eq!(p.get(Param::MuK), 0.05);
    }

    #[test]
    fn validation_names_the_flag() {
        let p = Params {
            mu_k: 0.2,
            ..Params::default()
        };
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("--mu-k"), "{e}");
        let p = Params {
            alpha: f64::NAN,
            ..Params::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("--alpha"));
        let p = Params {
            alpha: 5.0,
            g1: 0.5,
            ..Params::default()
        };
        assert!(matches!(
            p.validate_start(3.0, 0.0),
            Err(ParamError::NoContactAtStart { .. })
        ));
    }

    #[test]
    fn equilibrium_of_slip_minus_balances_forces() {
        // At the saddle x = 0 with mu_k = 0 the restoring force vanishes.
        let p = Params {
            mu_k: 0.0,
            ..Params::default()
        };
        assert_eq!(slip_acceleration(&p, 0.0, 0.0, 0.0, -1.0), 0.0);
    }
}
