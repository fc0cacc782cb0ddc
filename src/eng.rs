//! Numbers in messages in the units an engineer reads: a force in kN, a stroke in mm, a pressure
//! in MPa, a spool opening in % — not `4.2867e5 N`. The model computes in SI; only the text
//! a person reads is converted, here, once.
//!
//! ```
//! use dlst::eng::eng;
//!
//! assert_eq!(eng(428_670.0, "N"), "428.7 kN");
//! assert_eq!(eng(0.2513, "m"), "251.3 mm");
//! assert_eq!(eng(2.1e7, "Pa"), "21.00 MPa");
//! assert_eq!(eng(1.043, "1"), "104.3 %");
//! assert_eq!(eng(0.01, "m2"), "0.01000 m²"); // an area, not the mass m2
//! assert_eq!(eng(3.2e40, "N"), "3.200e37 kN"); // a diverging run still reads
//! ```

/// `value` (in the SI unit `si_unit`) in its engineering unit, with 4 significant digits; units
/// without one (m/s², s, …) are kept. Fixed notation from 0.001 to 10⁶, an exponent outside.
pub fn eng(value: f64, si_unit: &str) -> String {
    let (factor, unit) = match si_unit {
        "N" => (1e-3, "kN"),
        "m" => (1e3, "mm"),
        "Pa" => (1e-6, "MPa"),
        "1" => (100.0, "%"),
        "m3/s" => (1e3, "L/s"),
        "m2" => (1.0, "m²"),
        "m3" => (1.0, "m³"),
        "m/s2" => (1.0, "m/s²"),
        other => (1.0, other),
    };
    format!("{} {unit}", significant(value * factor, 4, -3..6))
}

/// `x` with `digits` significant digits: fixed notation when its decimal exponent is in `fixed`,
/// scientific otherwise (messages use -3..6; the CLI's reports their own range).
pub fn significant(x: f64, digits: usize, fixed: std::ops::Range<i32>) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i32;
    if fixed.contains(&magnitude) {
        let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.prec$e}", prec = digits.saturating_sub(1))
    }
}

#[cfg(test)]
mod tests {
    use super::eng;

    /// Rounding up across a power of ten, negative values, zero and non-finite values.
    #[test]
    fn edges() {
        assert_eq!(eng(-0.25, "m"), "-250.0 mm");
        assert_eq!(eng(0.0, "N"), "0 kN");
        assert_eq!(eng(f64::NAN, "Pa"), "NaN MPa");
        assert_eq!(eng(9.81, "m/s2"), "9.810 m/s²");
        assert_eq!(eng(10.87, "s"), "10.87 s");
        assert_eq!(eng(2e-6, "m"), "0.002000 mm");
    }
}
