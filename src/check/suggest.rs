//! Did-you-mean: the closest known name to a misspelt one (strsim).

/// The candidate closest to `name`, if it is close enough to be a plausible typo.
///
/// NOTE: Jaro-Winkler rewards shared prefixes, which fits identifiers like `left_front` /
/// `left_frnt`; a candidate must score at least 0.8, and ties keep the first (source order),
/// so suggestions are deterministic.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let mut best: Option<(&str, f64)> = None;
    for c in candidates {
        if c == name {
            continue;
        }
        let score = strsim::jaro_winkler(name, c);
        if score >= 0.8 && best.is_none_or(|(_, s)| score > s) {
            best = Some((c, score));
        }
    }
    best.map(|(c, _)| c)
}

/// `help` text for an unknown name: "did you mean `x`?" or nothing.
pub fn help_for<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    did_you_mean(name, candidates).map(|c| format!("did you mean `{c}`?"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_close_names_only() {
        let names = ["left_front", "right_front", "cornered"];
        assert_eq!(did_you_mean("left_frnt", names), Some("left_front"));
        assert_eq!(did_you_mean("corneredd", names), Some("cornered"));
        assert_eq!(did_you_mean("zzz", names), None);
    }
}
