//! Locating keys and errors in TOML text, so that input errors can name the line.

use crate::error::InputError;

/// A TOML parse error as an input error: the file, the line of the offending span, the key
/// written there (or `what` if none) and the parser's message.
pub fn toml_error(e: &toml::de::Error, text: &str, file: &str, what: &str) -> InputError {
    let line = e
        .span()
        .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
    let key = e
        .span()
        .map(|s| text[s].trim().to_string())
        .unwrap_or_default();
    InputError {
        file: file.into(),
        line,
        field: if key.is_empty() { what.into() } else { key },
        value: "as written".into(),
        allowed: e.message().trim().to_string(),
    }
}

/// Line of `key =` inside `[section]` (or a dotted section such as `test`).
pub fn find_line(text: &str, section: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            current = line
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string();
            continue;
        }
        if current == section
            && let Some((lhs, _)) = line.split_once('=')
            && lhs.trim() == key
        {
            return Some(k + 1);
        }
    }
    None
}
