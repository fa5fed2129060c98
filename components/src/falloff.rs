//! Falloff curves `f(x)`, `x = d / R`: 1 at the centre, 0 at and beyond the radius,
//! never increasing in between.

use serde::{Deserialize, Serialize};

/// How an effect decays with distance (spec §5). Evaluated with `+ − × ÷` only.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub enum Falloff {
    /// `1 − x`.
    #[default]
    Linear,
    /// `1 − (3x² − 2x³)`: flat near the centre and the edge.
    Smoothstep,
    /// `1 − x²`: keeps the effect high further out.
    Quadratic,
    /// Full strength inside `min_radius_m`, then `(r₀/x)²` rescaled to reach 0 at the radius.
    InverseSquare {
        /// Radius of the full-strength core, in metres.
        min_radius_m: f32,
    },
    /// A designer-drawn curve: points `(x, f)` with `x` strictly increasing from 0 to 1,
    /// `f` from 1 to 0 and never increasing; piecewise linear between them.
    Curve(Vec<(f32, f32)>),
}

impl Falloff {
    /// `f(d / radius)`; `radius_m` only matters for [`Falloff::InverseSquare`].
    #[inline]
    pub fn eval(&self, x: f32, radius_m: f32) -> f32 {
        if x.is_nan() || x >= 1.0 {
            return 0.0;
        }
        let x = x.max(0.0);
        match self {
            Self::Linear => 1.0 - x,
            Self::Smoothstep => 1.0 - x * x * (3.0 - 2.0 * x),
            Self::Quadratic => 1.0 - x * x,
            Self::InverseSquare { min_radius_m } => {
                let r0 = (min_radius_m / radius_m).clamp(0.0, 1.0);
                if x <= r0 {
                    1.0
                } else {
                    let q = r0 / x;
                    ((q * q - r0 * r0) / (1.0 - r0 * r0)).clamp(0.0, 1.0)
                }
            }
            Self::Curve(points) => {
                let i = points.partition_point(|p| p.0 <= x);
                match (i.checked_sub(1).map(|j| points[j]), points.get(i)) {
                    (Some(a), Some(b)) => a.1 + (b.1 - a.1) * ((x - a.0) / (b.0 - a.0)),
                    (Some(a), None) => a.1,
                    (None, Some(b)) => b.1,
                    (None, None) => 0.0,
                }
            }
        }
    }

    /// Problems with the curve's parameters, for configuration validation.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        match self {
            Self::InverseSquare { min_radius_m }
                if !(min_radius_m.is_finite() && *min_radius_m >= 0.0) =>
            {
                out.push(format!("min_radius_m must be finite and ≥ 0, got {min_radius_m}"));
            }
            Self::Curve(points) => {
                if points.len() < 2 {
                    out.push("a curve needs at least 2 points".into());
                }
                if points.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
                    out.push("curve points must be finite".into());
                }
                if points.first().is_some_and(|p| p != &(0.0, 1.0)) {
                    out.push("a curve must start at (0.0, 1.0)".into());
                }
                if points.len() >= 2 && points.last().is_some_and(|p| p != &(1.0, 0.0)) {
                    out.push("a curve must end at (1.0, 0.0)".into());
                }
                for (i, w) in points.windows(2).enumerate() {
                    if w[1].0 <= w[0].0 {
                        out.push(format!("points {i} and {}: x must strictly increase", i + 1));
                    }
                    if w[1].1 > w[0].1 {
                        out.push(format!("points {i} and {}: f must not increase", i + 1));
                    }
                }
            }
            _ => {}
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all() -> Vec<Falloff> {
        vec![
            Falloff::Linear,
            Falloff::Smoothstep,
            Falloff::Quadratic,
            Falloff::InverseSquare { min_radius_m: 1.5 },
            Falloff::Curve(vec![(0.0, 1.0), (0.3, 0.9), (0.5, 0.2), (1.0, 0.0)]),
        ]
    }

    #[test]
    fn every_falloff_is_one_at_centre_non_increasing_and_zero_at_radius() {
        for f in all() {
            assert!(f.problems().is_empty(), "{f:?}");
            assert_eq!(f.eval(0.0, 10.0), 1.0, "{f:?}");
            assert_eq!(f.eval(1.0, 10.0), 0.0, "{f:?}");
            assert_eq!(f.eval(3.0, 10.0), 0.0, "{f:?}");
            let mut prev = 1.0;
            for i in 0..=1000 {
                let v = f.eval(i as f32 / 1000.0, 10.0);
                assert!(v <= prev + 1e-6 && (0.0..=1.0).contains(&v), "{f:?} at {i}");
                prev = v;
            }
        }
    }

    #[test]
    fn bad_curves_are_reported() {
        let f = Falloff::Curve(vec![(0.0, 1.0), (0.5, 0.2), (0.4, 0.5), (1.0, 0.1)]);
        let p = f.problems();
        assert_eq!(p.len(), 3, "{p:?}");
    }
}
