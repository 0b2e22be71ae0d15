//! Problems, each at a file, line and column, with a hint when one helps.

use marked_yaml::Span;
use std::fmt;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub file: PathBuf,
    pub line: usize,
    pub column: usize,
    pub message: String,
    pub hint: Option<String>,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}",
            self.file.display(),
            self.line,
            self.column,
            self.message
        )?;
        if let Some(h) = &self.hint {
            write!(f, " (hint: {h})")?;
        }
        Ok(())
    }
}

/// The files read so far (a marked-yaml source id is an index here) and the problems found.
#[derive(Debug, Default)]
pub struct Report {
    files: Vec<PathBuf>,
    pub problems: Vec<Diagnostic>,
}

impl Report {
    /// Registers a file; its id is what the parser stamps on every position in it.
    pub fn add_file(&mut self, path: &Path) -> usize {
        self.files.push(path.to_path_buf());
        self.files.len() - 1
    }

    pub fn file(&self, id: usize) -> &Path {
        &self.files[id]
    }

    /// Whether a problem was reported where `span` begins.
    pub fn has_problem_at(&self, span: &Span) -> bool {
        span.start().is_some_and(|m| {
            self.problems
                .iter()
                .any(|d| d.file == self.files[m.source()] && d.line == m.line() && d.column == m.column())
        })
    }

    /// A problem at `span` (a node of a file read through this report).
    pub fn at(&mut self, span: &Span, message: impl Into<String>, hint: Option<String>) {
        let (file, line, column) = match span.start() {
            Some(m) => (self.files[m.source()].clone(), m.line(), m.column()),
            None => (PathBuf::from("?"), 0, 0),
        };
        self.problems.push(Diagnostic {
            file,
            line,
            column,
            message: message.into(),
            hint,
        });
    }

    /// A problem with a whole file (it cannot be read, or is not YAML).
    pub fn in_file(&mut self, file: &Path, line: usize, column: usize, message: impl Into<String>) {
        self.problems.push(Diagnostic {
            file: file.to_path_buf(),
            line,
            column,
            message: message.into(),
            hint: None,
        });
    }

    /// `file:line:column` of `span`, for messages at run time.
    pub fn place(&self, span: &Span) -> String {
        match span.start() {
            Some(m) => format!("{}:{}:{}", self.files[m.source()].display(), m.line(), m.column()),
            None => "?".into(),
        }
    }

    pub fn is_ok(&self) -> bool {
        self.problems.is_empty()
    }
}

/// "did you mean `x`?" for the candidate closest to `word`, if it is close enough to be a typo.
pub fn did_you_mean<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    let limit = (word.chars().count() / 3).max(2);
    candidates
        .into_iter()
        .map(|c| (strsim::levenshtein(word, c), c))
        .filter(|(d, _)| *d <= limit)
        .min()
        .map(|(_, c)| format!("did you mean `{c}`?"))
}

/// The hint for a name that is none of `known`: the closest one, or the list when short.
pub fn unknown_hint<'a>(word: &str, known: impl IntoIterator<Item = &'a str> + Clone) -> Option<String> {
    did_you_mean(word, known.clone()).or_else(|| {
        let all: Vec<&str> = known.into_iter().collect();
        (!all.is_empty() && all.len() <= 12).then(|| format!("expected one of: {}", all.join(", ")))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_typo_gets_the_closest_name_and_nonsense_gets_none() {
        let names = ["teach", "train", "pick", "place"];
        assert_eq!(
            did_you_mean("pikc", names).as_deref(),
            Some("did you mean `pick`?")
        );
        assert_eq!(
            did_you_mean("tarin", names).as_deref(),
            Some("did you mean `train`?")
        );
        assert_eq!(did_you_mean("weld", names), None);
        assert_eq!(
            unknown_hint("weld", names).as_deref(),
            Some("expected one of: teach, train, pick, place")
        );
    }
}
