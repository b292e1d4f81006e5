//! Byte sizes as people write them (`--budget 500K`): [`parse`] reads one, [`show`] writes one.
//! `K`, `M`, `G` and `KB`, `MB`, `GB` are powers of 1000 (as file managers and web servers
//! count); `KiB`, `MiB`, `GiB` are powers of 1024. Case does not matter; a bare number (or `B`)
//! is bytes.

/// The suffixes [`parse`] takes and their factors, longest first (so `KiB` is not read as `K`).
const SUFFIXES: [(&str, u64); 10] = [
    ("kib", 1 << 10),
    ("mib", 1 << 20),
    ("gib", 1 << 30),
    ("kb", 1_000),
    ("mb", 1_000_000),
    ("gb", 1_000_000_000),
    ("k", 1_000),
    ("m", 1_000_000),
    ("g", 1_000_000_000),
    ("b", 1),
];

/// What [`parse`] accepts, for messages and `--help`.
pub const SYNTAX: &str =
    "a number of bytes, or with K/KB, M/MB, G/GB (powers of 1000) or KiB, MiB, GiB (powers of 1024), e.g. 500K, 1.5M, 1MiB";

/// Parse a size: `500K` is 500 000 bytes, `1.5M` 1 500 000, `1MiB` 1 048 576. Fractions of a
/// byte are dropped. Zero, negative and malformed sizes are refused with a message naming `s`.
pub fn parse(s: &str) -> Result<u64, String> {
    let bad = || format!("'{s}' is not a size: use {SYNTAX}");
    let t = s.trim().to_ascii_lowercase();
    let (number, factor) = SUFFIXES
        .iter()
        .find_map(|&(suffix, f)| t.strip_suffix(suffix).map(|n| (n.trim_end(), f)))
        .unwrap_or((t.as_str(), 1));
    // Digits and one point only: no sign, exponent, `inf` or `nan`.
    let digits = number.chars().filter(char::is_ascii_digit).count();
    if digits == 0 || number.chars().any(|c| !c.is_ascii_digit() && c != '.') {
        return Err(bad());
    }
    let value: f64 = number.parse().map_err(|_| bad())?;
    let bytes = value * factor as f64;
    if bytes < 1.0 {
        return Err(format!("the size '{s}' is under one byte"));
    }
    if bytes >= u64::MAX as f64 {
        return Err(format!("the size '{s}' is too large"));
    }
    Ok(bytes as u64)
}

/// A size for people, in powers of 1000 with three significant figures: `487 KB`, `1.30 MB`,
/// `512 bytes`.
pub fn show(bytes: u64) -> String {
    let b = bytes as f64;
    let (value, unit) = match bytes {
        0..1_000 => return format!("{bytes} bytes"),
        1_000..1_000_000 => (b / 1e3, "KB"),
        1_000_000..1_000_000_000 => (b / 1e6, "MB"),
        _ => (b / 1e9, "GB"),
    };
    let decimals = match value {
        v if v < 10.0 => 2,
        v if v < 100.0 => 1,
        _ => 0,
    };
    format!("{value:.decimals$} {unit}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_decimal_and_binary_suffixes() {
        for (s, want) in [
            ("500K", 500_000),
            ("500k", 500_000),
            ("1.5M", 1_500_000),
            ("2MB", 2_000_000),
            ("2 mb", 2_000_000),
            ("1MiB", 1 << 20),
            ("3KiB", 3 << 10),
            ("1G", 1_000_000_000),
            ("1GiB", 1 << 30),
            ("123", 123),
            ("123B", 123),
            ("0.5K", 500),
        ] {
            assert_eq!(parse(s), Ok(want), "{s}");
        }
    }

    #[test]
    fn bad_sizes_are_refused_with_the_text() {
        for s in [
            "", "K", "-5K", "1e6", "five", "1.5X", "nan", "inf", "0", "0.0001K", "1..5M",
        ] {
            let e = parse(s).unwrap_err();
            assert!(e.contains(&format!("'{s}'")), "{s}: {e}");
        }
    }

    #[test]
    fn sizes_show_in_powers_of_1000() {
        assert_eq!(show(512), "512 bytes");
        assert_eq!(show(487_300), "487 KB");
        assert_eq!(show(1_300_000), "1.30 MB");
        assert_eq!(show(25_400_000), "25.4 MB");
    }
}
