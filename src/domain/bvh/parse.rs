//! The BVH parser. The hierarchy is read with an explicit stack (no
//! recursion, so nesting depth cannot overflow the stack); the motion section
//! is read in one pass over the bytes, plain fixed-point numbers by the exact
//! fast path of [`super::number`] and the rest by `fast-float2`. Declared
//! counts never size an allocation on their own: capacity is capped by what
//! the remaining bytes could hold.

use super::error::{BvhError, BvhErrorKind};
use super::{Bvh, Channel, Joint, number};

/// Limits the parser enforces; exceeding one is an error, never a panic or
/// an unbounded allocation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BvhLimits {
    /// Most joints (End Sites not counted).
    pub max_joints: usize,
    /// Deepest nesting of joints (the root is depth 1).
    pub max_depth: usize,
    /// Most frames.
    pub max_frames: usize,
    /// Longest token in bytes (names, keywords, numbers).
    pub max_token_len: usize,
}

impl Default for BvhLimits {
    fn default() -> Self {
        BvhLimits {
            max_joints: 1024,
            max_depth: 256,
            max_frames: 1_000_000,
            max_token_len: 4096,
        }
    }
}

/// Parses BVH bytes, reporting invalid UTF-8 with its line and column.
pub fn parse_bytes(bytes: &[u8], limits: &BvhLimits) -> Result<Bvh, BvhError> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse(text, limits),
        Err(e) => {
            let valid = &bytes[..e.valid_up_to()];
            let line = valid.iter().filter(|&&b| b == b'\n').count() + 1;
            let line_start = valid.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
            // The prefix is valid UTF-8 by construction.
            let column =
                std::str::from_utf8(&valid[line_start..]).map_or(1, |s| s.chars().count() + 1);
            Err(BvhError {
                line,
                column,
                kind: BvhErrorKind::NotUtf8,
            })
        }
    }
}

/// Parses BVH text into a [`Bvh`].
///
/// Accepts any channel order, 0 to 6 channels on any joint, `End Site`,
/// tabs or spaces, CRLF, a leading byte-order mark, exponents, and a final
/// newline or none. Rejects NaN and infinity, a frame count that does not
/// match the frame lines, frame lines with the wrong number of values, a
/// second root, and anything over `limits`.
pub fn parse(text: &str, limits: &BvhLimits) -> Result<Bvh, BvhError> {
    let mut p = Parser {
        text,
        bytes: text.as_bytes(),
        pos: 0,
        line: 1,
        line_start: 0,
        limits,
    };
    if p.bytes.starts_with("\u{feff}".as_bytes()) {
        p.pos = 3;
        p.line_start = 3;
    }
    p.skip_ws();
    if p.pos >= p.bytes.len() {
        return Err(p.error_here(BvhErrorKind::Empty));
    }
    let joints = p.hierarchy()?;
    let channel_count = joints.iter().map(|j| j.channels.len()).sum();
    let (declared, frame_time) = p.motion_header()?;
    let (frames, values) = p.motion_rows(channel_count, declared)?;
    Ok(Bvh {
        joints,
        frame_time,
        frames,
        values,
    })
}

struct Parser<'a> {
    text: &'a str,
    bytes: &'a [u8],
    pos: usize,
    line: usize,
    line_start: usize,
    limits: &'a BvhLimits,
}

/// A token: its byte range in the text.
#[derive(Clone, Copy)]
struct Token {
    start: usize,
    end: usize,
}

/// Longest excerpt of offending text quoted in an error message.
const QUOTE_LEN: usize = 40;

fn quote(s: &str) -> String {
    if s.len() <= QUOTE_LEN {
        s.to_string()
    } else {
        let mut end = QUOTE_LEN;
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}...", &s[..end])
    }
}

pub(super) fn is_ws(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\n' | b'\x0c' | b'\x0b')
}

impl<'a> Parser<'a> {
    fn column_of(&self, pos: usize) -> usize {
        let start = self.line_start.min(pos);
        self.text
            .get(start..pos)
            .map_or(1, |s| s.chars().count() + 1)
    }

    fn error_at(&self, pos: usize, kind: BvhErrorKind) -> BvhError {
        BvhError {
            line: self.line,
            column: self.column_of(pos),
            kind,
        }
    }

    fn error_here(&self, kind: BvhErrorKind) -> BvhError {
        self.error_at(self.pos, kind)
    }

    fn str_of(&self, t: Token) -> &'a str {
        &self.text[t.start..t.end]
    }

    fn skip_ws(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !is_ws(b) {
                break;
            }
            self.pos += 1;
            if b == b'\n' {
                self.line += 1;
                self.line_start = self.pos;
            }
        }
    }

    /// The next whitespace-delimited token, or `None` at the end of input.
    fn next_token(&mut self) -> Result<Option<Token>, BvhError> {
        self.skip_ws();
        let start = self.pos;
        while let Some(&b) = self.bytes.get(self.pos) {
            if is_ws(b) {
                break;
            }
            self.pos += 1;
            if self.pos - start > self.limits.max_token_len {
                return Err(self.token_too_long(start));
            }
        }
        if self.pos == start {
            Ok(None)
        } else {
            Ok(Some(Token {
                start,
                end: self.pos,
            }))
        }
    }

    fn expect_token(&mut self, expected: &'static str) -> Result<Token, BvhError> {
        match self.next_token()? {
            Some(t) => Ok(t),
            None => Err(self.error_here(BvhErrorKind::UnexpectedEof { expected })),
        }
    }

    fn expect_word(&mut self, word: &'static str) -> Result<(), BvhError> {
        let t = self.expect_token(word)?;
        if self.str_of(t) == word {
            Ok(())
        } else {
            Err(self.error_at(
                t.start,
                BvhErrorKind::Unexpected {
                    expected: word,
                    found: quote(self.str_of(t)),
                },
            ))
        }
    }

    fn number(&mut self, expected: &'static str) -> Result<f64, BvhError> {
        let t = self.expect_token(expected)?;
        let s = self.str_of(t);
        match fast_float2::parse::<f64, _>(s) {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(self.error_at(t.start, BvhErrorKind::NonFinite { found: quote(s) })),
            Err(_) => Err(self.error_at(t.start, BvhErrorKind::BadNumber { found: quote(s) })),
        }
    }

    fn offset(&mut self) -> Result<[f64; 3], BvhError> {
        Ok([
            self.number("an OFFSET x value")?,
            self.number("an OFFSET y value")?,
            self.number("an OFFSET z value")?,
        ])
    }

    /// The name after ROOT or JOINT: the rest of the line, trimmed (names
    /// may contain spaces). Returns the name and whether the line also
    /// opened the joint's brace (`JOINT Hips {`).
    fn joint_name(&mut self) -> Result<(String, bool), BvhError> {
        while let Some(&b) = self.bytes.get(self.pos) {
            if b == b' ' || b == b'\t' {
                self.pos += 1;
            } else {
                break;
            }
        }
        let start = self.pos;
        while let Some(&b) = self.bytes.get(self.pos) {
            if b == b'\n' || b == b'\r' {
                break;
            }
            self.pos += 1;
        }
        if self.pos - start > self.limits.max_token_len {
            return Err(self.token_too_long(start));
        }
        let mut name = self.text[start..self.pos].trim_end();
        let mut opened = false;
        if name == "{" {
            name = "";
        } else if let Some(stripped) = name.strip_suffix('{')
            && stripped.ends_with([' ', '\t'])
        {
            name = stripped.trim_end();
            opened = true;
        }
        if name.is_empty() {
            return Err(self.error_at(start, BvhErrorKind::MissingName));
        }
        Ok((name.to_string(), opened))
    }

    fn channels(&mut self, joint: &str) -> Result<Vec<Channel>, BvhError> {
        let t = self.expect_token("a channel count")?;
        let s = self.str_of(t);
        let count = match s.parse::<usize>() {
            Ok(n) if n <= 6 => n,
            _ => {
                return Err(
                    self.error_at(t.start, BvhErrorKind::BadChannelCount { found: quote(s) })
                );
            }
        };
        let mut channels = Vec::with_capacity(count);
        for _ in 0..count {
            let t = self.expect_token("a channel name")?;
            let s = self.str_of(t);
            let channel = Channel::from_name(s).ok_or_else(|| {
                self.error_at(t.start, BvhErrorKind::UnknownChannel { found: quote(s) })
            })?;
            if channels.contains(&channel) {
                return Err(self.error_at(
                    t.start,
                    BvhErrorKind::DuplicateChannel {
                        joint: quote(joint),
                        channel: channel.name().to_string(),
                    },
                ));
            }
            channels.push(channel);
        }
        Ok(channels)
    }

    fn hierarchy(&mut self) -> Result<Vec<Joint>, BvhError> {
        self.expect_word("HIERARCHY")?;
        let t = self.expect_token("ROOT")?;
        if self.str_of(t) != "ROOT" {
            return Err(self.error_at(
                t.start,
                BvhErrorKind::Unexpected {
                    expected: "ROOT",
                    found: quote(self.str_of(t)),
                },
            ));
        }
        let mut joints: Vec<Joint> = Vec::new();
        // Stack of open blocks: Some(joint index) for a joint, None for an End Site.
        let mut stack: Vec<Option<usize>> = Vec::new();
        let (name, opened) = self.joint_name()?;
        joints.push(Joint {
            name,
            parent: None,
            offset: [0.0; 3],
            channels: Vec::new(),
            end_site: None,
        });
        if !opened {
            self.expect_word("{")?;
        }
        stack.push(Some(0));
        let mut end_site_offset_seen = false;

        while let Some(&top) = stack.last() {
            let t = self.expect_token("`}`")?;
            let word = self.str_of(t);
            match (top, word) {
                (_, "}") => {
                    stack.pop();
                }
                (Some(j), "OFFSET") => joints[j].offset = self.offset()?,
                (Some(j), "CHANNELS") => {
                    let channels = self.channels(&joints[j].name)?;
                    joints[j].channels = channels;
                }
                (Some(j), "JOINT") => {
                    if joints.len() >= self.limits.max_joints {
                        return Err(self.error_at(
                            t.start,
                            BvhErrorKind::TooManyJoints {
                                limit: self.limits.max_joints,
                            },
                        ));
                    }
                    if stack.len() >= self.limits.max_depth {
                        return Err(self.error_at(
                            t.start,
                            BvhErrorKind::TooDeep {
                                limit: self.limits.max_depth,
                            },
                        ));
                    }
                    let (name, opened) = self.joint_name()?;
                    joints.push(Joint {
                        name,
                        parent: Some(j),
                        offset: [0.0; 3],
                        channels: Vec::new(),
                        end_site: None,
                    });
                    if !opened {
                        self.expect_word("{")?;
                    }
                    stack.push(Some(joints.len() - 1));
                }
                (Some(j), "End") => {
                    self.expect_word("Site")?;
                    if joints[j].end_site.is_some() {
                        return Err(self.error_at(
                            t.start,
                            BvhErrorKind::DuplicateEndSite {
                                joint: quote(&joints[j].name),
                            },
                        ));
                    }
                    self.expect_word("{")?;
                    joints[j].end_site = Some([0.0; 3]);
                    end_site_offset_seen = false;
                    stack.push(None);
                }
                (None, "OFFSET") if !end_site_offset_seen => {
                    let offset = self.offset()?;
                    end_site_offset_seen = true;
                    // The End Site belongs to the joint just below it on the stack.
                    if let Some(Some(owner)) = stack.iter().rev().nth(1) {
                        joints[*owner].end_site = Some(offset);
                    }
                }
                (_, "ROOT") => return Err(self.error_at(t.start, BvhErrorKind::MultipleRoots)),
                (Some(_), "MOTION") | (None, "MOTION") => {
                    return Err(self.error_at(
                        t.start,
                        BvhErrorKind::Unexpected {
                            expected: "`}` before MOTION",
                            found: "MOTION".into(),
                        },
                    ));
                }
                (_, other) => {
                    return Err(self.error_at(
                        t.start,
                        BvhErrorKind::UnknownKeyword {
                            found: quote(other),
                        },
                    ));
                }
            }
        }

        let t = self.expect_token("MOTION")?;
        match self.str_of(t) {
            "MOTION" => Ok(joints),
            "ROOT" => Err(self.error_at(t.start, BvhErrorKind::MultipleRoots)),
            other => Err(self.error_at(
                t.start,
                BvhErrorKind::Unexpected {
                    expected: "MOTION",
                    found: quote(other),
                },
            )),
        }
    }

    /// A token starting at byte `start` ran past the token length limit.
    fn token_too_long(&self, start: usize) -> BvhError {
        self.error_at(
            start,
            BvhErrorKind::TokenTooLong {
                limit: self.limits.max_token_len,
            },
        )
    }

    /// A word ending in a colon (`Frames:`), also when the colon stands
    /// apart (`Frames :`).
    fn expect_label(&mut self, label: &'static str) -> Result<(), BvhError> {
        let t = self.expect_token(label)?;
        let word = label.strip_suffix(':').unwrap_or(label);
        match self.str_of(t) {
            found if found == label => Ok(()),
            found if found == word => self.expect_word(":"),
            other => Err(self.error_at(
                t.start,
                BvhErrorKind::Unexpected {
                    expected: label,
                    found: quote(other),
                },
            )),
        }
    }

    /// `Frames: N` and `Frame Time: t`; returns the declared count and the
    /// frame time in seconds. Leaves the cursor at the end of the frame-time
    /// line.
    fn motion_header(&mut self) -> Result<(u64, f64), BvhError> {
        self.expect_label("Frames:")?;
        let t = self.expect_token("a frame count")?;
        let s = self.str_of(t);
        let declared = s
            .parse::<u64>()
            .map_err(|_| self.error_at(t.start, BvhErrorKind::BadNumber { found: quote(s) }))?;

        self.expect_word("Frame")?;
        self.expect_label("Time:")?;
        let t = self.expect_token("a frame time")?;
        let s = self.str_of(t);
        let frame_time = match fast_float2::parse::<f64, _>(s) {
            Ok(v) if v.is_finite() && v > 0.0 => v,
            _ => return Err(self.error_at(t.start, BvhErrorKind::BadFrameTime { found: quote(s) })),
        };
        // Rest of the frame-time line must be blank.
        while let Some(&b) = self.bytes.get(self.pos) {
            match b {
                b' ' | b'\t' | b'\r' => self.pos += 1,
                b'\n' => {
                    self.pos += 1;
                    self.line += 1;
                    self.line_start = self.pos;
                    break;
                }
                _ => {
                    let t = self.expect_token("the end of the Frame Time line")?;
                    return Err(self.error_at(
                        t.start,
                        BvhErrorKind::Unexpected {
                            expected: "the end of the Frame Time line",
                            found: quote(self.str_of(t)),
                        },
                    ));
                }
            }
        }
        Ok((declared, frame_time))
    }

    /// The frame lines: one frame per non-blank line, `channel_count`
    /// values each.
    fn motion_rows(
        &mut self,
        channel_count: usize,
        declared: u64,
    ) -> Result<(usize, Vec<f64>), BvhError> {
        let bytes = self.bytes;
        let len = bytes.len();
        let max_frames = self.limits.max_frames;
        if channel_count == 0 {
            // No values to back the count: only the declared count exists.
            self.skip_ws();
            if self.pos < len {
                let t = self.expect_token("the end of input")?;
                return Err(self.error_at(
                    t.start,
                    BvhErrorKind::ChannelCountMismatch {
                        frame: 1,
                        expected: 0,
                        found: 1,
                    },
                ));
            }
            if declared > max_frames as u64 {
                return Err(self.error_here(BvhErrorKind::TooManyFrames { limit: max_frames }));
            }
            return Ok((declared as usize, Vec::new()));
        }
        // Every value takes at least two bytes ("0 "): capacity never
        // exceeds what the remaining text could hold.
        let backed = (len - self.pos) / 2 + 1;
        let declared_values =
            (declared.min(max_frames as u64) as usize).saturating_mul(channel_count);
        let mut values: Vec<f64> = Vec::with_capacity(declared_values.min(backed));
        let mut frames = 0usize;
        let mut pos = self.pos;
        let max_token = self.limits.max_token_len;

        while pos < len {
            let line_start = pos;
            self.line_start = line_start;
            let mut count = 0usize;
            loop {
                while pos < len && (bytes[pos] == b' ' || bytes[pos] == b'\t') {
                    pos += 1;
                }
                if pos >= len || bytes[pos] == b'\n' || bytes[pos] == b'\r' {
                    break;
                }
                // Nearly every motion value is plain fixed-point: read it
                // exactly without the general parser.
                if let Some((v, n)) = number::fixed_point(&bytes[pos..])
                    && n <= max_token
                {
                    values.push(v);
                    count += 1;
                    pos += n;
                    continue;
                }
                match fast_float2::parse_partial::<f64, _>(&bytes[pos..]) {
                    Ok((v, n)) => {
                        let end = pos + n;
                        if end < len && !is_ws(bytes[end]) {
                            self.pos = pos;
                            return Err(self.bad_number_at(pos));
                        }
                        if n > max_token || !v.is_finite() {
                            return Err(self.number_error(pos, end));
                        }
                        values.push(v);
                        count += 1;
                        pos = end;
                    }
                    Err(_) => return Err(self.bad_number_at(pos)),
                }
            }
            if count > 0 {
                if count != channel_count {
                    return Err(self.error_at(
                        line_start,
                        BvhErrorKind::ChannelCountMismatch {
                            frame: frames + 1,
                            expected: channel_count,
                            found: count,
                        },
                    ));
                }
                frames += 1;
                if frames > max_frames {
                    return Err(self.error_at(
                        line_start,
                        BvhErrorKind::TooManyFrames { limit: max_frames },
                    ));
                }
            }
            // Line end: "\n", "\r\n" or a lone "\r".
            if pos < len {
                if bytes[pos] == b'\r' {
                    pos += 1;
                    if pos < len && bytes[pos] == b'\n' {
                        pos += 1;
                    }
                } else {
                    pos += 1;
                }
                self.line += 1;
            }
        }
        self.pos = pos;
        self.line_start = pos;
        if frames as u64 != declared {
            return Err(self.error_here(BvhErrorKind::FrameCountMismatch {
                declared,
                found: frames,
            }));
        }
        Ok((frames, values))
    }

    /// The error for a parsed number that is too long or not finite.
    #[cold]
    fn number_error(&self, pos: usize, end: usize) -> BvhError {
        let limit = self.limits.max_token_len;
        if end - pos > limit {
            self.error_at(pos, BvhErrorKind::TokenTooLong { limit })
        } else {
            let found = quote(self.text.get(pos..end).unwrap_or(""));
            self.error_at(pos, BvhErrorKind::NonFinite { found })
        }
    }

    #[cold]
    fn bad_number_at(&self, pos: usize) -> BvhError {
        let end = self.bytes[pos..]
            .iter()
            .position(|&b| is_ws(b))
            .map_or(self.bytes.len(), |n| pos + n);
        // `end` may fall inside a multi-byte character only if the text is
        // not split on ASCII whitespace, which it always is.
        let found = self.text.get(pos..end).unwrap_or("");
        self.error_at(
            pos,
            BvhErrorKind::BadNumber {
                found: quote(found),
            },
        )
    }
}
