//! Every size a user gives on the command line, checked before anything is allocated.
//!
//! The functions here are the value parsers of the size flags, so a bad value ends the
//! process with exit code 2 and one line naming the flag, before any file or directory is
//! made:
//!
//! | flag | accepted | why |
//! |---|---|---|
//! | `--n` (generate, ensemble, demo), `--cols × --rows` (hexagonal) | 2 … [`MAX_BUBBLES`], and at most the machine's memory at [`BYTES_PER_BUBBLE`] each | a foam lives in memory |
//! | `--members` (ensemble, demo) | 1 … [`MAX_MEMBERS`] | the analysis holds every member's sweep table |
//! | `--force-bins` | 1 … [`MAX_FORCE_BINS`] | one row and one bar per bin |
//! | `--points` (two-bubble) | 1 … [`MAX_POINTS`] | each point is a geometric bisection |
//! | `--width` (render) | (0, [`MAX_WIDTH`]] pixels | coordinates stay finite |
//! | `--threads` | ≥ 1; more than the cores are clamped to the cores ([`crate::util::thread_pool`]) | extra threads only slow the start and the stop |

pub use mwfoam::generate::MAX_BUBBLES;

/// Memory one bubble costs in a relaxation, in bytes: the peak resident size of `mwfoam
/// relax` of a 10⁴-bubble `generate --packed` start at φ = 0.14 (400 iterations, 22 540
/// contacts) was 59 MB, 5.9 kB per bubble (positions, radii, contacts, cell grid, neighbour
/// list, per-bubble blocks of eq. 10, FIRE state, the JSON text of the state written).
pub const BYTES_PER_BUBBLE: u64 = 6_000;

/// The most ensemble members: `analyse` and `merge` hold every member's sweep table (about
/// 5 kB for the default 61 steps), so 10⁶ members need about 5 GB.
pub const MAX_MEMBERS: usize = 1_000_000;

/// The most bins of the contact-force histogram.
pub const MAX_FORCE_BINS: usize = 100_000;

/// The most forces per size difference of `two-bubble`.
pub const MAX_POINTS: usize = 10_000;

/// The widest picture, in pixels.
pub const MAX_WIDTH: f64 = 100_000.0;

/// A whole number (digits only, as `usize` parses them).
fn whole(s: &str) -> Result<u128, String> {
    s.trim()
        .parse::<u128>()
        .map_err(|_| format!("{s:?} is not a whole number ≥ 0"))
}

/// Bytes as people read them: `4.1 GB`, `1.2 PB`.
pub fn fmt_bytes(b: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = b;
    let mut k = 0;
    while v >= 1000.0 && k + 1 < units.len() {
        v /= 1000.0;
        k += 1;
    }
    if k == units.len() - 1 && v >= 1000.0 {
        return format!("{b:.1e} B");
    }
    format!("{v:.1} {}", units[k])
}

/// The machine's physical memory (`MemTotal` of `/proc/meminfo`), if it can be read.
pub fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// `n` bubbles (possibly a product that overflowed `usize`) if a foam of them can exist and
/// fit in this machine's memory.
pub fn check_bubbles(n: u128) -> Result<usize, String> {
    if n < 2 {
        return Err(format!("{n} bubbles: a foam needs at least 2"));
    }
    let need = n as f64 * BYTES_PER_BUBBLE as f64;
    if n > MAX_BUBBLES as u128 {
        return Err(format!(
            "{n} bubbles are more than a foam can index (at most {MAX_BUBBLES}), and would \
             need about {} of memory",
            fmt_bytes(need)
        ));
    }
    if let Some(have) = physical_memory() {
        if need > have as f64 {
            return Err(format!(
                "a foam of {n} bubbles needs about {} of memory (≈ {} per bubble), more than \
                 this machine's {}",
                fmt_bytes(need),
                fmt_bytes(BYTES_PER_BUBBLE as f64),
                fmt_bytes(have as f64)
            ));
        }
    }
    Ok(n as usize)
}

/// `--n`: a number of bubbles.
pub fn bubbles(s: &str) -> Result<usize, String> {
    check_bubbles(whole(s)?)
}

/// `--cols`, `--rows`: one side of a lattice (the product is checked by [`check_bubbles`]).
pub fn lattice_side(s: &str) -> Result<usize, String> {
    let v = whole(s)?;
    if v == 0 {
        return Err("a lattice side needs at least 1 site".into());
    }
    check_bubbles(v.max(2)).map(|_| v as usize)
}

/// A count in 1 ..= `max` of `what`.
fn count(s: &str, max: usize, what: &str) -> Result<usize, String> {
    let v = whole(s)?;
    if v == 0 {
        return Err(format!("need at least one {what}"));
    }
    if v > max as u128 {
        return Err(format!("at most {max} {what}s"));
    }
    Ok(v as usize)
}

/// `--members`.
pub fn members(s: &str) -> Result<usize, String> {
    count(s, MAX_MEMBERS, "member").map_err(|e| {
        format!("{e} (analyse and merge hold every member's sweep table, about 5 kB each)")
    })
}

/// `--force-bins`.
pub fn force_bins(s: &str) -> Result<usize, String> {
    count(s, MAX_FORCE_BINS, "bin")
}

/// `--points`.
pub fn points(s: &str) -> Result<usize, String> {
    count(s, MAX_POINTS, "point")
}

/// `--threads`: at least one (more than the cores are clamped when the pool starts).
pub fn threads(s: &str) -> Result<usize, String> {
    let v = whole(s)?;
    if v == 0 {
        return Err("need at least one thread".into());
    }
    Ok(usize::try_from(v).unwrap_or(usize::MAX))
}

/// `--width`: picture width in pixels.
pub fn width(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if v.is_finite() && v > 0.0 && v <= MAX_WIDTH {
        Ok(v)
    } else {
        Err(format!("{v} must lie in (0, {MAX_WIDTH}] pixels"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_refused_before_allocation_with_the_memory_named() {
        assert_eq!(bubbles("100"), Ok(100));
        assert!(bubbles("0").unwrap_err().contains("at least 2"));
        assert!(bubbles("1").is_err());
        assert!(bubbles("-3").unwrap_err().contains("whole number"));
        let huge = bubbles("1000000000000").unwrap_err();
        assert!(huge.contains("more than a foam can index"), "{huge}");
        assert!(huge.contains("PB"), "{huge}");
        if let Some(mem) = physical_memory() {
            let too_many = (mem / BYTES_PER_BUBBLE + 1).to_string();
            if (mem / BYTES_PER_BUBBLE + 1) as usize <= MAX_BUBBLES {
                assert!(bubbles(&too_many)
                    .unwrap_err()
                    .contains("more than this machine's"));
            }
        }
        assert_eq!(members("64"), Ok(64));
        assert!(members("0").is_err());
        assert!(members("1000000000000")
            .unwrap_err()
            .contains("at most 1000000"));
        assert!(force_bins("1000000000").is_err());
        assert_eq!(force_bins("30"), Ok(30));
        assert!(threads("0").is_err());
        assert_eq!(threads("1000000"), Ok(1_000_000));
        assert!(width("1e308").is_err());
        assert!(lattice_side("0").is_err());
        assert_eq!(fmt_bytes(4.1e12), "4.1 TB");
    }
}
