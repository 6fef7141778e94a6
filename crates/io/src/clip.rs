//! Quoting what a user gave in a message: at most [`MAX_QUOTED`] characters of it, so that a
//! huge field never floods the terminal.

/// The most characters of a value an error message quotes.
pub const MAX_QUOTED: usize = 80;

/// `text` whole if it has at most [`MAX_QUOTED`] characters, else its first ones followed by
/// `…` and its length in bytes.
pub fn clip(text: &str) -> String {
    match text.char_indices().nth(MAX_QUOTED) {
        Some((i, _)) => format!("{}… ({} bytes)", &text[..i], text.len()),
        None => text.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_text_is_whole_and_long_text_is_cut_at_a_character() {
        assert_eq!(clip("1.5e3"), "1.5e3");
        let exact = "é".repeat(MAX_QUOTED);
        assert_eq!(clip(&exact), exact);
        let long = "é".repeat(50_000_000 / 2);
        let c = clip(&long);
        assert!(c.starts_with(&"é".repeat(MAX_QUOTED)), "{c}");
        assert!(c.ends_with("… (50000000 bytes)"), "{c}");
        assert!(c.chars().count() < MAX_QUOTED + 20);
    }
}
