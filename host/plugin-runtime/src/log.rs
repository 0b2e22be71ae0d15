//! The `log` import's lines on their way to the host: one printable line each, of sane length,
//! at most `PER_SECOND` a second per instance (a plugin that logs every tick would otherwise
//! fill the report's disk and drown the run's own lines); what was dropped is said on the
//! next line let through.

use crate::Level;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Where a runtime's plugins' lines go: `(plugin, level, message)`.
pub type LogSink = Arc<dyn Fn(&str, Level, &str) + Send + Sync>;

pub const PER_SECOND: u32 = 10;
pub const MAX_CHARS: usize = 500;

pub fn level_name(level: Level) -> &'static str {
    match level {
        Level::Debug => "debug",
        Level::Info => "info",
        Level::Warn => "warn",
    }
}

/// Control characters become spaces: a plugin cannot forge a line of the host's log with a
/// newline, or drive the operator's terminal with escape sequences.
pub fn printable(message: &str) -> String {
    message
        .chars()
        .take(MAX_CHARS)
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

pub struct Rate {
    window: Instant,
    lines: u32,
    dropped: u64,
}

impl Default for Rate {
    fn default() -> Self {
        Self {
            window: Instant::now(),
            lines: 0,
            dropped: 0,
        }
    }
}

impl Rate {
    /// The line to pass on, or None when this second's lines are used up.
    pub fn admit(&mut self, message: String) -> Option<String> {
        if self.window.elapsed() >= Duration::from_secs(1) {
            self.window = Instant::now();
            self.lines = 0;
        }
        if self.lines >= PER_SECOND {
            self.dropped += 1;
            return None;
        }
        self.lines += 1;
        Some(match std::mem::take(&mut self.dropped) {
            0 => message,
            n => format!("{message} ({n} earlier lines not shown: over {PER_SECOND} a second)"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flood_is_cut_to_the_rate_and_the_cut_is_said() {
        let mut r = Rate::default();
        let passed = (0..100).filter_map(|i| r.admit(format!("line {i}"))).count();
        assert_eq!(passed, PER_SECOND as usize);
        std::thread::sleep(Duration::from_millis(1050));
        let next = r.admit("after".into()).unwrap();
        assert_eq!(
            next,
            format!("after (90 earlier lines not shown: over {PER_SECOND} a second)")
        );
        assert_eq!(r.admit("then".into()).unwrap(), "then");
    }

    #[test]
    fn a_line_cannot_forge_another_or_reach_the_terminal() {
        let s = printable("ok\n[   1.000 s] pick: done\x1b[2J\r");
        assert!(!s.chars().any(char::is_control), "{s:?}");
        assert_eq!(printable(&"x".repeat(2000)).len(), MAX_CHARS);
    }
}
