//! `--vehicles` lists: counts (`0,2,4`), ranges (`0-6`) and mixes (`0-2,6`).

use cppo_env::config::MAX_SURROUNDING_VEHICLES;

/// Numbers of surrounding vehicles, in the order given.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Counts(pub Vec<u32>);

fn count(t: &str) -> Result<u32, String> {
    let n: u32 = t
        .trim()
        .parse()
        .map_err(|_| format!("expected a count, a range A-B or a comma-separated list of them (e.g. 0-2,6), got {t:?}"))?;
    check_count(n)
}

/// The one rule for a number of surrounding vehicles, for every subcommand.
fn check_count(n: u32) -> Result<u32, String> {
    if n > MAX_SURROUNDING_VEHICLES {
        return Err(format!(
            "expected counts of at most {MAX_SURROUNDING_VEHICLES}, got {n}"
        ));
    }
    Ok(n)
}

/// Parses one count, `N` (clap value parser of `cppo render --vehicles`): the rule and the
/// messages of [`parse_counts`].
pub fn parse_count(s: &str) -> Result<u32, String> {
    let n: u32 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a count (e.g. 4), got {s:?}"))?;
    check_count(n)
}

/// Parses `0,2,4`, `0-6` or `0-2,6` (clap value parser).
pub fn parse_counts(s: &str) -> Result<Counts, String> {
    let mut out = Vec::new();
    for item in s.split(',') {
        match item.split_once('-') {
            Some((a, b)) => {
                let (lo, hi) = (count(a)?, count(b)?);
                if lo > hi {
                    return Err(format!("range {item:?}: expected A <= B"));
                }
                out.extend(lo..=hi);
            }
            None => out.push(count(item)?),
        }
    }
    Ok(Counts(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_ranges_and_mixes() {
        assert_eq!(parse_counts("0,2,4").unwrap().0, [0, 2, 4]);
        assert_eq!(parse_counts("0-6").unwrap().0, [0, 1, 2, 3, 4, 5, 6]);
        assert_eq!(parse_counts("0-2,6").unwrap().0, [0, 1, 2, 6]);
        assert_eq!(parse_counts(" 3 ").unwrap().0, [3]);
        assert_eq!(parse_counts("4-4").unwrap().0, [4]);
        for bad in ["", "a", "1,", "-", "1-", "3-1", "0-99", "1-2-3", "0,25"] {
            assert!(parse_counts(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn one_count_follows_the_same_cap() {
        assert_eq!(parse_count("24"), Ok(24));
        assert_eq!(
            parse_count("99").unwrap_err(),
            parse_counts("99").unwrap_err(),
            "render and eval say the same"
        );
        for bad in ["", "a", "-1", "1,2", "0-6"] {
            assert!(parse_count(bad).is_err(), "{bad:?}");
        }
    }
}
