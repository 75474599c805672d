//! Locating keys, list items and string characters in RON source, so errors point at `line:col`.

/// The kind of a significant token of RON source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Open,
    Close,
    Comma,
    Colon,
    Ident,
    /// A string literal; `raw` strings have no escapes.
    Str {
        raw: bool,
    },
    Other,
}

/// A token: its kind, byte range, and the bracket depth it sits at.
#[derive(Debug, Clone, Copy)]
struct Tok {
    kind: Kind,
    start: usize,
    end: usize,
    depth: usize,
}

/// A lightweight tokenizer over RON text that finds where keys, list items and characters of
/// string literals are, so semantic errors can point at `line:col`.
///
/// It skips whitespace, `//` and (nested) `/* */` comments and string literals, and tracks
/// bracket depth. It never fails: on malformed text the answers are just less precise.
/// Positions returned are *pseudo tokens*: indices into `toks`, or, past `toks.len()`,
/// raw byte offsets (for characters inside strings).
pub(super) struct Locator<'a> {
    src: &'a str,
    toks: Vec<Tok>,
}

impl<'a> Locator<'a> {
    pub(super) fn new(src: &'a str) -> Self {
        let b = src.as_bytes();
        let mut toks = Vec::new();
        let mut depth = 0usize;
        let mut i = 0;
        let push = |toks: &mut Vec<Tok>, kind, start, end, depth| {
            toks.push(Tok {
                kind,
                start,
                end,
                depth,
            })
        };
        while i < b.len() {
            let c = b[i];
            match c {
                b' ' | b'\t' | b'\r' | b'\n' => i += 1,
                b'/' if b.get(i + 1) == Some(&b'/') => {
                    while i < b.len() && b[i] != b'\n' {
                        i += 1;
                    }
                }
                b'/' if b.get(i + 1) == Some(&b'*') => i = block_comment_end(b, i),
                b'(' | b'[' | b'{' => {
                    push(&mut toks, Kind::Open, i, i + 1, depth);
                    depth += 1;
                    i += 1;
                }
                b')' | b']' | b'}' => {
                    depth = depth.saturating_sub(1);
                    push(&mut toks, Kind::Close, i, i + 1, depth);
                    i += 1;
                }
                b',' => {
                    push(&mut toks, Kind::Comma, i, i + 1, depth);
                    i += 1;
                }
                b':' => {
                    push(&mut toks, Kind::Colon, i, i + 1, depth);
                    i += 1;
                }
                b'"' => {
                    let start = i;
                    i = string_end(b, i);
                    push(&mut toks, Kind::Str { raw: false }, start, i, depth);
                }
                b'r' if matches!(b.get(i + 1), Some(b'"') | Some(b'#'))
                    && raw_string_hashes(b, i + 1).is_some() =>
                {
                    let start = i;
                    let hashes = raw_string_hashes(b, i + 1).unwrap_or(0);
                    i = raw_string_end(b, i, hashes);
                    push(&mut toks, Kind::Str { raw: true }, start, i, depth);
                }
                c if c.is_ascii_alphabetic() || c == b'_' => {
                    let start = i;
                    while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                        i += 1;
                    }
                    push(&mut toks, Kind::Ident, start, i, depth);
                }
                _ => {
                    let start = i;
                    while i < b.len() && !b"()[]{},:\" \t\r\n/".contains(&b[i]) {
                        i += 1;
                    }
                    if i == start {
                        i += 1; // a lone '/' that starts no comment
                    }
                    push(&mut toks, Kind::Other, start, i, depth);
                }
            }
        }
        Locator { src, toks }
    }

    fn text(&self, t: &Tok) -> &str {
        self.src.get(t.start..t.end).unwrap_or("")
    }

    /// Byte offset of a pseudo token (see the type's doc).
    pub(super) fn offset(&self, tok: usize) -> Option<usize> {
        match self.toks.get(tok) {
            Some(t) => Some(t.start),
            None => tok.checked_sub(self.toks.len()),
        }
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub(super) fn line_col(&self, off: usize) -> (usize, usize) {
        line_col(self.src, off)
    }

    /// The index of the bracket closing the one opened at `open` (or `toks.len()`).
    fn close_of(&self, open: usize) -> usize {
        let depth = match self.toks.get(open) {
            Some(t) => t.depth,
            None => return self.toks.len(),
        };
        (open + 1..self.toks.len())
            .find(|&j| self.toks[j].kind == Kind::Close && self.toks[j].depth == depth)
            .unwrap_or(self.toks.len())
    }

    /// The token range inside the bracketed value starting at `tok` (`(..)`, `[..]`, or
    /// `Name(..)`), with the depth of its items.
    fn inside(&self, tok: usize) -> Option<(usize, usize, usize)> {
        let t = self.toks.get(tok)?;
        let open = match t.kind {
            Kind::Open => tok,
            Kind::Ident if self.toks.get(tok + 1)?.kind == Kind::Open => tok + 1,
            _ => return None,
        };
        let depth = self.toks.get(open)?.depth + 1;
        Some((open + 1, self.close_of(open), depth))
    }

    /// The first token of the value of `key:` inside the bracketed value at `container`.
    pub(super) fn value_in(&self, container: Option<usize>, key: &str) -> Option<usize> {
        let (lo, hi, depth) = self.inside(container?)?;
        (lo..hi)
            .find(|&j| {
                let t = &self.toks[j];
                t.depth == depth
                    && t.kind == Kind::Ident
                    && self.text(t) == key
                    && self.toks.get(j + 1).is_some_and(|n| n.kind == Kind::Colon)
            })
            .map(|j| j + 2)
            .filter(|&j| j < hi)
    }

    /// The top-level struct: the first `(` at depth 0 (after any `#![...]` attributes).
    fn top(&self) -> Option<usize> {
        self.toks
            .iter()
            .position(|t| t.kind == Kind::Open && t.depth == 0 && self.text(t) == "(")
    }

    /// The first token of a top-level key's value (`version`, `subgoals`, ...).
    pub(super) fn top_value(&self, key: &str) -> Option<usize> {
        self.value_in(self.top(), key)
    }

    /// The first token of a key's value inside `world: Kind(...)` (`cells`, `raster`, `start`...).
    pub(super) fn world_value(&self, key: &str) -> Option<usize> {
        self.value_in(self.top_value("world"), key)
    }

    /// The first token of item `n` (0-based) of the list value at `list`.
    pub(super) fn item(&self, list: Option<usize>, n: usize) -> Option<usize> {
        let list = list?;
        if self.text(self.toks.get(list)?) != "[" {
            return None;
        }
        let (lo, hi, depth) = self.inside(list)?;
        let mut seen = 0;
        let mut at = lo;
        for j in lo..hi {
            if seen == n {
                break;
            }
            let t = &self.toks[j];
            if t.kind == Kind::Comma && t.depth == depth {
                seen += 1;
                at = j + 1;
            }
        }
        (seen == n && at < hi).then_some(at)
    }

    /// The source text of the value starting at token `tok`, up to the comma or bracket that
    /// ends it (`Some(-1)`, `3.0`), trimmed.
    pub(super) fn value_text(&self, tok: Option<usize>) -> Option<&str> {
        let tok = tok?;
        let first = self.toks.get(tok)?;
        let depth = first.depth;
        let end = (tok + 1..self.toks.len())
            .find(|&j| {
                let t = &self.toks[j];
                t.depth < depth || (t.depth == depth && t.kind == Kind::Comma)
            })
            .unwrap_or(self.toks.len());
        let last = self.toks.get(end.checked_sub(1)?)?;
        self.src.get(first.start..last.end).map(str::trim)
    }

    /// The `version: N` value of an (unparseable) file, with its token.
    pub(super) fn version_token(&self) -> Option<(i64, usize)> {
        let tok = self.top_value("version")?;
        let t = self.toks.get(tok)?;
        if t.kind != Kind::Other {
            return None;
        }
        self.text(t).parse().ok().map(|v| (v, tok))
    }

    /// The pseudo token of character `n` (0-based, decoded) of the string literal at `tok`.
    pub(super) fn char_in_string(&self, tok: Option<usize>, n: usize) -> Option<usize> {
        let t = self.toks.get(tok?)?;
        let Kind::Str { raw } = t.kind else {
            return None;
        };
        let lit = self.src.get(t.start..t.end)?;
        let body_start = lit.find('"')? + 1;
        let mut chars = lit[body_start..].char_indices().peekable();
        let mut k = 0;
        while let Some((i, ch)) = chars.next() {
            if ch == '"' {
                return None;
            }
            if k == n {
                return Some(self.toks.len() + t.start + body_start + i);
            }
            if ch == '\\' && !raw {
                // Skip the escape: `\x`, `\xNN`, `\u{...}`.
                match chars.next() {
                    Some((_, 'x')) => {
                        chars.next();
                        chars.next();
                    }
                    Some((_, 'u')) => {
                        for (_, c) in chars.by_ref() {
                            if c == '}' {
                                break;
                            }
                        }
                    }
                    _ => {}
                }
            }
            k += 1;
        }
        None
    }
}

/// 1-based line and column (in characters) of byte offset `off` of `src`.
pub(super) fn line_col(src: &str, off: usize) -> (usize, usize) {
    let mut off = off.min(src.len());
    while !src.is_char_boundary(off) {
        off -= 1;
    }
    let before = &src[..off];
    let line = 1 + before.matches('\n').count();
    let line_start = before.rfind('\n').map_or(0, |p| p + 1);
    let col = 1 + before[line_start..].chars().count();
    (line, col)
}

/// The number of `#` of a raw string starting at `b[i]` (after the `r`), if one starts there.
fn raw_string_hashes(b: &[u8], i: usize) -> Option<usize> {
    let hashes = b.get(i..)?.iter().take_while(|&&c| c == b'#').count();
    (b.get(i + hashes) == Some(&b'"')).then_some(hashes)
}

/// Where the (nested) `/* */` comment that starts at `i` ends (or the text does).
fn block_comment_end(b: &[u8], mut i: usize) -> usize {
    let mut nest = 0usize;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
            nest += 1;
            i += 2;
        } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
            nest = nest.saturating_sub(1);
            i += 2;
            if nest == 0 {
                break;
            }
        } else {
            i += 1;
        }
    }
    i
}

/// Where the string literal whose quote is at `start` ends, past its closing quote (escapes
/// skipped; the text's end if it is not closed).
fn string_end(b: &[u8], start: usize) -> usize {
    let mut i = start + 1;
    while i < b.len() && b[i] != b'"' {
        i += if b[i] == b'\\' { 2 } else { 1 };
    }
    (i + 1).min(b.len())
}

/// Where the raw string `r#..#"..."#..#` with `hashes` hashes that starts at `start` ends.
fn raw_string_end(b: &[u8], start: usize, hashes: usize) -> usize {
    let mut i = start + 1 + hashes + 1;
    loop {
        if i >= b.len() {
            break;
        }
        if b[i] == b'"' && (1..=hashes).all(|k| b.get(i + k) == Some(&b'#')) {
            i += 1 + hashes;
            break;
        }
        i += 1;
    }
    i.min(b.len())
}
