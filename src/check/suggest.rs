//! Did-you-mean help for the checker: the closest known name to a misspelt one.

/// The candidate closest to `name`: [`crate::diag::suggest`], the one did-you-mean (one
/// threshold, one tie rule) shared with the experiment loader.
pub use crate::diag::suggest as did_you_mean;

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
