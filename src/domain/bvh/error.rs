//! Errors of the BVH parser: what went wrong and where (1-based line and
//! column, columns counted in characters).

/// A parse failure with its position in the text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}, column {column}: {kind}")]
pub struct BvhError {
    /// 1-based line number.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    pub kind: BvhErrorKind,
}

/// What the parser found wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BvhErrorKind {
    #[error("the input is not valid UTF-8")]
    NotUtf8,
    #[error("the input is empty")]
    Empty,
    #[error("unexpected end of input: expected {expected}")]
    UnexpectedEof { expected: &'static str },
    #[error("expected {expected}, found `{found}`")]
    Unexpected {
        expected: &'static str,
        found: String,
    },
    #[error("unknown keyword `{found}`")]
    UnknownKeyword { found: String },
    #[error("`{found}` is not a number")]
    BadNumber { found: String },
    #[error("`{found}` is not a finite number (NaN and infinity are not allowed)")]
    NonFinite { found: String },
    #[error("`{found}` is not a channel name (Xposition ... Zrotation)")]
    UnknownChannel { found: String },
    #[error("joint `{joint}` lists channel {channel} twice")]
    DuplicateChannel { joint: String, channel: String },
    #[error("a joint has at most 6 channels, found CHANNELS {found}")]
    BadChannelCount { found: String },
    #[error("joint `{joint}` has a second End Site")]
    DuplicateEndSite { joint: String },
    #[error("the file has a second ROOT; only one skeleton per file is supported")]
    MultipleRoots,
    #[error("a joint has no name")]
    MissingName,
    #[error("frame {frame} has {found} values, the hierarchy declares {expected} channels")]
    ChannelCountMismatch {
        frame: usize,
        expected: usize,
        found: usize,
    },
    #[error("`Frames: {declared}` but {found} frame lines follow")]
    FrameCountMismatch { declared: u64, found: usize },
    #[error("frame time must be a positive number of seconds, found `{found}`")]
    BadFrameTime { found: String },
    #[error("joints are nested deeper than the limit of {limit}")]
    TooDeep { limit: usize },
    #[error("more than the limit of {limit} joints")]
    TooManyJoints { limit: usize },
    #[error("more than the limit of {limit} frames")]
    TooManyFrames { limit: usize },
    #[error("a token longer than the limit of {limit} bytes")]
    TokenTooLong { limit: usize },
}

impl BvhErrorKind {
    /// Whether the error is a configured size limit being exceeded (as
    /// opposed to malformed text).
    pub fn is_limit(&self) -> bool {
        matches!(
            self,
            BvhErrorKind::TooDeep { .. }
                | BvhErrorKind::TooManyJoints { .. }
                | BvhErrorKind::TooManyFrames { .. }
        )
    }

    /// A short stable slug naming the error class, for problem-type URIs.
    pub fn code(&self) -> &'static str {
        match self {
            BvhErrorKind::NotUtf8 => "not-utf8",
            BvhErrorKind::Empty => "empty",
            BvhErrorKind::UnexpectedEof { .. } => "unexpected-eof",
            BvhErrorKind::Unexpected { .. } => "unexpected-token",
            BvhErrorKind::UnknownKeyword { .. } => "unknown-keyword",
            BvhErrorKind::BadNumber { .. } => "bad-number",
            BvhErrorKind::NonFinite { .. } => "non-finite",
            BvhErrorKind::UnknownChannel { .. } => "unknown-channel",
            BvhErrorKind::DuplicateChannel { .. } => "duplicate-channel",
            BvhErrorKind::BadChannelCount { .. } => "bad-channel-count",
            BvhErrorKind::DuplicateEndSite { .. } => "duplicate-end-site",
            BvhErrorKind::MultipleRoots => "multiple-roots",
            BvhErrorKind::MissingName => "missing-name",
            BvhErrorKind::ChannelCountMismatch { .. } => "channel-count-mismatch",
            BvhErrorKind::FrameCountMismatch { .. } => "frame-count-mismatch",
            BvhErrorKind::BadFrameTime { .. } => "bad-frame-time",
            BvhErrorKind::TooDeep { .. } => "too-deep",
            BvhErrorKind::TooManyJoints { .. } => "too-many-joints",
            BvhErrorKind::TooManyFrames { .. } => "too-many-frames",
            BvhErrorKind::TokenTooLong { .. } => "token-too-long",
        }
    }
}
