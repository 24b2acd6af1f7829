//! Why a motion file could not be read; each message names the file and, where known, the line or frame.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum MotionError {
    #[error("could not read {file}: {reason}")]
    Io { file: String, reason: String },
    #[error("{file}:{line}: {message}")]
    Parse { file: String, line: usize, message: String },
    #[error("{file}: the {section} section is missing; an Acclaim ASF needs :root, :bonedata and :hierarchy")]
    MissingSection { file: String, section: String },
    #[error("{file}:{line}: unknown joint or bone '{name}' (not declared in the skeleton)")]
    UnknownJoint { file: String, line: usize, name: String },
    #[error("{file}: frame {frame}{}: expected {expected} values, found {found}", at_line(*line))]
    ChannelCount { file: String, frame: usize, line: Option<usize>, expected: usize, found: usize },
    #[error("{file}: no {what}; a clip needs at least one joint and one frame")]
    Empty { file: String, what: String },
    #[error("{file}: frame {frame}{}: {what} is not a finite number", at_line(*line))]
    NonFinite { file: String, frame: usize, line: Option<usize>, what: String },
    #[error("{file}: {message}")]
    Invalid { file: String, message: String },
}

fn at_line(line: Option<usize>) -> String {
    line.map(|l| format!(" (line {l})")).unwrap_or_default()
}

impl MotionError {
    pub(crate) fn io(file: &str, e: std::io::Error) -> Self {
        MotionError::Io { file: file.to_owned(), reason: e.to_string() }
    }

    pub(crate) fn parse(file: &str, line: usize, message: impl Into<String>) -> Self {
        MotionError::Parse { file: file.to_owned(), line, message: message.into() }
    }

    pub(crate) fn invalid(file: &str, message: impl Into<String>) -> Self {
        MotionError::Invalid { file: file.to_owned(), message: message.into() }
    }
}
