//! Positions: psg's spans are byte offsets, the protocol's positions are a line and a
//! column counted in UTF-16 code units (the protocol's default encoding, the only one
//! every client supports). [`LineIndex`] converts between the two.

use lsp_types::{Position, Range};

use crate::syntax::Span;

/// The start of every line of a text, for converting offsets to positions and back.
#[derive(Debug, Clone)]
pub struct LineIndex {
    /// The byte offset at which each line starts; the first is 0.
    starts: Vec<usize>,
    len: usize,
}

impl LineIndex {
    pub fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(index, _)| index + 1));
        LineIndex { starts, len: text.len() }
    }

    /// The position of a byte offset (clamped to the text, and to a character
    /// boundary).
    pub fn position(&self, text: &str, offset: usize) -> Position {
        let offset = offset.min(self.len);
        let line = self.starts.partition_point(|&start| start <= offset) - 1;
        let start = self.starts[line];
        let column: usize = text
            .get(start..)
            .unwrap_or("")
            .char_indices()
            .take_while(|(index, _)| start + index < offset)
            .map(|(_, c)| c.len_utf16())
            .sum();
        Position::new(line as u32, column as u32)
    }

    pub fn range(&self, text: &str, span: Span) -> Range {
        Range::new(self.position(text, span.start), self.position(text, span.end))
    }

    /// The byte offset of a position, always on a character boundary: the one place
    /// the server turns a client's position into an offset. A column past the end of
    /// its line is the end of the line (before its `\r\n` or `\n`), a column inside a
    /// character (the second unit of a surrogate pair) is the character's end, a line
    /// past the end is the end of the text.
    pub fn offset(&self, text: &str, position: Position) -> usize {
        let Some(&start) = self.starts.get(position.line as usize) else {
            return self.len;
        };
        let mut end = self.starts.get(position.line as usize + 1).map_or(self.len, |next| next - 1);
        if end > start && text.as_bytes().get(end - 1) == Some(&b'\r') && end < self.len {
            end -= 1;
        }
        let line = text.get(start..end).unwrap_or("");
        let mut units = 0;
        for (index, c) in line.char_indices() {
            if units >= position.character as usize {
                return start + index;
            }
            units += c.len_utf16();
        }
        end
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_count_utf16_units_and_round_trip() {
        let text = "ab\nçd 𝑥 y\n";
        let index = LineIndex::new(text);
        let y = text.find('y').unwrap_or(0);
        assert_eq!(index.position(text, y), Position::new(1, 6));
        assert_eq!(index.offset(text, Position::new(1, 6)), y);
        assert_eq!(index.position(text, 0), Position::new(0, 0));
        assert_eq!(index.offset(text, Position::new(0, 99)), 2);
        assert_eq!(index.offset(text, Position::new(9, 0)), text.len());
        assert_eq!(index.position(text, text.len()), Position::new(2, 0));
    }

    #[test]
    fn offsets_stop_before_crlf_and_inside_surrogate_pairs_at_the_character_end() {
        let text = "a😀b\r\nc";
        let index = LineIndex::new(text);
        // 'a' is one unit, the emoji two (a surrogate pair), 'b' one.
        assert_eq!(index.offset(text, Position::new(0, 2)), 5);
        assert_eq!(index.offset(text, Position::new(0, 3)), 5);
        assert_eq!(index.offset(text, Position::new(0, 4)), 6);
        assert_eq!(index.offset(text, Position::new(0, 9)), 6, "past the end is before the \\r");
        assert_eq!(index.offset(text, Position::new(1, 0)), 8);
    }
}
