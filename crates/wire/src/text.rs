//! Bounded UTF-8 text in fixed-size fields: [`FixedStr`] and the stricter [`Name`].
//!
//! On the wire a text field is a length followed by a fixed byte array: the text, then zero
//! padding. Both types hold their bytes inline, so building, sending and receiving text never
//! allocates.

use core::fmt;
use core::ops::Deref;
use core::str::FromStr;

use crate::NAME_CAPACITY;
use crate::error::TextError;

/// UTF-8 text of at most `N` bytes, stored inline and zero-padded.
///
/// It implements [`fmt::Write`], so a sender can `write!` into it without allocating; a write
/// that does not fit fails and leaves the text as it was.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct FixedStr<const N: usize> {
    len: usize,
    bytes: [u8; N],
}

impl<const N: usize> FixedStr<N> {
    /// The capacity in bytes.
    pub const CAPACITY: usize = N;

    /// The empty text.
    pub const fn new() -> Self {
        Self {
            len: 0,
            bytes: [0; N],
        }
    }

    /// The text.
    pub fn as_str(&self) -> &str {
        // Never fails: every constructor and `push_str` admit only whole UTF-8 strings.
        core::str::from_utf8(&self.bytes[..self.len]).unwrap_or_default()
    }

    /// Appends `s` if it fits; otherwise leaves the text unchanged.
    pub fn push_str(&mut self, s: &str) -> Result<(), TextError> {
        let end = self.len + s.len();
        if end > N {
            return Err(TextError::TooLong { len: end, max: N });
        }
        self.bytes[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }

    /// Empties the text.
    pub fn clear(&mut self) {
        self.bytes[..self.len].fill(0);
        self.len = 0;
    }

    /// The whole field as it goes on the wire: the text, then zeros.
    pub(crate) const fn field(&self) -> &[u8; N] {
        &self.bytes
    }

    /// Reads a field of `len` bytes of text followed by zero padding.
    pub(crate) fn from_field(len: usize, field: &[u8; N]) -> Result<Self, TextError> {
        if len > N {
            return Err(TextError::TooLong { len, max: N });
        }
        let (text, padding) = field.split_at(len);
        if let Err(e) = core::str::from_utf8(text) {
            return Err(TextError::InvalidUtf8 {
                valid_up_to: e.valid_up_to(),
            });
        }
        if let Some(i) = padding.iter().position(|&b| b != 0) {
            return Err(TextError::NonZeroPadding { offset: len + i });
        }
        Ok(Self { len, bytes: *field })
    }
}

impl<const N: usize> Default for FixedStr<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Deref for FixedStr<N> {
    type Target = str;
    fn deref(&self) -> &str {
        self.as_str()
    }
}

impl<const N: usize> TryFrom<&str> for FixedStr<N> {
    type Error = TextError;
    fn try_from(s: &str) -> Result<Self, TextError> {
        let mut text = Self::new();
        text.push_str(s)?;
        Ok(text)
    }
}

impl<const N: usize> FromStr for FixedStr<N> {
    type Err = TextError;
    fn from_str(s: &str) -> Result<Self, TextError> {
        Self::try_from(s)
    }
}

impl<const N: usize> fmt::Write for FixedStr<N> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        self.push_str(s).map_err(|_| fmt::Error)
    }
}

impl<const N: usize> fmt::Display for FixedStr<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl<const N: usize> fmt::Debug for FixedStr<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

/// The name of a stored primitive, as `Save` and `Load` carry it.
///
/// 1 to [`NAME_CAPACITY`] bytes of UTF-8 with no control characters, no `/` or `\`, no leading or
/// trailing whitespace, and not `.` or `..`: so a receiver may use it as one file-name component.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Name(FixedStr<NAME_CAPACITY>);

impl Name {
    /// Checks `name` against the rules above.
    pub fn new(name: &str) -> Result<Self, TextError> {
        check_name(name)?;
        FixedStr::try_from(name).map(Self)
    }

    /// The name.
    pub fn as_str(&self) -> &str {
        self.0.as_str()
    }

    pub(crate) const fn field(&self) -> &[u8; NAME_CAPACITY] {
        self.0.field()
    }

    pub(crate) fn from_field(len: usize, field: &[u8; NAME_CAPACITY]) -> Result<Self, TextError> {
        if len == 0 {
            return Err(TextError::Empty);
        }
        let text = FixedStr::from_field(len, field)?;
        check_name(text.as_str())?;
        Ok(Self(text))
    }
}

fn check_name(name: &str) -> Result<(), TextError> {
    if name.is_empty() {
        return Err(TextError::Empty);
    }
    if name.len() > NAME_CAPACITY {
        return Err(TextError::TooLong {
            len: name.len(),
            max: NAME_CAPACITY,
        });
    }
    if let Some((offset, ch)) = name
        .char_indices()
        .find(|&(_, c)| c.is_control() || c == '/' || c == '\\')
    {
        return Err(TextError::Forbidden { ch, offset });
    }
    if name.trim() != name {
        return Err(TextError::Whitespace);
    }
    if name == "." || name == ".." {
        return Err(TextError::Reserved);
    }
    Ok(())
}

impl Deref for Name {
    type Target = str;
    fn deref(&self) -> &str {
        self.as_str()
    }
}

impl TryFrom<&str> for Name {
    type Error = TextError;
    fn try_from(s: &str) -> Result<Self, TextError> {
        Self::new(s)
    }
}

impl FromStr for Name {
    type Err = TextError;
    fn from_str(s: &str) -> Result<Self, TextError> {
        Self::new(s)
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl fmt::Debug for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::fmt::Write;

    #[test]
    fn push_str_is_all_or_nothing() {
        let mut t = FixedStr::<4>::new();
        t.push_str("ab").unwrap();
        assert_eq!(
            t.push_str("cde"),
            Err(TextError::TooLong { len: 5, max: 4 })
        );
        assert_eq!(t.as_str(), "ab");
        assert!(write!(t, "{}", 12).is_ok());
        assert_eq!(&*t, "ab12");
        assert!(write!(t, "x").is_err());
        t.clear();
        assert!(t.is_empty());
        assert_eq!(t, FixedStr::new(), "clear restores the zero padding");
    }

    #[test]
    fn from_field_checks_length_utf8_and_padding() {
        let mut field = [0u8; 8];
        field[..3].copy_from_slice("a\u{e9}".as_bytes());
        assert_eq!(
            FixedStr::<8>::from_field(3, &field).unwrap().as_str(),
            "a\u{e9}"
        );
        assert_eq!(
            FixedStr::<8>::from_field(2, &field),
            Err(TextError::InvalidUtf8 { valid_up_to: 1 })
        );
        assert_eq!(
            FixedStr::<8>::from_field(9, &field),
            Err(TextError::TooLong { len: 9, max: 8 })
        );
        field[6] = 1;
        assert_eq!(
            FixedStr::<8>::from_field(3, &field),
            Err(TextError::NonZeroPadding { offset: 6 })
        );
    }

    #[test]
    fn names_are_single_safe_path_components() {
        for good in [
            "circle",
            "wave 2",
            "Kreis-\u{e4}",
            ".hidden",
            &"x".repeat(64),
        ] {
            assert_eq!(Name::new(good).unwrap().as_str(), good);
        }
        let cases = [
            ("", TextError::Empty),
            (&*"x".repeat(65), TextError::TooLong { len: 65, max: 64 }),
            ("a/b", TextError::Forbidden { ch: '/', offset: 1 }),
            (
                "a\\b",
                TextError::Forbidden {
                    ch: '\\',
                    offset: 1,
                },
            ),
            (
                "a\nb",
                TextError::Forbidden {
                    ch: '\n',
                    offset: 1,
                },
            ),
            (
                "a\0",
                TextError::Forbidden {
                    ch: '\0',
                    offset: 1,
                },
            ),
            (" a", TextError::Whitespace),
            ("a\u{a0}", TextError::Whitespace),
            (".", TextError::Reserved),
            ("..", TextError::Reserved),
        ];
        for (bad, error) in cases {
            assert_eq!(Name::new(bad), Err(error), "{bad:?}");
        }
    }
}
