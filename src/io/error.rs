use std::fmt;
use std::path::{Path, PathBuf};

/// Bad input: a file that cannot be read, content that is not what the format expects, or
/// a command-line argument out of range. Its message names the file (or the argument), the
/// line (1-based) and the field where known, what was expected and what was found. The
/// command line exits with code 2 on it.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file; `None` for a command-line argument, which `field` then names.
    pub file: Option<PathBuf>,
    /// 1-based line, where known.
    pub line: Option<usize>,
    /// Field or column, where known.
    pub field: Option<String>,
    /// What was expected and what was found.
    pub message: String,
}

impl InputError {
    /// An error about `file` as a whole.
    pub fn file(file: &Path, message: impl Into<String>) -> Self {
        Self {
            file: Some(file.to_path_buf()),
            line: None,
            field: None,
            message: message.into(),
        }
    }

    /// An error at a line of `file`.
    pub fn at(file: &Path, line: usize, message: impl Into<String>) -> Self {
        Self {
            file: Some(file.to_path_buf()),
            line: Some(line),
            field: None,
            message: message.into(),
        }
    }

    /// An error in a field at a line of `file`.
    pub fn field(
        file: &Path,
        line: Option<usize>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self {
            file: Some(file.to_path_buf()),
            line,
            field: Some(field.into()),
            message: message.into(),
        }
    }
}

impl InputError {
    /// A command-line argument (`--name`) that is out of range or inconsistent.
    pub fn argument(arg: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            file: None,
            line: None,
            field: Some(arg.into()),
            message: message.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.file {
            Some(file) => {
                write!(f, "{}", file.display())?;
                if let Some(l) = self.line {
                    write!(f, ", line {l}")?;
                }
                if let Some(c) = &self.field {
                    write!(f, ", `{c}`")?;
                }
            }
            None => write!(
                f,
                "command-line argument `{}`",
                self.field.as_deref().unwrap_or("?")
            )?,
        }
        write!(f, ": {}", self.message)
    }
}

/// An output that could not be written: the path and the operating system's reason. The
/// command line exits with code 2 on it, as on bad input (docs/usage.md's exit codes have no
/// other for it).
#[derive(Debug, thiserror::Error)]
#[error("{}: cannot write: {source}", path.display())]
pub struct OutputError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    #[source]
    pub source: std::io::Error,
}

impl std::error::Error for InputError {}

/// 1-based line number of byte `offset` in `text`.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    text.get(..offset)
        .map_or(1, |s| s.bytes().filter(|&b| b == b'\n').count() + 1)
}
